//! The live task representation in the browser (paper §2.6, Fig. 4, §4.4-4.6): a web server
//! that runs the online recogniser on a stream of samples and pushes the growing task to a
//! page, where the teacher checks it and corrects it.
//!
//! - [`session`]: sessions (recordings, recognition, corrections), saved atomically in their
//!   own directories, so they survive a page reload and a server restart;
//! - [`edit`]: the corrections (relabel, delete, merge, split, replace) as an undoable log;
//! - [`runner`]: the recording thread around the synchronous recogniser, replay pacing and
//!   the robot-driver protocol (`PROTOCOL.md`);
//! - [`sources`]: recorded files and the built-in simulated live demonstration;
//! - [`routes`]: the HTTP API, server-sent events and the embedded page;
//! - [`plot`]: decimation of what the page draws;
//! - [`teach`]: a corrected session as labelled demonstrations, for `skillseg adapt`.

#![warn(missing_docs)]

pub mod edit;
pub mod plot;
pub mod routes;
pub mod runner;
pub mod session;
pub mod sources;
pub mod teach;

use session::Hub;
use skillseg_recognize::RecognizerModel;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

pub use sources::{Replay, SimulatedTask, SimulationRequest};

/// The address `skillseg serve` binds to by default: loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// What a server starts with.
pub struct ServerConfig {
    /// Where to listen.
    pub addr: SocketAddr,
    /// The directory holding one subdirectory per session.
    pub sessions: PathBuf,
    /// The recogniser's model.
    pub model: Arc<RecognizerModel>,
    /// A source to start in a new session right away.
    pub start: Option<StartSource>,
}

/// A source started with the server.
pub enum StartSource {
    /// Replay of a recorded file.
    Replay(Replay),
    /// The built-in simulated live demonstration.
    Simulation(SimulationRequest),
}

/// Binds, prints the page's address (with the started session, if any) and serves until
/// Ctrl-C. Builds its own async runtime: the caller is synchronous.
pub fn serve(config: ServerConfig) -> Result<(), String> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|err| format!("cannot start the async runtime: {err}"))?;
    runtime.block_on(serve_async(config))
}

async fn serve_async(config: ServerConfig) -> Result<(), String> {
    std::fs::create_dir_all(&config.sessions)
        .map_err(|err| format!("{}: {err}", config.sessions.display()))?;
    let hub = Arc::new(Hub::new(config.sessions.clone(), config.model));
    let listener = tokio::net::TcpListener::bind(config.addr)
        .await
        .map_err(|err| format!("cannot listen on {}: {err}", config.addr))?;
    let addr = listener
        .local_addr()
        .map_err(|err| format!("cannot read the bound address: {err}"))?;
    if !addr.ip().is_loopback() {
        eprintln!(
            "warning: listening on {addr}, reachable from other machines; the page has no login"
        );
    }
    let mut url = format!("http://{addr}/");
    if let Some(start) = config.start {
        let replay = match start {
            StartSource::Replay(replay) => replay,
            StartSource::Simulation(request) => {
                tokio::task::spawn_blocking(move || request.simulate())
                    .await
                    .map_err(|err| err.to_string())??
            }
        };
        let handle = hub
            .create(Some(replay.source.clone()))
            .map_err(|err| err.to_string())?;
        sources::start_replay(&hub, &handle, replay).map_err(|err| err.to_string())?;
        url.push_str(&format!("#{}", handle.lock().id));
    }
    // The line tests and scripts look for; flushed so a pipe sees it at once.
    println!("skillseg live UI: {url}");
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let app = routes::router(Arc::clone(&hub));
    // No graceful wait for open connections: a page's event stream or a driver's stream never
    // ends by itself. Every running recording is stopped, finished and saved instead.
    tokio::select! {
        served = axum::serve(listener, app) => served.map_err(|err| err.to_string())?,
        _ = tokio::signal::ctrl_c() => {
            eprintln!("stopping: saving the running recordings");
            tokio::task::spawn_blocking(move || hub.stop_all())
                .await
                .map_err(|err| err.to_string())?;
        }
    }
    Ok(())
}
