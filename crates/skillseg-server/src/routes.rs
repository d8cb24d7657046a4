//! The HTTP API and the embedded page. Every request passes the [`Guard`] first; every route
//! below `/api/sessions/{id}` validates the id before it touches the file system (see
//! [`crate::session::validate_id`]).

use crate::adapt::{self, AdaptRequest};
use crate::execution::DEFAULT_SEED;
use crate::guard::{self, Guard, IdleTimeout};
use crate::models::ModelError;
use crate::runner::{self, parse_wire_line};
use crate::session::{EditRequest, Hub, SessionError, SessionHandle};
use crate::sources::{self, SimulationRequest};
use axum::body::{Body, Bytes};
use axum::extract::{DefaultBodyLimit, FromRequest, Path, Query, Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;
use skillseg_core::Skill;
use std::convert::Infallible;
use std::sync::Arc;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::BroadcastStream;

/// Largest JSON request body.
pub const MAX_REQUEST_BYTES: usize = 64 * 1024;
/// Largest CSV upload for replay (about 20 minutes at 1 kHz).
pub const MAX_UPLOAD_BYTES: usize = 256 * 1024 * 1024;
/// Longest line of the robot-driver stream.
pub const MAX_STREAM_LINE_BYTES: usize = 4096;
/// Fastest replay, times real time.
pub const MAX_SPEED: f64 = 1000.0;
/// Douglas-Peucker tolerance of the time-line representation, metres (as in the evaluation).
pub const DEFAULT_TIMELINE_EPSILON: f64 = 0.01;
/// The media type of a replay upload.
pub const CSV_MEDIA_TYPE: &str = "text/csv";
/// The media type of a robot driver's stream.
pub const NDJSON_MEDIA_TYPE: &str = "application/x-ndjson";
/// Parse errors of a stream reported back in detail.
const REPORTED_ERRORS: usize = 10;

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const APP_CSS: &str = include_str!("../assets/app.css");

/// An error answer: a status and `{"error": message}`.
#[derive(Debug)]
pub struct ApiError(StatusCode, String);

impl From<SessionError> for ApiError {
    fn from(err: SessionError) -> Self {
        let status = match err {
            SessionError::InvalidId => StatusCode::BAD_REQUEST,
            SessionError::NotFound => StatusCode::NOT_FOUND,
            SessionError::Busy
            | SessionError::Adapting
            | SessionError::CannotAdapt(_)
            | SessionError::CannotExecute(_)
            | SessionError::AlreadyRecorded
            | SessionError::NotFinal(_)
            | SessionError::NothingTo(_) => StatusCode::CONFLICT,
            SessionError::NoSuchPosition(_) | SessionError::Edit(_) => {
                StatusCode::UNPROCESSABLE_ENTITY
            }
            SessionError::Storage(_) => StatusCode::INTERNAL_SERVER_ERROR,
            SessionError::Model(ref model) => match model {
                ModelError::InvalidName(_) => StatusCode::BAD_REQUEST,
                ModelError::NotFound(_) => StatusCode::NOT_FOUND,
                ModelError::Exists(_) => StatusCode::CONFLICT,
                ModelError::Storage(_) => StatusCode::INTERNAL_SERVER_ERROR,
            },
        };
        ApiError(status, err.to_string())
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.0, Json(serde_json::json!({"error": self.1}))).into_response()
    }
}

type ApiResult<T> = Result<T, ApiError>;

/// Runs blocking work (file access, simulation, Douglas-Peucker) off the async runtime.
async fn blocking<T: Send + 'static>(work: impl FnOnce() -> T + Send + 'static) -> ApiResult<T> {
    tokio::task::spawn_blocking(work)
        .await
        .map_err(|err| ApiError(StatusCode::INTERNAL_SERVER_ERROR, err.to_string()))
}

/// An answer to input that is well-formed but unusable.
fn unprocessable(message: String) -> ApiError {
    ApiError(StatusCode::UNPROCESSABLE_ENTITY, message)
}

