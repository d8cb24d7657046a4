//! Skill parameters, exchanging skills and running the program on the simulated robot,
//! through the HTTP API in process.

mod common;

use axum::Router;
use axum::body::Body;
use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};

/// A session with the simulated stamping demonstration of user 4, recorded to the end.
async fn simulated_stamping(app: &Router) -> (String, Value) {
    let id = new_session(app).await;
    let simulate = format!("/api/sessions/{id}/simulate");
    let request = r#"{"task":"stamping","user":4,"speed":1000}"#;
    let (status, body) = call(app, "POST", &simulate, request).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    let view = until_idle(app, &id).await;
    (id, view)
}

async fn edit(app: &Router, id: &str, request: Value) -> (StatusCode, Value) {
    call(
        app,
        "POST",
        &format!("/api/sessions/{id}/edit"),
        request.to_string(),
    )
    .await
}

async fn execute(app: &Router, id: &str) -> (StatusCode, Value) {
    call(app, "POST", &format!("/api/sessions/{id}/execute"), "{}").await
}

fn position_of(view: &Value, label: &str) -> usize {
    program_labels(view)
        .iter()
        .position(|l| l == label)
        .unwrap_or_else(|| panic!("no {label} in {:?}", program_labels(view)))
}

fn parameter(entry: &Value, name: &str) -> Value {
    entry["editable_parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no editable {name} in {entry}"))
        .clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_edited_press_force_is_what_the_simulated_robot_presses_with() {
    let directory = scratch("execute-press");
    let app = guarded(hub(&directory));
    let (id, view) = simulated_stamping(&app).await;
    assert_eq!(view["simulated_scene"], true);
    let press = position_of(&view, "press");
    let demonstrated = parameter(&view["program"][press], "target_force")["value"]
        .as_f64()
        .unwrap();
    // Clearly apart from what was demonstrated, so the run shows the edit, not the teacher.
    let wanted = (demonstrated * 1.6).round();

    let (status, state) = edit(
        &app,
        &id,
        json!({"op": "set_parameter", "position": press, "name": "target_force", "value": wanted}),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{state}");
    let force = parameter(&state["program"][press], "target_force");
    assert_eq!(force["value"], wanted);
    assert_eq!(force["original"], demonstrated, "the change is marked");
    assert_eq!(force["unit"], "N");
    assert_eq!(state["can_undo"], true);

    let (status, answer) = execute(&app, &id).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    let execution = &answer["execution"];
    assert_eq!(execution["running"], false);
    assert!(execution["error"].is_null(), "{execution}");
    let result = &execution["result"];
    let outcomes = result["outcomes"].as_array().unwrap();
    assert_eq!(outcomes.len(), program_labels(&view).len());
    let executed = &outcomes[press];
    assert_eq!(executed["skill"], "press");
    let peak = executed["achieved_force"].as_f64().unwrap();
    assert!(
        (peak - wanted).abs() <= 0.15 * wanted,
        "executed press peaked at {peak} N for {wanted} N"
    );
    assert_eq!(executed["success"], true, "{executed}");
    // The other presses keep the demonstrated forces.
    for (position, outcome) in outcomes.iter().enumerate() {
        if outcome["skill"] == "press" && position != press {
            let target = outcome["target_force"].as_f64().unwrap();
            assert!((target - wanted).abs() > 1e-9, "{outcome}");
        }
    }
    assert!(!result["points"].as_array().unwrap().is_empty());
    let executed_labels: Vec<_> = result["executed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["label"].as_str().unwrap().to_owned())
        .collect();
    assert!(executed_labels.contains(&"press".to_owned()));
    assert_eq!(
        result["check"]["program"].as_array().unwrap().len(),
        program_labels(&view).len()
    );
    assert!(
        !result["recognised"]["segments"]
            .as_array()
            .unwrap()
            .is_empty()
    );

    // Another edit makes the run outdated; the view says so.
    let (status, state) = edit(&app, &id, json!({"op": "undo"})).await;
    assert_eq!(status, StatusCode::OK, "{state}");
    assert_eq!(state["execution_outdated"], true);
    assert!(parameter(&state["program"][press], "target_force")["original"].is_null());
    let (_, state) = edit(&app, &id, json!({"op": "redo"})).await;
    assert_eq!(state["execution_outdated"], false);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_executed_press_follows_its_force_from_light_to_firm() {
    let directory = scratch("execute-press-sweep");
    let app = guarded(hub(&directory));
    let (id, view) = simulated_stamping(&app).await;
    let press = position_of(&view, "press");
    // From just above the recogniser's 5 N contact threshold (a lighter press is no contact to
    // it) to a firm one. At 3 N the touch-down impact alone overshoots: 3.6 N measured.
    for wanted in [6.0, 25.0, 50.0] {
        let set = json!({"op": "set_parameter", "position": press, "name": "target_force", "value": wanted});
        let (status, state) = edit(&app, &id, set).await;
        assert_eq!(status, StatusCode::OK, "{state}");
        let (status, answer) = execute(&app, &id).await;
        assert_eq!(status, StatusCode::OK, "{answer}");
        let outcome = &answer["execution"]["result"]["outcomes"][press];
        let peak = outcome["achieved_force"].as_f64().unwrap();
        eprintln!("press set to {wanted} N: executed peak {peak:.2} N");
        assert!(
            (peak - wanted).abs() <= 0.15 * wanted,
            "executed press peaked at {peak} N for {wanted} N"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parameter_edits_and_exchanges_are_checked_undone_and_saved() {
    let directory = scratch("execute-edits");
    let app = guarded(hub(&directory));
    let (id, view) = simulated_stamping(&app).await;
    let press = position_of(&view, "press");
    let moves = position_of(&view, "move");

    for (request, why) in [
        (
            json!({"op": "set_parameter", "position": press, "name": "target_force", "value": 1000.0}),
            "outside 1-100 N",
        ),
        (
            json!({"op": "set_parameter", "position": press, "name": "contact_point", "value": 1.0}),
            "not an editable parameter of press",
        ),
        (
            json!({"op": "exchange", "position": moves, "skill": "press"}),
            "move cannot be exchanged for press",
        ),
    ] {
        let (status, body) = edit(&app, &id, request.clone()).await;
        assert_eq!(
            status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{request}: {body}"
        );
        let message = body["error"].as_str().unwrap();
        assert!(message.contains(why), "{request}: {message}");
    }

    let (status, state) = edit(
        &app,
        &id,
        json!({"op": "exchange", "position": press, "skill": "slide"}),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{state}");
    let exchanged = &state["program"][press];
    assert_eq!(exchanged["label"], "slide");
    assert_eq!(exchanged["demonstrated"], "press");
    assert_eq!(exchanged["parameters"]["specific"]["type"], "slide");
    assert!(
        parameter(exchanged, "normal_force")["value"]
            .as_f64()
            .unwrap()
            > 0.0
    );

    let (_, exported) = call(
        &app,
        "GET",
        &format!("/api/sessions/{id}/program.json"),
        Body::empty(),
    )
    .await;
    assert_eq!(exported["segments"][press]["label"], "slide");
    assert_eq!(
        exported["segments"][press]["parameters"]["specific"]["type"],
        "slide"
    );
    // The robot slides there, with the normal force extracted for the slide.
    let (status, answer) = execute(&app, &id).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    let outcome = &answer["execution"]["result"]["outcomes"][press];
    eprintln!("the press carried out as a slide: {outcome}");
    assert_eq!(outcome["skill"], "slide");
    assert_eq!(
        outcome["target_force"],
        parameter(exchanged, "normal_force")["value"]
    );

    // A restart keeps the log; undo brings the press back with its own parameters.
    let app = guarded(hub(&directory));
    let (_, state) = call(&app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
    assert_eq!(state["program"][press]["label"], "slide");
    let (_, state) = edit(&app, &id, json!({"op": "undo"})).await;
    assert_eq!(state["program"][press]["label"], "press");
    assert_eq!(
        state["program"][press]["parameters"]["specific"]["type"],
        "press"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_session_without_a_simulated_scene_says_why_it_cannot_run() {
    let directory = scratch("execute-no-scene");
    let app = guarded(hub(&directory));
    let id = new_session(&app).await;
    let (status, body) = call(
        &app,
        "POST",
        &format!("/api/sessions/{id}/replay?speed=1000"),
        csv_of(&held_out_stamping()),
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    let view = until_idle(&app, &id).await;
    assert_eq!(view["simulated_scene"], false);
    let (status, body) = execute(&app, &id).await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    let message = body["error"].as_str().unwrap();
    assert!(
        message.contains("uploaded recording") && message.contains("no simulated scene"),
        "{message}"
    );
    let (status, body) = call(
        &app,
        "GET",
        &format!("/api/sessions/{id}/execute"),
        Body::empty(),
    )
    .await;
    assert_eq!((status, &body["execution"]), (StatusCode::OK, &Value::Null));
}

#[tokio::test]
async fn info_lists_the_editable_parameters_and_exchangeable_skills() {
    let directory = scratch("execute-info");
    let app = guarded(hub(&directory));
    let (status, info) = call(&app, "GET", "/api/info", Body::empty()).await;
    assert_eq!(status, StatusCode::OK);
    let press_force = info["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["skill"] == "press" && p["name"] == "target_force")
        .expect("the press force is editable");
    assert_eq!(press_force["unit"], "N");
    assert_eq!(
        info["exchangeable"],
        json!(["press", "slide", "contour", "peg_in_hole"])
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replayed_simulated_file_runs_in_the_scene_of_the_manifest_beside_it() {
    use skillseg_server::Replay;
    use skillseg_server::sources::scene_beside;
    use skillseg_server::sources::start_replay;
    use skillseg_sim::{Manifest, SimParams, TaskKind};
    let directory = scratch("execute-replay-file");
    let params = SimParams {
        users: 4,
        seed: 7,
        rate_hz: 50.0,
        kinds: vec![TaskKind::Stamping],
        ..SimParams::default()
    };
    let demo = skillseg_sim::simulate_stamping(&params, 4, None).unwrap();
    let file = directory.join("user4-stamping.csv");
    skillseg_io::write_demonstration(&file, &demo.demonstration).unwrap();
    let other = directory.join("unlisted.csv");
    skillseg_io::write_demonstration(&other, &demo.demonstration).unwrap();
    let manifest = Manifest::new(&params, std::slice::from_ref(&demo), |_| {
        "user4-stamping.csv".to_owned()
    });
    skillseg_io::write_json(directory.join("manifest.json"), &manifest).unwrap();

    let replay = Replay {
        source: file.display().to_string(),
        samples: demo.demonstration.samples().to_vec(),
        speed: 1000.0,
        scene: scene_beside(&file),
    };
    assert!(replay.scene.is_some(), "the manifest gives the scene");
    assert!(
        scene_beside(&other).is_none(),
        "a file the manifest does not list has no scene"
    );

    let sessions = hub(&directory.join("sessions"));
    let handle = sessions.create(None, None).unwrap();
    let id = handle.lock().id.clone();
    start_replay(&handle, replay).unwrap();
    drop(handle);
    let app = guarded(sessions);
    let view = until_idle(&app, &id).await;
    assert_eq!(view["simulated_scene"], true);
    let (status, answer) = execute(&app, &id).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    let result = &answer["execution"]["result"];
    let met = result["outcomes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["success"] == true)
        .count();
    eprintln!(
        "replayed file: {met} of {} skills met, recognised {}",
        result["outcomes"].as_array().unwrap().len(),
        result["check"]["recognised"]
    );
    assert!(met > 0, "{result}");

    // The scene is saved with the session: a restarted server can run it too.
    let app = guarded(hub(&directory.join("sessions")));
    let (_, view) = call(&app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
    assert_eq!(view["simulated_scene"], true);
}
