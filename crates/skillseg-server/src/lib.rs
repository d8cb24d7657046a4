//! The live task representation in the browser (paper §2.6, Fig. 4, §4.4-4.6): a web server
//! that runs the online recogniser on a stream of samples and pushes the growing task to a
//! page, where the teacher checks it and corrects it.
//!
//! - [`session`]: sessions (recordings, recognition, corrections), saved atomically in their
//!   own directories, so they survive a page reload and a server restart;
//! - [`edit`]: the corrections (relabel, delete, merge, split, replace) and the program's
//!   changes (a skill parameter set, a skill exchanged) as one undoable log;
//! - [`parameters`]: which skill parameters can be edited, in which units, and which skills
//!   stand in for each other;
//! - [`execution`]: running the edited program on the simulated robot, in the scene of a
//!   simulated demonstration, and recognising the execution again;
//! - [`runner`]: the recording thread around the synchronous recogniser, replay pacing and
//!   the robot-driver protocol (`PROTOCOL.md`);
//! - [`sources`]: recorded files and the built-in simulated live demonstration;
//! - [`routes`]: the HTTP API, server-sent events and the embedded page;
//! - [`guard`]: who may use it: the token, the Host and Origin checks, idle request bodies;
//! - [`tls`]: the certificate and key for HTTPS;
//! - [`plot`]: decimation of what the page draws;
//! - [`teach`]: a corrected session as labelled demonstrations, for `skillseg adapt`;
//! - [`models`]: the base model and the adapted ones in the models directory;
//! - [`adapt`]: the page's adapt action, in the background, and switching models.

#![warn(missing_docs)]

pub mod adapt;
pub mod edit;
pub mod execution;
pub mod guard;
pub mod models;
pub mod parameters;
pub mod plot;
pub mod routes;
pub mod runner;
pub mod session;
pub mod sources;
pub mod teach;
pub mod tls;

use axum::Router;
use models::{LoadedModel, Models};
use session::Hub;
use std::path::PathBuf;
use std::sync::Arc;

pub use axum_server::tls_rustls::RustlsConfig;
pub use guard::{Guard, Token};
pub use runner::TaskObserver;
pub use sources::{LiveSource, Replay, SimulatedTask, SimulationRequest};

/// The address `skillseg serve` binds to by default: loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// What a server starts with.
pub struct ServerConfig {
    /// Where to listen, and who may use the server there.
    pub guard: Guard,
    /// Certificate and key for HTTPS ([`tls::load`]); plain HTTP without.
    pub tls: Option<RustlsConfig>,
    /// The directory holding one subdirectory per session.
    pub sessions: PathBuf,
    /// The model sessions recognise with unless they name another ([`models::BASE_MODEL`]).
    pub model: LoadedModel,
    /// The models directory (adapted models); `None`: [`session::default_models_directory`].
    pub models: Option<PathBuf>,
    /// A source to start in a new session right away.
    pub start: Option<StartSource>,
    /// How uploaded recordings that are not CSV v1 are read (`--columns`).
    pub columns: skillseg_tabular::ColumnMap,
}

/// A source started with the server.
pub enum StartSource {
    /// Replay of a recorded file.
    Replay(Replay),
    /// The built-in simulated live demonstration.
    Simulation(SimulationRequest),
    /// Recordings as they happen elsewhere (live ROS 2 topics), each into a new session.
    Live(LiveSource),
}

/// Binds, prints the page's address (with the token and the started session, if any) and
/// serves until Ctrl-C. Builds its own async runtime: the caller is synchronous.
pub fn serve(config: ServerConfig) -> Result<(), String> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|err| format!("cannot start the async runtime: {err}"))?;
    runtime.block_on(async {
        let server = Server::bind(config).await?;
        // The line tests and scripts look for; flushed so a pipe sees it at once.
        println!("skillseg live UI: {}", server.url());
        use std::io::Write;
        let _ = std::io::stdout().flush();
        server
            .run(async {
                let _ = tokio::signal::ctrl_c().await;
                eprintln!("stopping: saving the running recordings");
            })
            .await
    })
}