/// Refuses a body that does not declare `expected` as its `Content-Type` (parameters such as
/// `charset` aside). Browsers send `text/plain` to other origins without asking first, so a
/// body that must declare its type cannot come from another site's page unasked.
fn require_media_type(headers: &HeaderMap, expected: &str) -> ApiResult<()> {
    let declared = headers
        .get(header::CONTENT_TYPE)
        .map(|value| String::from_utf8_lossy(value.as_bytes()).into_owned());
    let essence = declared
        .as_deref()
        .map(|value| value.split(';').next().unwrap_or_default().trim());
    if essence.is_some_and(|essence| essence.eq_ignore_ascii_case(expected)) {
        return Ok(());
    }
    Err(ApiError(
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        format!(
            "the body must be sent with Content-Type: {expected}, not {}",
            declared.as_deref().unwrap_or("none")
        ),
    ))
}

/// A CSV upload, its media type checked before the body is read.
struct CsvBody(Bytes);

impl<S: Send + Sync> FromRequest<S> for CsvBody {
    type Rejection = Response;

    async fn from_request(request: Request, state: &S) -> Result<Self, Self::Rejection> {
        require_media_type(request.headers(), CSV_MEDIA_TYPE)
            .map_err(IntoResponse::into_response)?;
        Bytes::from_request(request, state)
            .await
            .map(CsvBody)
            .map_err(IntoResponse::into_response)
    }
}

/// A robot driver's stream, its media type checked before the body is read.
struct NdjsonBody(Body);

impl<S: Send + Sync> FromRequest<S> for NdjsonBody {
    type Rejection = Response;

    async fn from_request(request: Request, _state: &S) -> Result<Self, Self::Rejection> {
        require_media_type(request.headers(), NDJSON_MEDIA_TYPE)
            .map_err(IntoResponse::into_response)?;
        Ok(NdjsonBody(request.into_body()))
    }
}

/// The application: page, assets and API over the sessions of `hub`, behind `guard`.
pub fn router(hub: Arc<Hub>, guard: Guard) -> Router {
    Router::new()
        .route("/", get(|| asset("text/html; charset=utf-8", INDEX_HTML)))
        .route(
            "/app.js",
            get(|| asset("text/javascript; charset=utf-8", APP_JS)),
        )
        .route(
            "/app.css",
            get(|| asset("text/css; charset=utf-8", APP_CSS)),
        )
        .route("/api/info", get(info))
        .route("/api/models", get(models))
        .route("/api/sessions", get(list).post(create))
        .route("/api/sessions/{id}", get(view))
        .route("/api/sessions/{id}/events", get(events))
        .route("/api/sessions/{id}/simulate", post(simulate))
        .route(
            "/api/sessions/{id}/replay",
            post(replay).layer(DefaultBodyLimit::max(MAX_UPLOAD_BYTES)),
        )
        .route("/api/sessions/{id}/stream", post(stream))
        .route("/api/sessions/{id}/stop", post(stop))
        .route("/api/sessions/{id}/edit", post(edit))
        .route("/api/sessions/{id}/adapt", get(adapt_status).post(adapt))
        .route("/api/sessions/{id}/model", post(switch_model))
        .route(
            "/api/sessions/{id}/execute",
            get(execution_status).post(execute),
        )
        .route("/api/sessions/{id}/program.json", get(export))
        .route("/api/sessions/{id}/timeline", get(timeline))
        .layer(DefaultBodyLimit::max(MAX_REQUEST_BYTES))
        .layer(axum::middleware::from_fn_with_state(
            Arc::new(guard),
            guard::check,
        ))
        .with_state(hub)
}

async fn asset(content_type: &'static str, body: &'static str) -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
}

