//! Helpers shared by the server's integration tests: a trained model, a held-out
//! demonstration, scratch directories and requests against the router, sent as the page or a
//! driver would (the right Host, the token, each route's media type).
#![allow(dead_code)] // each test binary uses its own subset

use axum::Router;
use axum::body::Body;
use axum::http::{Request, StatusCode, request};
use http_body_util::BodyExt;
use skillseg_core::Demonstration;
use skillseg_recognize::{
    HeldOutSimulation, Lineage, ModelFile, ModelReference, RecognizerModel, RecognizerParams,
    WeightedTrainingSet,
};
use skillseg_server::models::{LoadedModel, Models};
use skillseg_server::routes::router;
use skillseg_server::session::Hub;
use skillseg_server::{Guard, ServerConfig, Token};
use skillseg_sim::{SimParams, StampingStrategy, TaskKind};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};
use tower::ServiceExt;

fn simulation(users: u32, kinds: Vec<TaskKind>) -> SimParams {
    SimParams {
        users,
        seed: 7,
        rate_hz: 50.0,
        kinds,
        ..SimParams::default()
    }
}

/// A model file trained on simulated users 1 and 2, with its training set (so it can be
/// adapted) and a held-out check of one recording (user 3's stamping task), cached in the
/// target directory across runs (training takes a while; a cache that no longer parses, or
/// whose training set a build with other features wrote, is retrained).
pub fn model_file() -> &'static ModelFile {
    static FILE: OnceLock<ModelFile> = OnceLock::new();
    FILE.get_or_init(|| {
        let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
            "server-test-model-file-{}.json",
            env!("CARGO_PKG_VERSION")
        ));
        if let Ok(file) = skillseg_io::read_json::<ModelFile>(&cache)
            && file
                .training
                .as_ref()
                .is_some_and(|set| set.decode().is_ok())
        {
            return file;
        }
        let params = simulation(
            2,
            vec![TaskKind::Batches, TaskKind::Stamping, TaskKind::Assembly],
        );
        let demos: Vec<_> = skillseg_sim::simulate(&params, &|_, _| {})
            .unwrap()
            .into_iter()
            .map(|demo| demo.demonstration)
            .collect();
        let recognizer = RecognizerParams::default();
        let set = recognizer.training_set(&demos, &|_, _, _| {}).unwrap();
        let model = recognizer.fit_set(&set, &|_, _, _| {}).unwrap();
        let lineage = Lineage {
            held_out: Some(HeldOutSimulation {
                seed: 7,
                rate_hz: 50.0,
                users: vec![3],
                kinds: vec!["stamping".to_owned()],
                // The bench, as `simulation` simulates it.
                families: vec!["bench".to_owned()],
            }),
            adaptations: Vec::new(),
        };
        let file = ModelFile::with_training(
            model,
            "test model: simulated users 1 and 2, seed 7".to_owned(),
            &WeightedTrainingSet::new(&set),
            lineage,
        );
        skillseg_io::write_json(&cache, &file).unwrap();
        file
    })
}

/// The recogniser of [`model_file`].
pub fn model() -> Arc<RecognizerModel> {
    static MODEL: OnceLock<Arc<RecognizerModel>> = OnceLock::new();
    MODEL
        .get_or_init(|| Arc::new(model_file().model.clone()))
        .clone()
}

/// [`model_file`] as a server's base model.
pub fn base_model() -> LoadedModel {
    LoadedModel::base(
        model_file().clone(),
        ModelReference {
            name: "test-model.json".to_owned(),
            sha256: "0".repeat(64),
        },
    )
}

/// A hub over `directory` whose base model can be adapted, its models in `models`.
pub fn adaptable_hub(directory: &Path, models: &Path) -> Arc<Hub> {
    Arc::new(Hub::with_models(
        directory.to_owned(),
        Models::new(models.to_owned(), base_model()),
    ))
}

/// The stamping task of user 3, whom the model never saw (instructed strategy: pick, three
/// presses, place).
pub fn held_out_stamping() -> Demonstration {
    let params = simulation(3, vec![TaskKind::Stamping]);
    skillseg_sim::simulate_stamping(&params, 3, Some(StampingStrategy::Instructed))
        .unwrap()
        .demonstration
}

/// A demonstration as CSV v1 text, without labels (as a robot would record it).
pub fn csv_of(demo: &Demonstration) -> Vec<u8> {
    let mut writer = skillseg_io::DemoWriter::new(Vec::new(), false).unwrap();
    for sample in demo.samples() {
        writer.push(sample, None).unwrap();
    }
    writer.into_inner().unwrap()
}

/// A scratch directory of its own for each test.
pub fn scratch(name: &str) -> PathBuf {
    let directory = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&directory);
    std::fs::create_dir_all(&directory).unwrap();
    directory
}

