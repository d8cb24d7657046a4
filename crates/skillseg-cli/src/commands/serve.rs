//! `skillseg serve`: the live task representation in the browser (crate `skillseg-server`).

use skillseg_server::guard::DEFAULT_IDLE_TIMEOUT;
use skillseg_server::models::LoadedModel;
use skillseg_server::{
    Guard, Replay, RustlsConfig, ServerConfig, SimulatedTask, SimulationRequest, StartSource, Token,
};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `skillseg serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file from `skillseg train`; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Address to listen on; loopback unless another one is given explicitly. Port 0 picks a
    /// free port.
    #[arg(long, default_value = skillseg_server::DEFAULT_ADDR)]
    pub addr: SocketAddr,
    /// Replay this demonstration (CSV of any layout, Parquet, or rosbag2 bag) into a new
    /// session right away. Uploads from the page that are not CSV v1 are read through
    /// `--columns` too.
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// Replay speed, times real time.
    #[arg(long, default_value_t = 1.0, requires = "replay")]
    pub speed: f64,
    /// Directory of the saved sessions (created if missing).
    #[arg(long, default_value = "skillseg-sessions")]
    pub sessions: PathBuf,
    /// Directory of the models adapted from the page (and of those a new session can start
    /// from); default `SESSIONS/models`.
    #[arg(long, value_name = "DIR")]
    pub models: Option<PathBuf>,
    #[command(flatten)]
    pub access: AccessArgs,
}

/// Who may use the server: the token, further host names, HTTPS, the idle timeout.
#[derive(clap::Args, Default)]
pub struct AccessArgs {
    /// Read the token from this file; if it does not exist, generate one and write it there
    /// (mode 0600), so every start has the same token. Without it, a new token each start.
    #[arg(long, value_name = "PATH", conflicts_with = "no_token")]
    pub token_file: Option<PathBuf>,
    /// Ask for no token (loopback addresses only; every other user of this machine can then
    /// use the server).
    #[arg(long)]
    pub no_token: bool,
    /// Also answer to this host name (as it is in the browser's address bar), e.g. the
    /// machine's name on the lab network or behind a reverse proxy. Repeatable.
    #[arg(long, value_name = "NAME")]
    pub allow_host: Vec<String>,
    /// Serve HTTPS with this certificate chain (PEM); needs --tls-key.
    #[arg(long, value_name = "PEM", requires = "tls_key")]
    pub tls_cert: Option<PathBuf>,
    /// The private key of --tls-cert (PEM, unencrypted).
    #[arg(long, value_name = "PEM", requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
    /// Seconds a request may send nothing before the server ends it: a robot driver that
    /// stops sending without closing ends its recording (the samples are kept).
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_IDLE_TIMEOUT.as_secs_f64())]
    pub idle_timeout: f64,
}

impl AccessArgs {
    /// The guard and TLS configuration; reads the token and certificate files.
    fn resolve(&self, addr: SocketAddr) -> anyhow::Result<(Guard, Option<RustlsConfig>)> {
        let token = match (&self.token_file, self.no_token) {
            (_, true) => None,
            (Some(path), false) => Some(Token::from_file(path).map_err(anyhow::Error::msg)?),
            (None, false) => Some(Token::generate().map_err(anyhow::Error::msg)?),
        };
        let idle = Duration::try_from_secs_f64(self.idle_timeout)
            .ok()
            .filter(|idle| !idle.is_zero())
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "--idle-timeout {} is not a positive number of seconds",
                    self.idle_timeout
                )
            })?;
        let mut guard = Guard::new(addr, token)
            .map_err(anyhow::Error::msg)?
            .with_idle_timeout(idle);
        for name in &self.allow_host {
            guard = guard.allow_host(name).map_err(anyhow::Error::msg)?;
        }
        let tls = match (&self.tls_cert, &self.tls_key) {
            (Some(cert), Some(key)) => {
                Some(skillseg_server::tls::load(cert, key).map_err(anyhow::Error::msg)?)
            }
            _ => None,
        };
        Ok((guard, tls))
    }
}

/// Runs `skillseg serve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // The files are checked before a model is trained or loaded.
    let start = match &args.replay {
        Some(path) => Some(StartSource::Replay(Replay {
            speed: skillseg_server::sources::check_speed(args.speed).map_err(anyhow::Error::msg)?,
            source: path.display().to_string(),
            samples: crate::data::read_demonstration(path)?.into_parts().1,
        })),
        None => None,
    };
    serve(args, start)
}

/// Starts the server with the built-in simulated live demonstration (`skillseg demo --live`),
/// its sessions in `./skillseg-sessions`, with a new token.
pub fn live_demo(user: u32, rate: f64, addr: SocketAddr) -> anyhow::Result<()> {
    let args = Args {
        model: None,
        addr,
        replay: None,
        speed: 1.0,
        sessions: PathBuf::from("skillseg-sessions"),
        models: None,
        access: AccessArgs {
            idle_timeout: DEFAULT_IDLE_TIMEOUT.as_secs_f64(),
            ..AccessArgs::default()
        },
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
    let (guard, tls) = args.access.resolve(args.addr)?;
    let (file, reference) = crate::commands::adapt::base_model_file(args.model.as_deref())?;
    skillseg_server::serve(ServerConfig {
        guard,
        tls,
        sessions: args.sessions,
        model: LoadedModel::base(file, reference),
        models: args.models,
        start,
        columns: crate::data::column_map().clone(),
    })
    .map_err(anyhow::Error::msg)
}