/// The skills and their colours (the palette of `skillseg-plot`), the editable skill
/// parameters and the skills that can be exchanged for each other.
async fn info() -> impl IntoResponse {
    let skills: Vec<_> = Skill::CONCRETE
        .iter()
        .map(|&skill| {
            let (r, g, b) = skillseg_plot::skill_color(skill);
            serde_json::json!({"name": skill.name(), "color": format!("#{r:02x}{g:02x}{b:02x}")})
        })
        .collect();
    Json(serde_json::json!({
        "version": env!("CARGO_PKG_VERSION"),
        "skills": skills,
        "max_speed": MAX_SPEED,
        "parameters": crate::parameters::EDITABLE,
        "exchangeable": crate::parameters::EXCHANGEABLE,
    }))
}

async fn list(State(hub): State<Arc<Hub>>) -> ApiResult<impl IntoResponse> {
    Ok(Json(blocking(move || hub.list()).await?))
}

#[derive(Deserialize, Default)]
struct CreateRequest {
    name: Option<String>,
    /// The model to recognise with; the base model without one.
    model: Option<String>,
}

async fn create(
    State(hub): State<Arc<Hub>>,
    body: Option<Json<CreateRequest>>,
) -> ApiResult<impl IntoResponse> {
    let request = body.map(|Json(request)| request).unwrap_or_default();
    let handle = {
        let hub = Arc::clone(&hub);
        // The model may be read from its file first.
        blocking(move || hub.create(request.name, request.model.as_deref())).await??
    };
    let id = handle.lock().id.clone();
    Ok((StatusCode::CREATED, Json(serde_json::json!({"id": id}))))
}

/// The base model and the models directory's, with their lineage.
async fn models(State(hub): State<Arc<Hub>>) -> ApiResult<impl IntoResponse> {
    let directory = hub.models.directory().display().to_string();
    let models = blocking(move || hub.models.list()).await?;
    Ok(Json(
        serde_json::json!({"directory": directory, "models": models}),
    ))
}

/// Starts adapting the session's model from its corrections (`202`); progress comes as
/// `adapt` events and from `GET`.
async fn adapt(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    body: Option<Json<AdaptRequest>>,
) -> ApiResult<impl IntoResponse> {
    let request = body.map(|Json(request)| request).unwrap_or_default();
    let handle = session(&hub, id).await?;
    let started = Arc::clone(&handle);
    // Labelling the recordings and hashing them takes a moment: off the runtime.
    blocking(move || adapt::start(&hub, &started, request)).await??;
    let status = handle.lock().adapt.clone();
    Ok((
        StatusCode::ACCEPTED,
        Json(serde_json::json!({"adapt": status})),
    ))
}

