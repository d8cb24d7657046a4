//! End-to-end: the page in headless Chromium, driven by `e2e/live_ui.mjs` (playwright-core).
//! The browser logs in through the URL the server prints; a page of another origin
//! (`e2e/cross_origin.html`, served here on another port) then tries to record into, read and
//! edit sessions, and must fail.
//!
//! Needs `/usr/bin/chromium`, `node` and `npm ci` run in `e2e/`; without them the test prints
//! why and passes, unless `SKILLSEG_E2E=require` (as `.ci/run` sets) makes it fail.

mod common;

use axum::Router;
use axum::response::Html;
use axum::routing::get;
use common::*;
use skillseg_eval::skill_sequence;
use skillseg_server::{Guard, Server, ServerConfig, Token};
use std::path::Path;
use std::process::Command;

fn missing_tools(e2e: &Path) -> Option<String> {
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".to_owned());
    if !Path::new(&chromium).exists() {
        return Some(format!("{chromium} is not installed"));
    }
    if Command::new("node").arg("--version").output().is_err() {
        return Some("node is not installed".to_owned());
    }
    if !e2e.join("node_modules/playwright-core").is_dir() {
        return Some(format!(
            "playwright-core is not installed: run npm ci in {}",
            e2e.display()
        ));
    }
    None
}

#[test]
fn the_page_shows_a_replayed_demo_live_and_keeps_a_relabel_across_a_reload() {
    let e2e = Path::new(env!("CARGO_MANIFEST_DIR")).join("e2e");
    if let Some(why) = missing_tools(&e2e) {
        assert!(
            std::env::var("SKILLSEG_E2E").as_deref() != Ok("require"),
            "SKILLSEG_E2E=require but {why}"
        );
        eprintln!("skipping the browser test: {why}");
        return;
    }
    let directory = scratch("e2e");
    let demo = held_out_stamping();
    let csv = directory.join("user3-stamping.csv");
    std::fs::write(&csv, csv_of(&demo)).unwrap();
    let expected: Vec<&str> = skill_sequence(demo.labels().unwrap())
        .iter()
        .map(|s| s.name())
        .collect();
    let artifacts = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e-artifacts");

    let runtime = tokio::runtime::Runtime::new().unwrap();
    let (url, stop, served) = start_server(&runtime, &directory);

    // The other origin: same host, another port, so the browser even sends it the cookie
    // (same site); only the server's checks stand in the way.
    let recording = String::from_utf8(csv_of(&demo)).unwrap();
    let attacker = Router::new()
        .route(
            "/",
            get(|| async { Html(include_str!("../e2e/cross_origin.html")) }),
        )
        .route("/recording.csv", get(move || async move { recording }));
    let attacker_listener = runtime
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let attacker_url = format!("http://{}/", attacker_listener.local_addr().unwrap());
    runtime.spawn(async move { axum::serve(attacker_listener, attacker).await });

    let output = Command::new("node")
        .arg("live_ui.mjs")
        .current_dir(&e2e)
        .env("SKILLSEG_URL", &url)
        .env("SKILLSEG_OTHER_ORIGIN", &attacker_url)
        .env("SKILLSEG_CSV", &csv)
        .env("SKILLSEG_EXPECTED", expected.join(","))
        .env("SKILLSEG_ARTIFACTS", &artifacts)
        .output()
        .unwrap();
    println!("{}", String::from_utf8_lossy(&output.stdout));
    assert!(
        output.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(artifacts.join("final.png").is_file());

    // A restart keeps the adapted model of the session and its lineage.
    let stdout = String::from_utf8_lossy(&output.stdout);
    let adapted = stdout
        .lines()
        .find_map(|line| line.strip_prefix("ADAPTED "))
        .expect("live_ui.mjs names the adapted session and model");
    let (session, model) = adapted.split_once(' ').unwrap();
    stop.send(()).unwrap();
    runtime.block_on(served).unwrap().unwrap();
    let (url, _stop, _served) = start_server(&runtime, &directory);
    let output = Command::new("node")
        .arg("after_restart.mjs")
        .current_dir(&e2e)
        .env("SKILLSEG_URL", &url)
        .env("SKILLSEG_SESSION", session)
        .env("SKILLSEG_MODEL", model)
        .env("SKILLSEG_ARTIFACTS", &artifacts)
        .output()
        .unwrap();
    println!("{}", String::from_utf8_lossy(&output.stdout));
    assert!(
        output.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Binds a server over the sessions (and the default models directory) of `directory` with a
/// new token and serves it on `runtime` until the sender is used; returns the URL it prints.
fn start_server(
    runtime: &tokio::runtime::Runtime,
    directory: &Path,
) -> (
    String,
    tokio::sync::oneshot::Sender<()>,
    tokio::task::JoinHandle<Result<(), String>>,
) {
    let guard = Guard::new(
        "127.0.0.1:0".parse().unwrap(),
        Some(Token::generate().unwrap()),
    )
    .unwrap();
    let server = runtime
        .block_on(Server::bind(ServerConfig {
            guard,
            tls: None,
            sessions: directory.join("sessions"),
            model: base_model(),
            models: None,
            start: None,
            columns: Default::default(),
        }))
        .unwrap();
    // What `skillseg serve` prints after "skillseg live UI: ".
    let url = server.url().to_owned();
    let (stop, stopped) = tokio::sync::oneshot::channel();
    let served = runtime.spawn(server.run(async {
        let _ = stopped.await;
    }));
    (url, stop, served)
}
