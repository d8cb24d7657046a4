//! The page's adapt action over the HTTP API: refusals, adapting in the background, the
//! re-recognised takes, the models list, switching models, new sessions from an adapted model,
//! and a restart that keeps the adapted model and its lineage.

mod common;

use axum::Router;
use axum::body::Body;
use axum::http::StatusCode;
use common::*;
use skillseg_eval::skill_sequence;
use std::time::{Duration, Instant};

/// Replays user 3's stamping task into a new session and waits for it; returns the session
/// and the true skill sequence.
async fn recorded_session(app: &Router) -> (String, Vec<String>) {
    let id = new_session(app).await;
    let demo = held_out_stamping();
    let (status, body) = call(
        app,
        "POST",
        &format!("/api/sessions/{id}/replay?speed=1000"),
        csv_of(&demo),
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    until_idle(app, &id).await;
    let truth = skill_sequence(demo.labels().unwrap())
        .iter()
        .map(|s| s.name().to_owned())
        .collect();
    (id, truth)
}

/// Waits until the session's adaptation ends; returns its status.
async fn until_adapted(app: &Router, id: &str) -> serde_json::Value {
    let started = Instant::now();
    loop {
        let (status, body) = call(
            app,
            "GET",
            &format!("/api/sessions/{id}/adapt"),
            Body::empty(),
        )
        .await;
        assert_eq!(status, StatusCode::OK, "{body}");
        if body["adapt"]["running"] == false {
            return body["adapt"].clone();
        }
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "the adaptation did not finish: {body}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Relabels every press of the session as contour; returns the corrected sequence.
async fn relabel_presses(app: &Router, id: &str, truth: &[String]) -> Vec<String> {
    let mut corrected = truth.to_vec();
    for (position, label) in truth.iter().enumerate() {
        if label == "press" {
            let body =
                serde_json::json!({"op": "relabel", "position": position, "label": "contour"});
            let (status, state) = call(
                app,
                "POST",
                &format!("/api/sessions/{id}/edit"),
                body.to_string(),
            )
            .await;
            assert_eq!(status, StatusCode::OK, "{state}");
            corrected[position] = "contour".to_owned();
        }
    }
    corrected
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn adapting_learns_the_corrections_and_a_restart_keeps_the_model_and_its_lineage() {
    let directory = scratch("adapt-api");
    let (sessions, models) = (directory.join("sessions"), directory.join("models"));
    let app = guarded(adaptable_hub(&sessions, &models));
    let (id, truth) = recorded_session(&app).await;
    let view = until_idle(&app, &id).await;
    assert_eq!(program_labels(&view), truth);
    assert_eq!(view["model"], "base");

    // Nothing corrected: nothing to learn.
    let (status, body) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), "{}").await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    assert!(
        body["error"].as_str().unwrap().contains("no corrections"),
        "{body}"
    );

    let corrected = relabel_presses(&app, &id, &truth).await;
    assert!(corrected.contains(&"contour".to_owned()));
    let request = serde_json::json!({"held_out": "quick"}).to_string();
    let (status, body) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), request).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    assert_eq!(body["adapt"]["running"], true);
    // One adaptation at a time, and no edits meanwhile (the log is reset when it ends).
    let (status, _) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), "{}").await;
    assert_eq!(status, StatusCode::CONFLICT);

    let status = until_adapted(&app, &id).await;
    assert!(status["error"].is_null(), "{status}");
    let adapted = status["model"].as_str().unwrap().to_owned();
    assert_eq!(adapted, format!("{id}-1"));
    let check = &status["check"];
    assert_eq!(check["files"], 1, "{status}");
    assert!(check["before"].as_f64().unwrap() > 0.5, "{status}");
    assert_eq!(
        status["corrections"],
        corrected.iter().filter(|l| *l == "contour").count()
    );
    assert!(models.join(format!("{adapted}.json")).is_file());

    // The takes were recognised again with the adapted model: it labels the presses as the
    // teacher did, with no edit in the log.
    let (_, view) = call(&app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
    assert_eq!(view["model"], adapted.as_str());
    assert_eq!(program_labels(&view), corrected);
    assert_eq!(view["can_undo"], false);
    assert!(
        view["notice"].as_str().unwrap().contains("edit log"),
        "{view}"
    );

    // The models list has both, the adapted one with its lineage.
    let (status, list) = call(&app, "GET", "/api/models", Body::empty()).await;
    assert_eq!(status, StatusCode::OK, "{list}");
    let names: Vec<&str> = list["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["base", adapted.as_str()]);
    let lineage = &list["models"][1]["lineage"]["adaptations"];
    assert_eq!(lineage.as_array().unwrap().len(), 1);
    assert_eq!(lineage[0]["base"]["name"], "test-model.json");
    assert_eq!(
        lineage[0]["demonstrations"][0]["file"],
        format!("{id}/take-0")
    );

    // Switch back: the base model's recognition again.
    let body = serde_json::json!({"model": "base"}).to_string();
    let (status, view) = call(&app, "POST", &format!("/api/sessions/{id}/model"), body).await;
    assert_eq!(status, StatusCode::OK, "{view}");
    assert_eq!(view["model"], "base");
    assert_eq!(program_labels(&view), truth);
    let body = serde_json::json!({"model": "no-such-model"}).to_string();
    let (status, _) = call(&app, "POST", &format!("/api/sessions/{id}/model"), body).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    let body = serde_json::json!({"model": "../escape"}).to_string();
    let (status, _) = call(&app, "POST", &format!("/api/sessions/{id}/model"), body).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let body = serde_json::json!({"model": adapted}).to_string();
    let (status, view) = call(&app, "POST", &format!("/api/sessions/{id}/model"), body).await;
    assert_eq!(status, StatusCode::OK, "{view}");

    // A new session can start from the adapted model; an unknown one is refused.
    let body = serde_json::json!({"model": adapted}).to_string();
    let (status, created) = call(&app, "POST", "/api/sessions", body).await;
    assert_eq!(status, StatusCode::CREATED, "{created}");
    let second = created["id"].as_str().unwrap().to_owned();
    let body = serde_json::json!({"model": "nope"}).to_string();
    let (status, _) = call(&app, "POST", "/api/sessions", body).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    // A name that exists is never overwritten.
    let body = serde_json::json!({"name": adapted}).to_string();
    let (status, _) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), body).await;
    assert_eq!(
        status,
        StatusCode::CONFLICT,
        "no corrections yet, refused before the name"
    );

    // A restart: a new hub over the same directories reopens both sessions with the adapted
    // model and lists its lineage.
    drop(app);
    let app = guarded(adaptable_hub(&sessions, &models));
    let (_, view) = call(&app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
    assert_eq!(view["model"], adapted.as_str());
    assert_eq!(program_labels(&view), corrected);
    let (_, view) = call(
        &app,
        "GET",
        &format!("/api/sessions/{second}"),
        Body::empty(),
    )
    .await;
    assert_eq!(view["model"], adapted.as_str());
    let (_, list) = call(&app, "GET", "/api/models", Body::empty()).await;
    assert_eq!(
        list["models"][1]["lineage"]["adaptations"][0]["demonstrations"][0]["file"],
        format!("{id}/take-0")
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn adapting_is_refused_without_labels_or_a_training_set() {
    let directory = scratch("adapt-refusals");
    let app = guarded(adaptable_hub(
        &directory.join("sessions"),
        &directory.join("models"),
    ));
    // An empty session: no corrections, nothing labelled.
    let id = new_session(&app).await;
    let (status, body) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), "{}").await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    let (status, body) = call(
        &app,
        "GET",
        &format!("/api/sessions/{id}/adapt"),
        Body::empty(),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    assert!(body["adapt"].is_null());
    // Unknown fields and bad names are refused.
    let body = serde_json::json!({"weights": 3}).to_string();
    let (status, _) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), body).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    let body = serde_json::json!({"name": "../x"}).to_string();
    let (status, _) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), body).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);

    // Everything deleted: corrections, but no label left.
    let (id, truth) = recorded_session(&app).await;
    for _ in &truth {
        let body = serde_json::json!({"op": "delete", "position": 0}).to_string();
        let (status, state) = call(&app, "POST", &format!("/api/sessions/{id}/edit"), body).await;
        assert_eq!(status, StatusCode::OK, "{state}");
    }
    let (status, body) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), "{}").await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    assert!(
        body["error"].as_str().unwrap().contains("labels nothing"),
        "{body}"
    );

    // A model without training set cannot be adapted.
    let app = guarded(hub(&directory.join("plain")));
    let (id, truth) = recorded_session(&app).await;
    relabel_presses(&app, &id, &truth).await;
    let (status, body) = call(&app, "POST", &format!("/api/sessions/{id}/adapt"), "{}").await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    assert!(
        body["error"].as_str().unwrap().contains("training set"),
        "{body}"
    );
}