async fn adapt_status(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let status = handle.lock().adapt.clone();
    Ok(Json(serde_json::json!({"adapt": status})))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SwitchRequest {
    model: String,
}

/// Recognises the session's takes with another model and makes it the session's; the edit
/// log is reset (see [`crate::adapt`]).
async fn switch_model(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    Json(request): Json<SwitchRequest>,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let switched = Arc::clone(&handle);
    blocking(move || {
        if switched.lock().adapting() {
            return Err(SessionError::Adapting);
        }
        let model = hub.models.get(&request.model)?;
        let edits = switched.lock().done.len();
        let notice = if edits == 0 {
            format!("recognised with the model {}", model.name)
        } else {
            format!(
                "recognised again with the model {}; the edit log ({edits} edit{}) was reset, \
                 as its edits named segments of the old recognition",
                model.name,
                if edits == 1 { "" } else { "s" }
            )
        };
        adapt::switch_model(&switched, model, notice)
    })
    .await??;
    let view = handle.lock().view();
    Ok(Json(view))
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ExecuteRequest {
    /// Seed of the robot's sensor noise and the trajectory models.
    seed: Option<u64>,
}

/// Runs the edited program on the simulated robot and answers when it has run; the pages
/// watching the session get `execution` events when it starts and ends.
async fn execute(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    body: Option<Json<ExecuteRequest>>,
) -> ApiResult<impl IntoResponse> {
    let seed = body
        .and_then(|Json(request)| request.seed)
        .unwrap_or(DEFAULT_SEED);
    let handle = session(&hub, id).await?;
    let plan = handle.lock().begin_execution(seed)?;
    handle.broadcast_execution();
    let model = Arc::clone(&handle.model().model);
    let running = Arc::clone(&handle);
    // A task of its own, so that a page leaving before the end does not drop the run half
    // done: the session must learn how it ended.
    tokio::spawn(async move {
        let outcome = tokio::task::spawn_blocking(move || plan.run(&model, seed))
            .await
            .unwrap_or_else(|err| Err(format!("the run broke off: {err}")));
        running.lock().end_execution(outcome);
        running.broadcast_execution();
        // The program view says whether the program changed since it ran.
        running.broadcast_program();
    })
    .await
    .map_err(|err| ApiError(StatusCode::INTERNAL_SERVER_ERROR, err.to_string()))?;
    let status = handle.lock().execution.clone();
    Ok(Json(serde_json::json!({"execution": status})))
}

async fn execution_status(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let status = handle.lock().execution.clone();
    Ok(Json(serde_json::json!({"execution": status})))
}

/// Looks a session up off the async runtime: the first access loads it from disk.
async fn session(hub: &Arc<Hub>, id: String) -> ApiResult<Arc<SessionHandle>> {
    let hub = Arc::clone(hub);
    blocking(move || hub.get(&id))
        .await?
        .map_err(ApiError::from)
}

async fn view(State(hub): State<Arc<Hub>>, Path(id): Path<String>) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let view = handle.lock().view();
    Ok(Json(view))
}

/// Server-sent events: first the whole session (`state`), then `live` updates while recording
/// and `program` after edits. A page that falls behind gets the whole session again.
async fn events(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    // Subscribe before the snapshot so nothing falls between; the page ignores points it has.
    let receiver = handle.events.subscribe();
    let full_state = |handle: &SessionHandle| {
        let message = serde_json::json!({"type": "state", "state": handle.lock().view()});
        Event::default().data(message.to_string())
    };
    let first = full_state(&handle);
    let updates = BroadcastStream::new(receiver).map(move |message| {
        Ok::<_, Infallible>(match message {
            Ok(text) => Event::default().data(&*text),
            Err(_lagged) => full_state(&handle),
        })
    });
    let stream = tokio_stream::once(Ok(first)).chain(updates);
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}

async fn simulate(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    Json(request): Json<SimulationRequest>,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let samples = blocking(move || request.simulate())
        .await?
        .map_err(unprocessable)?;
    sources::start_replay(&handle, samples)?;
    Ok(StatusCode::ACCEPTED)
}

#[derive(Deserialize)]
struct ReplayQuery {
    speed: Option<f64>,
}

/// Replays an uploaded CSV file (plain, not gzipped): CSV v1, or another layout read by
/// column name through the server's `--columns` map.
async fn replay(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    Query(query): Query<ReplayQuery>,
    CsvBody(body): CsvBody,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let speed = sources::check_speed(query.speed.unwrap_or(1.0)).map_err(unprocessable)?;
    let columns = hub.columns().clone();
    let samples = blocking(move || sources::parse_csv(&body, "upload.csv", &columns))
        .await?
        .map_err(unprocessable)?;
    let recording = sources::Replay {
        source: "uploaded recording".to_owned(),
        samples,
        speed,
        scene: None,
    };
    sources::start_replay(&handle, recording)?;
    Ok(StatusCode::ACCEPTED)
}

/// The robot-driver protocol (`PROTOCOL.md`): newline-delimited JSON samples in a streamed
/// request body. Bad lines are counted and skipped; the recording goes on. A stream that breaks
/// off or falls silent for the idle timeout ends the recording with what it sent.
async fn stream(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    NdjsonBody(body): NdjsonBody,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let feed = runner::start(&handle, "robot stream".to_owned())?;
    // The end of the body counts as a line end, so a last line without one is not lost.
    let mut chunks = body
        .into_data_stream()
        .map(Some)
        .chain(tokio_stream::once(None));
    let mut line = Vec::with_capacity(256);
    let mut too_long = false;
    let (mut line_number, mut sent) = (0usize, 0usize);
    let mut errors = Vec::new();
    let mut error_count = 0usize;
    let mut report = |line_number: usize, message: String| {
        error_count += 1;
        if errors.len() < REPORTED_ERRORS {
            errors.push(serde_json::json!({"line": line_number, "error": message}));
        }
    };
    'receive: while let Some(item) = chunks.next().await {
        let chunk = match item {
            Some(Ok(chunk)) => chunk,
            Some(Err(err)) => {
                let why = match IdleTimeout::behind(&err) {
                    Some(idle) => format!("{idle}: the recording ended with what came before"),
                    None => "the connection broke off".to_owned(),
                };
                report(line_number + 1, why);
                break;
            }
            None if line.is_empty() && !too_long => break,
            None => Bytes::from_static(b"\n"),
        };
        for &byte in chunk.iter() {
            if byte != b'\n' {
                if line.len() < MAX_STREAM_LINE_BYTES {
                    line.push(byte);
                } else {
                    too_long = true;
                }
                continue;
            }
            line_number += 1;
            let text = String::from_utf8_lossy(&line);
            let text = text.trim();
            if too_long {
                report(
                    line_number,
                    format!("line longer than {MAX_STREAM_LINE_BYTES} bytes"),
                );
            } else if !text.is_empty() {
                match parse_wire_line(text) {
                    Ok(sample) => {
                        if feed.stopped() || !feed.send(sample).await {
                            break 'receive;
                        }
                        sent += 1;
                    }
                    Err(err) => report(line_number, err),
                }
            }
            line.clear();
            too_long = false;
        }
    }
    drop(feed);
    Ok(Json(serde_json::json!({
        "lines": line_number,
        "samples": sent,
        "bad_lines": error_count,
        "errors": errors,
    })))
}

