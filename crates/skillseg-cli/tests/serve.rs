//! `skillseg serve` through the binary: a replayed file is recognised in a session that a
//! restarted server still has.

mod common;

use common::{path, scratch, simulate_and_train, skillseg, text};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `skillseg serve`, killed when dropped.
struct Server {
    child: Child,
    /// `http://127.0.0.1:PORT/`, and the session started with it after `#`.
    url: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(args: &[&str]) -> Server {
    let mut command = Command::new(env!("CARGO_BIN_EXE_skillseg"));
    command
        .arg("serve")
        .args(["--addr", "127.0.0.1:0"])
        .args(args);
    start(command)
}

/// Starts a server command and waits for the line with its address.
fn start(mut command: Command) -> Server {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .trim()
        .strip_prefix("skillseg live UI: ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_owned();
    Server { child, url }
}

/// GET over plain HTTP/1.1; returns the body parsed as JSON.
fn get(server: &Server, route: &str) -> serde_json::Value {
    let authority = server
        .url
        .trim_start_matches("http://")
        .split('/')
        .next()
        .unwrap();
    let mut stream = TcpStream::connect(authority).unwrap();
    write!(
        stream,
        "GET {route} HTTP/1.1\r\nHost: {authority}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut response = String::new();
    stream.read_to_string(&mut response).unwrap();
    let (head, body) = response.split_once("\r\n\r\n").unwrap();
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    serde_json::from_str(body).unwrap()
}

#[test]
fn serve_replays_a_file_and_keeps_the_session_across_a_restart() {
    let out = scratch("serve-replay");
    let sessions = out.join("sessions");
    let (data, model, _) = simulate_and_train(
        &out,
        &["--users", "3", "--kinds", "batches,stamping"],
        "1,2",
    );
    let file = data.join("user3-stamping.csv");

    let server = serve(&[
        "--model",
        path(&model),
        "--sessions",
        path(&sessions),
        "--replay",
        path(&file),
        "--speed",
        "200",
    ]);
    let (_, id) = server
        .url
        .split_once('#')
        .expect("the URL names the session");
    let id = id.to_owned();
    let started = Instant::now();
    let view = loop {
        let view = get(&server, &format!("/api/sessions/{id}"));
        if view["live_take"].is_null() && view["takes"][0]["finished"] == true {
            break view;
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no end: {view}"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let program = view["program"].as_array().unwrap();
    assert!(program.iter().any(|s| s["label"] == "press"), "{view}");
    assert!(program.iter().all(|s| s["stage"] == "final"));
    drop(server);

    let restarted = serve(&["--model", path(&model), "--sessions", path(&sessions)]);
    assert!(!restarted.url.contains('#'));
    let list = get(&restarted, "/api/sessions");
    assert_eq!(list[0]["id"], id);
    assert_eq!(list[0]["segments"], program.len());
    let again = get(&restarted, &format!("/api/sessions/{id}"));
    assert_eq!(again["program"], view["program"]);
}

#[test]
fn serve_refuses_a_bad_replay_file_before_training() {
    let out = scratch("serve-bad-file");
    let file = out.join("bad.csv");
    std::fs::write(&file, "time,x\n1,2\n").unwrap();
    let result = skillseg(&["serve", "--replay", path(&file), "--sessions", path(&out)]);
    assert_eq!(result.status.code(), Some(2));
    let message = text(&result.stderr);
    assert!(message.contains("bad.csv"), "{message}");
    assert!(!message.contains("training"), "{message}");
}

#[test]
fn demo_live_streams_the_simulated_demonstration_into_a_saved_session() {
    let out = scratch("demo-live");
    let mut command = Command::new(env!("CARGO_BIN_EXE_skillseg"));
    command
        .args(["demo", "--live", "--addr", "127.0.0.1:0", "--user", "5"])
        .env("SKILLSEG_CACHE", out.join("cache"))
        .current_dir(&out);
    let server = start(command);
    let (_, id) = server
        .url
        .split_once('#')
        .expect("the URL names the live session");
    let id = id.to_owned();
    // The demonstration plays at real time: watch it grow for a few seconds.
    let accepted = |view: &serde_json::Value| view["takes"][0]["accepted"].as_u64().unwrap_or(0);
    let started = Instant::now();
    let first = loop {
        let view = get(&server, &format!("/api/sessions/{id}"));
        if accepted(&view) >= 50 {
            break view;
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "nothing recorded: {view}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(first["live_take"], 0, "{first}");
    assert!(
        first["takes"][0]["source"]
            .as_str()
            .is_some_and(|source| source.contains("user5")),
        "{first}"
    );
    std::thread::sleep(Duration::from_millis(1500));
    let later = get(&server, &format!("/api/sessions/{id}"));
    assert!(accepted(&later) >= accepted(&first) + 50, "{later}");
    // The session lives where the command was started.
    assert!(
        out.join("skillseg-sessions")
            .join(&id)
            .join("session.json")
            .is_file()
    );
}
