//! The HTTP API in process: sources, live pushes, corrections, persistence and the limits.

mod common;

use axum::body::Body;
use axum::http::StatusCode;
use common::*;
use skillseg_core::Skill;
use skillseg_eval::skill_sequence;
use skillseg_server::routes::MAX_REQUEST_BYTES;
use skillseg_server::session::Hub;
use std::sync::{Arc, Weak};
use std::time::Duration;
use tower::ServiceExt;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replayed_stamping_demo_is_recognised_and_corrections_survive_a_restart() {
    let directory = scratch("api-replay");
    let app = guarded(hub(&directory));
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
    let restarted = guarded(hub(&directory));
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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_stream_survives_bad_lines_and_samples_and_can_replace_a_segment() {
    let directory = scratch("api-stream");
    let app = guarded(hub(&directory));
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
    let app = guarded(hub(&directory));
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
    let app = guarded(hub(&directory));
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
    let app = guarded(hub(&directory));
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
    let app = guarded(hub(&scratch("api-assets")));
    for (path, needle) in [
        ("/", "<svg id=\"timeline\""),
        ("/app.js", "EventSource"),
        ("/app.css", "--final"),
    ] {
        let request = axum::http::Request::get(path)
            .header("host", HOST)
            .body(Body::empty())
            .unwrap();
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
    let app = guarded(running.clone());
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
    let restarted = guarded(hub(&directory));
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
    let app = guarded(hub(&directory));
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

/// Waits (at most 10 s) until `condition` holds.
async fn eventually(what: &str, condition: impl Fn() -> bool) {
    let started = std::time::Instant::now();
    while !condition() {
        assert!(started.elapsed() < Duration::from_secs(10), "{what}");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_sessions_beyond_the_limit_are_evicted_listed_from_disk_and_reload_unchanged() {
    const LIMIT: usize = 2;
    let directory = scratch("api-evict");
    let hub = Arc::new(Hub::new(directory.clone(), model()).with_resident_limit(LIMIT));
    let app = guarded(Arc::clone(&hub));
    let recording: Vec<String> = (0..300).map(|i| wire_line(i as f64 * 0.02)).collect();
    let (mut ids, mut views) = (Vec::new(), Vec::new());
    for _ in 0..4 {
        let id = new_session(&app).await;
        assert!(hub.resident_sessions() <= LIMIT);
        let stream = format!("/api/sessions/{id}/stream");
        let (status, report) = call(&app, "POST", &stream, recording.join("\n")).await;
        assert_eq!(status, StatusCode::OK, "{report}");
        views.push(until_idle(&app, &id).await);
        assert!(hub.resident_sessions() <= LIMIT);
        ids.push(id);
    }
    assert!(program_labels(&views[0]).len() > 1, "{}", views[0]);

    // The first session was evicted long ago: the edits load it again. Delete a segment,
    // then relabel one and undo that, so both stacks of the edit log have something.
    let edit = format!("/api/sessions/{}/edit", ids[0]);
    for request in [
        r#"{"op":"delete","position":0}"#,
        r#"{"op":"relabel","position":0,"label":"contour"}"#,
        r#"{"op":"undo"}"#,
    ] {
        let (status, state) = call(&app, "POST", &edit, request).await;
        assert_eq!(status, StatusCode::OK, "{request}: {state}");
        assert!(hub.resident_sessions() <= LIMIT);
    }
    let edited = call(
        &app,
        "GET",
        &format!("/api/sessions/{}", ids[0]),
        Body::empty(),
    )
    .await
    .1;
    assert_eq!(
        program_labels(&edited).len(),
        program_labels(&views[0]).len() - 1
    );
    assert_ne!(
        edited["program"][0]["label"], "contour",
        "the relabel was not undone"
    );
    assert_eq!(
        (&edited["can_undo"], &edited["can_redo"]),
        (&true.into(), &true.into())
    );
    let edited_handle = Arc::downgrade(&hub.get(&ids[0]).unwrap());

    // Using the three others pushes the edited one out; each comes back as it was recorded.
    for (id, recorded) in ids.iter().zip(&views).skip(1) {
        let (status, view) = call(&app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(&view, recorded, "session {id} after a reload");
        assert!(hub.resident_sessions() <= LIMIT);
    }
    assert_eq!(Weak::strong_count(&edited_handle), 0, "not evicted");
    let (_, reloaded) = call(
        &app,
        "GET",
        &format!("/api/sessions/{}", ids[0]),
        Body::empty(),
    )
    .await;
    assert_eq!(reloaded, edited);
    // The undone relabel came back with it.
    let (status, state) = call(&app, "POST", &edit, r#"{"op":"redo"}"#).await;
    assert_eq!(status, StatusCode::OK, "{state}");
    assert_eq!(state["program"][0]["label"], "contour");

    // The list shows every session with its segments, without loading the evicted ones.
    let segments: Vec<usize> = std::iter::once(&edited)
        .chain(&views[1..])
        .map(|view| program_labels(view).len())
        .collect();
    let check_list = |list: &serde_json::Value| {
        let list = list.as_array().unwrap();
        assert_eq!(list.len(), ids.len(), "{list:?}");
        for (id, &count) in ids.iter().zip(&segments) {
            let summary = list.iter().find(|s| s["id"] == id.as_str()).unwrap();
            assert_eq!(summary["segments"], count, "{summary}");
            assert_eq!(summary["recording"], false, "{summary}");
        }
    };
    // With the samples out of reach, a list that loaded the evicted sessions would miss them.
    let chunks: Vec<_> = ids
        .iter()
        .flat_map(|id| std::fs::read_dir(directory.join(id)).unwrap())
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "csv"))
        .collect();
    assert!(chunks.len() >= ids.len());
    let away = |path: &std::path::Path| path.with_extension("away");
    chunks
        .iter()
        .for_each(|path| std::fs::rename(path, away(path)).unwrap());
    assert_eq!(hub.resident_sessions(), LIMIT);
    let (status, list) = call(&app, "GET", "/api/sessions", Body::empty()).await;
    assert_eq!(status, StatusCode::OK, "{list}");
    check_list(&list);
    assert_eq!(hub.resident_sessions(), LIMIT, "listing loaded sessions");
    chunks
        .iter()
        .for_each(|path| std::fs::rename(away(path), path).unwrap());

    // session.json written before it counted the segments: the list loads those sessions
    // to count them, and evicts them again like any other.
    for (id, &count) in ids.iter().zip(&segments) {
        let path = directory.join(id).join("session.json");
        let mut file: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let saved = file.as_object_mut().unwrap().remove("segments");
        assert_eq!(saved, Some(count.into()), "session {id}");
        std::fs::write(&path, file.to_string()).unwrap();
    }
    let (_, list) = call(&app, "GET", "/api/sessions", Body::empty()).await;
    check_list(&list);
    assert!(hub.resident_sessions() <= LIMIT);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recording_or_watched_session_stays_in_memory_until_it_is_idle() {
    let directory = scratch("api-evict-busy");
    let hub = Arc::new(Hub::new(directory, model()).with_resident_limit(1));
    let app = guarded(Arc::clone(&hub));
    let recording = new_session(&app).await;
    let simulate = format!("/api/sessions/{recording}/simulate");
    let (status, body) = call(&app, "POST", &simulate, r#"{"task":"stamping","user":4}"#).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    let recording_handle = Arc::downgrade(&hub.get(&recording).unwrap());
    let watched = new_session(&app).await;
    let request = request("GET", &format!("/api/sessions/{watched}/events"))
        .body(Body::empty())
        .unwrap();
    let events = app.clone().oneshot(request).await.unwrap();
    assert_eq!(events.status(), StatusCode::OK);
    let watched_handle = Arc::downgrade(&hub.get(&watched).unwrap());

    // Beyond the limit of one, an idle session goes at the next use; the busy two stay.
    let idle = new_session(&app).await;
    assert_eq!(hub.resident_sessions(), 3);
    let idle_handle = Arc::downgrade(&hub.get(&idle).unwrap());
    new_session(&app).await;
    assert_eq!(
        Weak::strong_count(&idle_handle),
        0,
        "the idle session stayed"
    );
    assert!(
        Weak::strong_count(&recording_handle) > 0,
        "recording evicted"
    );
    assert!(Weak::strong_count(&watched_handle) > 0, "watched evicted");
    assert_eq!(hub.resident_sessions(), 3);

    // Once the recording has ended and the page has gone, they go too, saved.
    let (status, _) = call(
        &app,
        "POST",
        &format!("/api/sessions/{recording}/stop"),
        Body::empty(),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    let recorded = until_idle(&app, &recording).await;
    drop(events);
    eventually("the recording thread did not end", || {
        Weak::strong_count(&recording_handle) == 1
    })
    .await;
    assert_eq!(
        Weak::strong_count(&watched_handle),
        1,
        "the event stream lives on"
    );
    new_session(&app).await;
    assert_eq!(hub.resident_sessions(), 1);
    assert_eq!(Weak::strong_count(&recording_handle), 0);
    assert_eq!(Weak::strong_count(&watched_handle), 0);
    let (_, reloaded) = call(
        &app,
        "GET",
        &format!("/api/sessions/{recording}"),
        Body::empty(),
    )
    .await;
    assert_eq!(reloaded, recorded);
    assert!(reloaded["takes"][0]["accepted"].as_u64().unwrap() > 0);
}

#[test]
fn eviction_saves_first_and_keeps_a_session_it_cannot_save() {
    let directory = scratch("api-evict-save");
    let hub = Hub::new(directory.clone(), model()).with_resident_limit(1);
    let handle = hub.create(None, None).unwrap();
    let id = handle.lock().id.clone();
    // A change made in memory only: eviction has to save it.
    handle.lock().name = "renamed".to_owned();
    let first = Arc::downgrade(&handle);
    drop(handle);

    // A file where the session directory was: the save fails, so the session stays.
    let session_directory = directory.join(&id);
    let moved = directory.join("moved-away");
    std::fs::rename(&session_directory, &moved).unwrap();
    std::fs::write(&session_directory, "").unwrap();
    hub.create(None, None).unwrap();
    assert_eq!(hub.resident_sessions(), 2);
    assert_eq!(Weak::strong_count(&first), 1, "evicted unsaved");

    std::fs::remove_file(&session_directory).unwrap();
    std::fs::rename(&moved, &session_directory).unwrap();
    hub.create(None, None).unwrap();
    assert_eq!(hub.resident_sessions(), 1);
    assert_eq!(Weak::strong_count(&first), 0, "not evicted");
    assert_eq!(hub.get(&id).unwrap().lock().name, "renamed");
}