async fn stop(State(hub): State<Arc<Hub>>, Path(id): Path<String>) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    Ok(Json(serde_json::json!({"stopped": handle.stop()})))
}

async fn edit(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    Json(request): Json<EditRequest>,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id).await?;
    let saved = Arc::clone(&handle);
    blocking(move || {
        let mut session = saved.lock();
        session.request(request)?;
        session.save(&saved.directory)
    })
    .await??;
    handle.broadcast_program();
    let view = handle.lock().program_view();
    Ok(Json(view))
}

async fn export(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
) -> ApiResult<impl IntoResponse> {
    let handle = session(&hub, id.clone()).await?;
    let program = handle.lock().export();
    let disposition = format!("attachment; filename=\"task-{id}.json\"");
    Ok(([(header::CONTENT_DISPOSITION, disposition)], Json(program)))
}

#[derive(Deserialize)]
struct TimelineQuery {
    take: Option<usize>,
    epsilon: Option<f64>,
}

/// The time-line representation of \[51\] of a take (the main one by default).
async fn timeline(
    State(hub): State<Arc<Hub>>,
    Path(id): Path<String>,
    Query(query): Query<TimelineQuery>,
) -> ApiResult<impl IntoResponse> {
    let epsilon = query.epsilon.unwrap_or(DEFAULT_TIMELINE_EPSILON);
    if !(epsilon.is_finite() && epsilon > 0.0) {
        return Err(unprocessable(format!(
            "epsilon {epsilon} is not a positive number of metres"
        )));
    }
    let handle = session(&hub, id).await?;
    let take = query.take.unwrap_or(0);
    // Douglas-Peucker over a long recording takes a moment: off the runtime.
    blocking(move || handle.lock().timeline(take, epsilon))
        .await?
        .map(Json)
        .ok_or_else(|| ApiError(StatusCode::NOT_FOUND, format!("no take {take}")))
}
