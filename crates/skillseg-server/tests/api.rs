//! The HTTP API in process: sources, live pushes, corrections, persistence and the limits.

mod common;

use axum::body::Body;
use axum::http::StatusCode;
use common::*;
use skillseg_core::Skill;
use skillseg_eval::skill_sequence;
use skillseg_server::routes::{MAX_REQUEST_BYTES, router};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replayed_stamping_demo_is_recognised_and_corrections_survive_a_restart() {
    let directory = scratch("api-replay");
    let app = router(hub(&directory));
    let id = new_session(&app).await;
    let demo = held_out_stamping();
    let (status, body) = call(
        &app,
        "POST",
        &format!("/api/sessions/{id}/replay?speed=1000"),
        csv_of(&demo),
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    // One source at a time.
    let (status, _) = call(
        &app,
        "POST",
        &format!("/api/sessions/{id}/replay"),
        csv_of(&demo),
    )
    .await;
    assert_eq!(status, StatusCode::CONFLICT);
    let view = until_idle(&app, &id).await;
    let truth: Vec<String> = skill_sequence(demo.labels().unwrap())
        .iter()
        .map(|s| s.name().to_owned())
        .collect();
    assert_eq!(program_labels(&view), truth);
    assert!(
        view["program"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["stage"] == "final")
    );
    assert_eq!(view["takes"][0]["accepted"], demo.len());
    let points = view["takes"][0]["points"].as_array().unwrap().len();
    assert!(points > 0 && points <= demo.len(), "{points} plot points");

    // Relabel the first press, merge the last two skills, split the first move, undo the
    // split, redo it.
    let press = truth.iter().position(|s| s == "press").unwrap();
    let edit = |body: serde_json::Value| {
        let app = app.clone();
        let id = id.clone();
        async move {
            call(
                &app,
                "POST",
                &format!("/api/sessions/{id}/edit"),
                body.to_string(),
            )
            .await
        }
    };
    let (status, state) =
        edit(serde_json::json!({"op": "relabel", "position": press, "label": "contour"})).await;
    assert_eq!(status, StatusCode::OK, "{state}");
    assert_eq!(state["program"][press]["label"], "contour");
    let last = truth.len() - 2;
    let (status, state) = edit(serde_json::json!({"op": "merge", "position": last})).await;
    assert_eq!(status, StatusCode::OK, "{state}");
    assert_eq!(program_labels(&state).len(), truth.len() - 1);
    let first = &view["program"][0];
    let middle = (first["start"].as_f64().unwrap() + first["end"].as_f64().unwrap()) / 2.0;
    let (status, state) =
        edit(serde_json::json!({"op": "split", "position": 0, "time": middle})).await;
    assert_eq!(status, StatusCode::OK, "{state}");
    assert_eq!(program_labels(&state).len(), truth.len());
    let (status, state) = edit(serde_json::json!({"op": "undo"})).await;
    assert_eq!(
        (status, program_labels(&state).len()),
        (StatusCode::OK, truth.len() - 1)
    );
    let (_, state) = edit(serde_json::json!({"op": "redo"})).await;
    assert_eq!(program_labels(&state).len(), truth.len());
    assert_eq!(state["can_redo"], false);
    // Bad edits are refused with a reason and change nothing.
    let (status, body) =
        edit(serde_json::json!({"op": "split", "position": 0, "time": -5.0})).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    let (status, _) = edit(serde_json::json!({"op": "delete", "position": 999})).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    let (status, _) = edit(serde_json::json!({"op": "merge", "position": usize::MAX})).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    let last_position = truth.len() - 1;
    let (status, _) = edit(serde_json::json!({"op": "merge", "position": last_position})).await;
    assert_eq!(
        status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "the last skill has no next one"
    );
    let (status, _) =
        edit(serde_json::json!({"op": "relabel", "position": 0, "label": "dance"})).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);

    // The export is the engine's schema and tiles.
    let (status, exported) = call(
        &app,
        "GET",
        &format!("/api/sessions/{id}/program.json"),
        Body::empty(),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    let program: skillseg_recognize::TaskProgram = serde_json::from_value(exported).unwrap();
    assert_eq!(program.segments[press + 1].label, Skill::Contour);
    assert_eq!(program.segments[0].start_index, 0);
    assert!(
        program
            .segments
            .windows(2)
            .all(|w| w[0].end_index == w[1].start_index)
    );
    assert_eq!(program.segments.last().unwrap().end_index, demo.len());

    // The time-line representation of [51]: Douglas-Peucker points and the gripper changes
    // of pick and place (fingers moving, then holding; moving, then empty).
    let (status, timeline) = call(
        &app,
        "GET",
        &format!("/api/sessions/{id}/timeline"),
        Body::empty(),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{timeline}");
    assert!(
        timeline["points"].as_array().unwrap().len() > 2,
        "{timeline}"
    );
    let changes: Vec<_> = timeline["gripper_events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["gripper"].as_str().unwrap())
        .collect();
    assert_eq!(changes, ["moving", "holding", "moving", "no_object"]);
    let (status, _) = call(
        &app,
        "GET",
        &format!("/api/sessions/{id}/timeline?epsilon=-1"),
        Body::empty(),
    )
    .await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);

    // A new server over the same directory shows the same session.
    let restarted = router(hub(&directory));
    let (status, again) = call(
        &restarted,
        "GET",
        &format!("/api/sessions/{id}"),
        Body::empty(),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(again["program"], state["program"]);
    assert_eq!(again["takes"][0]["accepted"], demo.len());
    let (_, list) = call(&restarted, "GET", "/api/sessions", Body::empty()).await;
    assert_eq!(list[0]["id"], id.as_str());
}

/// A line of the robot-driver protocol for sample `i` of a simple recording: free motion,
/// then a press of 20 N from 2 s to 4 s.
fn wire_line(time: f64) -> String {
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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_stream_survives_bad_lines_and_samples_and_can_replace_a_segment() {
    let directory = scratch("api-stream");
    let app = router(hub(&directory));
    let id = new_session(&app).await;
    let mut body: Vec<String> = (0..300).map(|i| wire_line(i as f64 * 0.02)).collect();
    body.insert(10, "{not json".to_owned());
    body.insert(20, wire_line(0.0)); // time going back: the recogniser rejects it
    body.insert(30, "x".repeat(10_000)); // too long
    let (status, report) = call(
        &app,
        "POST",
        &format!("/api/sessions/{id}/stream"),
        body.join("\n") + "\n",
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{report}");
    assert_eq!(report["samples"], 301);
    assert_eq!(report["bad_lines"], 2);
    assert_eq!(report["errors"][0]["line"], 11);
    let view = until_idle(&app, &id).await;
    assert_eq!(view["takes"][0]["accepted"], 300);
    assert_eq!(view["takes"][0]["rejected"], 1);
    let labels = program_labels(&view);
    assert!(!labels.is_empty());

    // A recording without a single good sample leaves the session free for a real one.
    let empty = new_session(&app).await;
    let stream_into = |id: &str| format!("/api/sessions/{id}/stream");
    let (status, _) = call(&app, "POST", &stream_into(&empty), "garbage\n").await;
    assert_eq!(status, StatusCode::OK);
    until_idle(&app, &empty).await;
    let (status, _) = call(&app, "POST", &stream_into(&empty), wire_line(0.0)).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(until_idle(&app, &empty).await["takes"][0]["accepted"], 1);

    // A second recording is refused unless it replaces a segment.
    let stream = format!("/api/sessions/{id}/stream");
    let (status, _) = call(&app, "POST", &stream, wire_line(0.0)).await;
    assert_eq!(status, StatusCode::CONFLICT);
    let edit = format!("/api/sessions/{id}/edit");
    let (status, state) = call(&app, "POST", &edit, r#"{"op":"replace","position":0}"#).await;
    assert_eq!(
        (status, &state["pending_replace"]),
        (StatusCode::OK, &serde_json::json!(0))
    );
    let replacement: Vec<String> = (0..100)
        .map(|i| wire_line(10.0 + i as f64 * 0.02))
        .collect();
    // No newline after the last line: it counts all the same.
    let (status, report) = call(&app, "POST", &stream, replacement.join("\n")).await;
    assert_eq!(
        (status, &report["samples"]),
        (StatusCode::OK, &serde_json::json!(100))
    );
    let view = until_idle(&app, &id).await;
    assert!(view["pending_replace"].is_null());
    assert_eq!(view["program"][0]["take"], 1);
    assert_eq!(view["program"][0]["label"], "move");
    let (_, exported) = call(
        &app,
        "GET",
        &format!("/api/sessions/{id}/program.json"),
        Body::empty(),
    )
    .await;
    let program: skillseg_recognize::TaskProgram = serde_json::from_value(exported).unwrap();
    assert!(
        program
            .segments
            .windows(2)
            .all(|w| w[0].end_index == w[1].start_index)
    );
    // Undo puts the original segment back.
    let (_, state) = call(&app, "POST", &edit, r#"{"op":"undo"}"#).await;
    assert_eq!(program_labels(&state), labels);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_simulated_demo_runs_and_can_be_stopped() {
    let directory = scratch("api-simulate");
    let app = router(hub(&directory));
    let id = new_session(&app).await;
    let simulate = format!("/api/sessions/{id}/simulate");
    let (status, body) = call(&app, "POST", &simulate, r#"{"task":"stamping","user":4}"#).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (status, body) = call(
        &app,
        "POST",
        &format!("/api/sessions/{id}/stop"),
        Body::empty(),
    )
    .await;
    assert_eq!(
        (status, &body["stopped"]),
        (StatusCode::OK, &serde_json::json!(true))
    );
    let view = until_idle(&app, &id).await;
    let accepted = view["takes"][0]["accepted"].as_u64().unwrap();
    // Half a second of a 50 Hz demonstration at real time, not the whole of it.
    assert!((1..200).contains(&accepted), "{accepted} samples");
    assert_eq!(view["takes"][0]["finished"], true);
    for bad in [
        r#"{"task":"stamping","speed":0}"#,
        r#"{"task":"stamping","user":99}"#,
        r#"{"task":"juggling"}"#,
        r#"{"task":"stamping","rate":5}"#,
    ] {
        let (status, _) = call(&app, "POST", &simulate, bad).await;
        assert!(status.is_client_error(), "{bad}: {status}");
    }
}

#[tokio::test]
async fn session_ids_cannot_reach_outside_the_sessions_directory() {
    let directory = scratch("api-ids");
    let app = router(hub(&directory));
    std::fs::write(directory.join("secret.json"), "{}").unwrap();
    for bad in [
        "..",
        "..%2Fsecret",
        "%2E%2E",
        "Session",
        "a.b",
        "%2Fetc%2Fpasswd",
    ] {
        let (status, _) = call(&app, "GET", &format!("/api/sessions/{bad}"), Body::empty()).await;
        assert!(
            status == StatusCode::BAD_REQUEST || status == StatusCode::NOT_FOUND,
            "{bad}: {status}"
        );
        let (status, _) = call(
            &app,
            "POST",
            &format!("/api/sessions/{bad}/edit"),
            r#"{"op":"undo"}"#,
        )
        .await;
        assert!(status.is_client_error(), "{bad}: {status}");
    }
    let (status, _) = call(&app, "GET", "/api/sessions/no-such-session", Body::empty()).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    // Nothing was created next to the sessions.
    let entries: Vec<_> = std::fs::read_dir(&directory).unwrap().collect();
    assert_eq!(entries.len(), 1);
}

#[tokio::test]
async fn oversized_requests_are_refused() {
    let directory = scratch("api-limits");
    let app = router(hub(&directory));
    let id = new_session(&app).await;
    let huge = format!(
        r#"{{"op":"undo","padding":"{}"}}"#,
        "x".repeat(MAX_REQUEST_BYTES)
    );
    let (status, _) = call(&app, "POST", &format!("/api/sessions/{id}/edit"), huge).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE);
    let (status, body) = call(
        &app,
        "POST",
        &format!("/api/sessions/{id}/replay"),
        "not,a,csv\n",
    )
    .await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        body["error"].as_str().unwrap().contains("upload.csv"),
        "{body}"
    );
}

#[tokio::test]
async fn the_page_and_its_assets_are_served() {
    let app = router(hub(&scratch("api-assets")));
    for (path, needle) in [
        ("/", "<svg id=\"timeline\""),
        ("/app.js", "EventSource"),
        ("/app.css", "--final"),
    ] {
        let request = axum::http::Request::get(path).body(Body::empty()).unwrap();
        let response = tower::ServiceExt::oneshot(app.clone(), request)
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        let bytes = http_body_util::BodyExt::collect(response.into_body())
            .await
            .unwrap()
            .to_bytes();
        assert!(String::from_utf8_lossy(&bytes).contains(needle), "{path}");
    }
    let (_, info) = call(&app, "GET", "/api/info", Body::empty()).await;
    assert_eq!(info["skills"].as_array().unwrap().len(), 10);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recording_cut_off_by_a_crash_comes_back_final_from_its_last_save() {
    let directory = scratch("api-crash");
    let running = hub(&directory);
    let app = router(running.clone());
    let id = new_session(&app).await;
    let demo = held_out_stamping();
    let replay = format!("/api/sessions/{id}/replay?speed=2");
    let (status, _) = call(&app, "POST", &replay, csv_of(&demo)).await;
    assert_eq!(status, StatusCode::ACCEPTED);
    tokio::time::sleep(Duration::from_millis(1500)).await;
    // What a checkpoint writes; then the "crash": another server opens the directory while
    // the first one is still recording.
    let handle = running.get(&id).unwrap();
    let saved = {
        let mut session = handle.lock();
        session.save(&handle.directory).unwrap();
        session.takes[0].samples.len()
    };
    assert!(saved > 0 && saved < demo.len(), "{saved} samples");
    let restarted = router(hub(&directory));
    let (status, view) = call(
        &restarted,
        "GET",
        &format!("/api/sessions/{id}"),
        Body::empty(),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{view}");
    assert_eq!(view["takes"][0]["accepted"], saved);
    assert_eq!(view["takes"][0]["finished"], true);
    let program = view["program"].as_array().unwrap();
    assert!(!program.is_empty());
    assert!(program.iter().all(|s| s["stage"] == "final"));
    assert_eq!(program.last().unwrap()["end_index"], saved);
    handle.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_kilohertz_input_is_pushed_decimated() {
    let directory = scratch("api-1khz");
    let app = router(hub(&directory));
    let id = new_session(&app).await;
    let simulate = format!("/api/sessions/{id}/simulate");
    let request = r#"{"task":"stamping","user":3,"rate":1000,"speed":1000}"#;
    let (status, body) = call(&app, "POST", simulate.as_str(), request).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    let view = until_idle(&app, &id).await;
    let take = &view["takes"][0];
    let samples = take["accepted"].as_u64().unwrap() as f64;
    let points = take["points"].as_array().unwrap();
    let seconds = points.last().unwrap()[0].as_f64().unwrap() - points[0][0].as_f64().unwrap();
    assert!(
        samples / seconds > 900.0,
        "{samples} samples in {seconds} s"
    );
    let rate = points.len() as f64 / seconds;
    assert!((45.0..=55.0).contains(&rate), "{rate} points per second");
    assert!(
        view["program"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s["label"] == "press")
    );
}
