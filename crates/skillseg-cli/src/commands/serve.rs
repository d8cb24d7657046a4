//! `skillseg serve`: the live task representation in the browser (crate `skillseg-server`).

use crate::commands::segment;
use skillseg_server::{Replay, ServerConfig, SimulatedTask, SimulationRequest, StartSource};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `skillseg serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file from `skillseg train`; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Address to listen on; loopback unless another one is given explicitly (the page has no
    /// login). Port 0 picks a free port.
    #[arg(long, default_value = skillseg_server::DEFAULT_ADDR)]
    pub addr: SocketAddr,
    /// Replay this demonstration CSV (or .csv.gz), or rosbag2 bag, into a new session right away.
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// Replay speed, times real time.
    #[arg(long, default_value_t = 1.0, requires = "replay")]
    pub speed: f64,
    /// Directory of the saved sessions (created if missing).
    #[arg(long, default_value = "skillseg-sessions")]
    pub sessions: PathBuf,
}

/// Runs `skillseg serve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // The file is checked before a model is trained or loaded.
    let start = match &args.replay {
        Some(path) if crate::data::is_bag(path) => Some(StartSource::Replay(Replay {
            speed: skillseg_server::sources::check_speed(args.speed).map_err(anyhow::Error::msg)?,
            source: path.display().to_string(),
            samples: crate::data::read_demonstration(path)?.into_parts().1,
        })),
        Some(path) => Some(StartSource::Replay(
            Replay::from_file(path, args.speed).map_err(anyhow::Error::msg)?,
        )),
        None => None,
    };
    serve(args, start)
}

/// Starts the server with the built-in simulated live demonstration (`skillseg demo --live`),
/// its sessions in `./skillseg-sessions`.
pub fn live_demo(user: u32, rate: f64, addr: SocketAddr) -> anyhow::Result<()> {
    let args = Args {
        model: None,
        addr,
        replay: None,
        speed: 1.0,
        sessions: PathBuf::from("skillseg-sessions"),
    };
    let simulation = SimulationRequest {
        task: SimulatedTask::Stamping,
        user,
        rate,
        speed: 1.0,
    };
    serve(args, Some(StartSource::Simulation(simulation)))
}

fn serve(args: Args, start: Option<StartSource>) -> anyhow::Result<()> {
    let model = Arc::new(segment::model_for(args.model.as_ref(), None)?);
    skillseg_server::serve(ServerConfig {
        addr: args.addr,
        sessions: args.sessions,
        model,
        start,
    })
    .map_err(anyhow::Error::msg)
}