/// A hub over `directory` with the test model.
pub fn hub(directory: &Path) -> Arc<Hub> {
    Arc::new(Hub::new(directory.to_owned(), model()))
}

/// The token of the test servers.
pub const TOKEN: &str = "test-token-0123456789";
/// The address the in-process test servers pretend to be bound to (the requests' Host).
pub const HOST: &str = "127.0.0.1:8080";

/// The guard of the in-process test servers: [`TOKEN`] at [`HOST`].
pub fn guard() -> Guard {
    Guard::new(HOST.parse().unwrap(), Some(Token::parse(TOKEN).unwrap())).unwrap()
}

/// The application over `hub` behind [`guard`].
pub fn guarded(hub: Arc<Hub>) -> Router {
    router(hub, guard())
}

/// A request as the page or a driver sends it: Host, token and, for a body, the media type of
/// its route (CSV for replay, NDJSON for a stream, JSON elsewhere).
pub fn request(method: &str, uri: &str) -> request::Builder {
    let route = uri.split('?').next().unwrap_or_default();
    let media_type = if route.ends_with("/replay") {
        "text/csv"
    } else if route.ends_with("/stream") {
        "application/x-ndjson"
    } else {
        "application/json"
    };
    Request::builder()
        .method(method)
        .uri(uri)
        .header("host", HOST)
        .header("authorization", format!("Bearer {TOKEN}"))
        .header("content-type", media_type)
}

/// Sends a request to the app; returns the status and the body parsed as JSON (null if empty
/// or not JSON).
pub async fn call(
    app: &Router,
    method: &str,
    uri: &str,
    body: impl Into<Body>,
) -> (StatusCode, serde_json::Value) {
    send(app, request(method, uri).body(body.into()).unwrap()).await
}

/// Sends a request built by hand; the status and the body as JSON (null if empty or not JSON).
pub async fn send(app: &Router, request: Request<Body>) -> (StatusCode, serde_json::Value) {
    let response = app.clone().oneshot(request).await.unwrap();
    let status = response.status();
    let bytes = response.into_body().collect().await.unwrap().to_bytes();
    let value = serde_json::from_slice(&bytes).unwrap_or(serde_json::Value::Null);
    (status, value)
}

/// Creates a session and returns its id.
pub async fn new_session(app: &Router) -> String {
    let (status, body) = call(app, "POST", "/api/sessions", "{}").await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    body["id"].as_str().unwrap().to_owned()
}

/// Waits until the session records nothing and returns its view.
pub async fn until_idle(app: &Router, id: &str) -> serde_json::Value {
    let started = Instant::now();
    loop {
        let (status, view) = call(app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
        assert_eq!(status, StatusCode::OK, "{view}");
        if view["live_take"].is_null() && !view["takes"].as_array().unwrap().is_empty() {
            return view;
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the recording did not finish"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The labels of the program the page shows.
pub fn program_labels(view: &serde_json::Value) -> Vec<String> {
    view["program"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["label"].as_str().unwrap().to_owned())
        .collect()
}

/// A line of the robot-driver protocol at `time` of a simple recording: free motion,
/// then a press of 20 N from 2 s to 4 s.
pub fn wire_line(time: f64) -> String {
    let force = if (2.0..4.0).contains(&time) {
        -20.0
    } else {
        0.0
    };
    serde_json::json!({
        "time": time,
        "position": [0.4 + 0.01 * time, 0.0, 0.2],
        "orientation": [0.0, 1.0, 0.0, 0.0],
        "force": [0.0, 0.0, force],
        "torque": [0.0, 0.0, 0.0],
        "gripper_width": 0.085,
        "gripper_state": -1
    })
    .to_string()
}

/// A server over the sessions of `directory` (and its default models directory) with the
/// test model, plain HTTP, no source started.
pub fn server_config(directory: &Path, guard: Guard) -> ServerConfig {
    ServerConfig {
        guard,
        tls: None,
        sessions: directory.join("sessions"),
        model: base_model(),
        models: None,
        start: None,
        columns: Default::default(),
    }
}

/// A path as an environment value (test paths are UTF-8).
pub fn path_text(path: &Path) -> &str {
    path.to_str().expect("test paths are UTF-8")
}

/// Runs the browser script `script` of `e2e` with `env` and returns its standard output,
/// which it also prints; a failing script fails the test with both of its outputs.
pub fn run_node(e2e: &Path, script: &str, env: &[(&str, &str)]) -> String {
    let output = Command::new("node")
        .arg(script)
        .current_dir(e2e)
        .envs(env.iter().copied())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    println!("{stdout}");
    assert!(
        output.status.success(),
        "{script}: {stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}