/// A bound server, not yet serving: its URL is known (the port too, when 0 was asked for).
pub struct Server {
    listener: std::net::TcpListener,
    tls: Option<RustlsConfig>,
    hub: Arc<Hub>,
    app: Router,
    idle_timeout: std::time::Duration,
    url: String,
}

impl Server {
    /// Opens the sessions, binds the address and starts the source, if any.
    pub async fn bind(config: ServerConfig) -> Result<Server, String> {
        std::fs::create_dir_all(&config.sessions)
            .map_err(|err| format!("{}: {err}", config.sessions.display()))?;
        let models = config
            .models
            .unwrap_or_else(|| session::default_models_directory(&config.sessions));
        let hub = Arc::new(
            Hub::with_models(config.sessions.clone(), Models::new(models, config.model))
                .with_columns(config.columns),
        );
        let requested = config.guard.addr();
        let listener = std::net::TcpListener::bind(requested)
            .and_then(|listener| listener.set_nonblocking(true).map(|()| listener))
            .map_err(|err| format!("cannot listen on {requested}: {err}"))?;
        let addr = listener
            .local_addr()
            .map_err(|err| format!("cannot read the bound address: {err}"))?;
        let guard = config.guard.bound_to(addr).with_https(config.tls.is_some());
        if !addr.ip().is_loopback() && config.tls.is_none() {
            eprintln!(
                "warning: listening on {addr}, reachable from other machines over plain HTTP: \
                 the token and the data cross the network readable by anyone on it; use \
                 --tls-cert/--tls-key or an HTTPS reverse proxy (README, Live UI)"
            );
        }
        let mut session = None;
        if let Some(start) = config.start {
            let replay = match start {
                StartSource::Replay(replay) => Some(replay),
                StartSource::Simulation(request) => Some(
                    tokio::task::spawn_blocking(move || request.simulate())
                        .await
                        .map_err(|err| err.to_string())??,
                ),
                StartSource::Live(live) => {
                    tokio::spawn(sources::run_live(Arc::clone(&hub), live));
                    None
                }
            };
            if let Some(replay) = replay {
                let handle = hub
                    .create(Some(replay.source.clone()), None)
                    .map_err(|err| err.to_string())?;
                sources::start_replay(&handle, replay).map_err(|err| err.to_string())?;
                session = Some(handle.lock().id.clone());
            }
        }
        let url = guard.url(session.as_deref());
        let idle_timeout = guard.idle_timeout();
        Ok(Server {
            listener,
            tls: config.tls,
            app: routes::router(Arc::clone(&hub), guard),
            hub,
            idle_timeout,
            url,
        })
    }

    /// The page's address: the token that logs a browser in, and the started session after
    /// `#`.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Serves until `shutdown` completes, then stops, finishes and saves every running
    /// recording.
    pub async fn run(self, shutdown: impl std::future::Future<Output = ()>) -> Result<(), String> {
        let Server {
            listener,
            tls,
            hub,
            app,
            idle_timeout: idle,
            url: _,
        } = self;
        let service = app.into_make_service();
        // A connection that sends no request within the idle timeout is closed, as is a body
        // that stops sending (see `guard`).
        let serving = async move {
            match tls {
                Some(tls) => {
                    axum_server::from_tcp_rustls(listener, tls)?
                        .first_request_timeout(idle)
                        .serve(service)
                        .await
                }
                None => {
                    axum_server::from_tcp(listener)?
                        .first_request_timeout(idle)
                        .serve(service)
                        .await
                }
            }
        };
        // No graceful wait for open connections: a page's event stream or a driver's stream
        // never ends by itself. Every running recording is stopped, finished and saved instead.
        tokio::select! {
            served = serving => served.map_err(|err| err.to_string())?,
            () = shutdown => {
                tokio::task::spawn_blocking(move || hub.stop_all())
                    .await
                    .map_err(|err| err.to_string())?;
            }
        }
        Ok(())
    }
}
