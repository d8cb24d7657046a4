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
    #[command(flatten)]
    pub ros2: Ros2Args,
}

/// Live ROS 2 topics.
#[derive(clap::Args, Default)]
pub struct Ros2Args {
    /// Record live ROS 2 topics (those of --topics, on ROS_DOMAIN_ID): each recording, from
    /// the first wrench message until none came for --ros2-idle seconds, into a new session.
    #[arg(long, conflicts_with = "replay")]
    pub ros2: bool,
    /// Seconds without a wrench message that end a ROS 2 recording.
    #[arg(long, value_name = "SECONDS", default_value_t = 2.0, requires = "ros2")]
    pub ros2_idle: f64,
    /// Publish the recognised task as std_msgs/msg/String JSON (the engine's schema) on
    /// /skillseg/task while recording.
    #[arg(long, requires = "ros2")]
    pub publish_task: bool,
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
            scene: skillseg_server::sources::scene_beside(path),
        })),
        None if args.ros2.ros2 => Some(ros2_source(&args.ros2)?),
        None => None,
    };
    serve(args, start)
}

/// Subscribes to the topic map's topics and hands each recording to the server.
#[cfg(feature = "ros2-live")]
fn ros2_source(args: &Ros2Args) -> anyhow::Result<StartSource> {
    use skillseg_ros2::live::{Live, LiveEvent, LiveOptions};
    use std::sync::Arc;
    use tokio::sync::mpsc;

    let idle = Duration::try_from_secs_f64(args.ros2_idle)
        .ok()
        .filter(|idle| !idle.is_zero())
        .ok_or_else(|| {
            anyhow::anyhow!(
                "--ros2-idle {} is not a positive number of seconds",
                args.ros2_idle
            )
        })?;
    let map = crate::data::topic_map();
    let options = LiveOptions {
        idle,
        ..LiveOptions::default()
    };
    let mut live = Live::open(map, &options).map_err(anyhow::Error::msg)?;
    let on_task = match args.publish_task {
        true => {
            let publisher = live.task_publisher().map_err(anyhow::Error::msg)?;
            let observer: skillseg_server::TaskObserver = Arc::new(move |task| {
                let published = serde_json::to_string(task)
                    .map_err(|err| err.to_string())
                    .and_then(|json| publisher.publish(json));
                if let Err(err) = published {
                    eprintln!("warning: ROS 2: {err}");
                }
            });
            Some(observer)
        }
        false => None,
    };
    eprintln!(
        "ROS 2: domain {}, recording from {} (pose {}, joints {}, gripper state {})",
        options.domain_id,
        map.wrench,
        map.pose.as_deref().unwrap_or_default(),
        map.gripper.joint_states,
        map.gripper.state.as_deref().unwrap_or_default()
    );
    let (recordings, received) = mpsc::channel(4);
    std::thread::Builder::new()
        .name("ros2".into())
        .spawn(move || {
            // Runs as long as the process: the server stops by ending the process.
            let stop = std::sync::atomic::AtomicBool::new(false);
            let mut current: Option<mpsc::Sender<skillseg_core::Sample>> = None;
            live.run(&stop, &mut |event| match event {
                LiveEvent::Started => {
                    let (samples, receiver) = mpsc::channel(8192);
                    current = recordings
                        .blocking_send(receiver)
                        .is_ok()
                        .then_some(samples);
                }
                LiveEvent::Sample(sample) => {
                    if let Some(samples) = &current {
                        let _ = samples.blocking_send(sample);
                    }
                }
                LiveEvent::Ended => current = None,
                LiveEvent::Warning(warning) => eprintln!("warning: ROS 2: {warning}"),
            });
        })?;
    Ok(StartSource::Live(skillseg_server::LiveSource {
        source: format!("ROS 2 {}", map.wrench),
        recordings: received,
        on_task,
    }))
}

#[cfg(not(feature = "ros2-live"))]
fn ros2_source(_: &Ros2Args) -> anyhow::Result<StartSource> {
    anyhow::bail!("this skillseg was built without live ROS 2 topics (cargo feature ros2-live)")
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
        ros2: Ros2Args::default(),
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
        columns: crate::data::column_map(),
    })
    .map_err(anyhow::Error::msg)
}
