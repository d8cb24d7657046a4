//! End-to-end: the page in headless Chromium, driven by `e2e/live_ui.mjs` (playwright-core).
//! The browser logs in through the URL the server prints; a page of another origin
//! (`e2e/cross_origin.html`, served here on another port) then tries to record into, read and
//! edit sessions, and must fail. `e2e/execute.mjs` edits a press's force and runs the program
//! on the simulated robot.
//!
//! Needs `/usr/bin/chromium`, `node` and `npm ci` run in `e2e/`; without them the test prints
//! why and passes, unless `SKILLSEG_E2E=require` (as `.ci/run` sets) makes it fail.

mod common;

use axum::Router;
use axum::response::Html;
use axum::routing::get;
use common::*;
use skillseg_eval::skill_sequence;
use skillseg_server::{Guard, Server, Token};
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

/// The directory of the browser scripts, or `None` (the test skips) if the tools are missing
/// and not required.
fn browser_scripts() -> Option<std::path::PathBuf> {
    let e2e = Path::new(env!("CARGO_MANIFEST_DIR")).join("e2e");
    if let Some(why) = missing_tools(&e2e) {
        assert!(
            std::env::var("SKILLSEG_E2E").as_deref() != Ok("require"),
            "SKILLSEG_E2E=require but {why}"
        );
        eprintln!("skipping the browser test: {why}");
        return None;
    }
    Some(e2e)
}

#[test]
fn the_page_runs_an_edited_press_on_the_simulated_robot_at_the_new_force() {
    let Some(e2e) = browser_scripts() else {
        return;
    };
    let directory = scratch("e2e-execute");
    let artifacts = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e-artifacts");
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let (url, _stop, _served) = start_server(&runtime, &directory);
    run_node(
        &e2e,
        "execute.mjs",
        &[
            ("SKILLSEG_URL", url.as_str()),
            ("SKILLSEG_ARTIFACTS", path_text(&artifacts)),
        ],
    );
    assert!(artifacts.join("executed.png").is_file());
}

#[test]
fn the_page_shows_a_replayed_demo_live_and_keeps_a_relabel_across_a_reload() {
    let Some(e2e) = browser_scripts() else {
        return;
    };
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

    let stdout = run_node(
        &e2e,
        "live_ui.mjs",
        &[
            ("SKILLSEG_URL", url.as_str()),
            ("SKILLSEG_OTHER_ORIGIN", &attacker_url),
            ("SKILLSEG_CSV", path_text(&csv)),
            ("SKILLSEG_EXPECTED", &expected.join(",")),
            ("SKILLSEG_ARTIFACTS", path_text(&artifacts)),
        ],
    );
    assert!(artifacts.join("final.png").is_file());

    // A restart keeps the adapted model of the session and its lineage.
    let adapted = stdout
        .lines()
        .find_map(|line| line.strip_prefix("ADAPTED "))
        .expect("live_ui.mjs names the adapted session and model");
    let (session, model) = adapted.split_once(' ').unwrap();
    stop.send(()).unwrap();
    runtime.block_on(served).unwrap().unwrap();
    let (url, _stop, _served) = start_server(&runtime, &directory);
    run_node(
        &e2e,
        "after_restart.mjs",
        &[
            ("SKILLSEG_URL", url.as_str()),
            ("SKILLSEG_SESSION", session),
            ("SKILLSEG_MODEL", model),
            ("SKILLSEG_ARTIFACTS", path_text(&artifacts)),
        ],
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
        .block_on(Server::bind(server_config(directory, guard)))
        .unwrap();
    // What `skillseg serve` prints after "skillseg live UI: ".
    let url = server.url().to_owned();
    let (stop, stopped) = tokio::sync::oneshot::channel();
    let served = runtime.spawn(server.run(async {
        let _ = stopped.await;
    }));
    (url, stop, served)
}
