//! The HTTP side: the page, the API's routes, the Host and Origin check, the body cap, and
//! errors as JSON with the status their kind calls for.

use std::sync::Arc;

use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, Path, Query, Request as HttpRequest, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use navfield_files::Error;

use crate::answers;
use crate::jobs::{Answer, Jobs, Lane};
use crate::request::{MAX_BODY_BYTES, Request};

/// What every request shares.
pub struct App {
    /// The lanes.
    pub jobs: Jobs,
    /// The starting world's text and where it came from.
    pub start: (String, String),
    /// The port the server listens on, which a request's Host must name.
    pub port: u16,
}

/// The router: the page at `/`, its files at `/page/`, the API at `/api/`.
pub fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(|| async { page("index.html") }))
        .route("/page/{file}", get(|Path(file): Path<String>| async move { page(&file) }))
        .route("/api/start", get(start))
        .route("/api/progress", get(progress))
        .route("/api/check", post(check))
        .route("/api/basin", post(basin))
        .route("/api/field", post(field))
        .route("/api/equilibria", post(equilibria))
        .route("/api/trajectory", post(trajectory))
        .route("/api/continue", post(continuation))
        .fallback(|| async { error(StatusCode::NOT_FOUND, "no such page or endpoint") })
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .layer(axum::middleware::from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

/// `{"error": message}` with `status`.
fn error(status: StatusCode, message: &str) -> Response {
    (status, axum::Json(serde_json::json!({ "error": message }))).into_response()
}

/// An error as the status its kind calls for: 400 for the user's input (the message the
/// command line prints), 409 for a job a newer request ended, 500 otherwise.
fn failure(e: &Error) -> Response {
    if matches!(e, Error::Run(navfield_engine::Error::Interrupted)) {
        return error(StatusCode::CONFLICT, "cancelled: a newer request on this channel replaced this one");
    }
    let status = if e.is_input() { StatusCode::BAD_REQUEST } else { StatusCode::INTERNAL_SERVER_ERROR };
    error(status, &navfield_math::text::printable(&e.to_string()))
}

/// Refuses a request whose Host is not this server, or whose Origin is another site.
async fn guard(State(app): State<Arc<App>>, request: HttpRequest, next: Next) -> Response {
    let headers = request.headers();
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok()).unwrap_or("");
    if !crate::guard::host_allowed(host, app.port) {
        return error(
            StatusCode::FORBIDDEN,
            &format!(
                "Host '{}' is not this server: it answers requests to 127.0.0.1:{} or localhost:{}",
                navfield_math::text::printable(host),
                app.port,
                app.port
            ),
        );
    }
    if let Some(origin) = headers.get(header::ORIGIN).and_then(|o| o.to_str().ok())
        && !crate::guard::origin_allowed(origin, host)
    {
        return error(
            StatusCode::FORBIDDEN,
            &format!(
                "Origin '{}' is another site: only this server's page may use it",
                navfield_math::text::printable(origin)
            ),
        );
    }
    next.run(request).await
}

fn page(name: &str) -> Response {
    match crate::assets::file(name) {
        Some((media, body)) => {
            ([(header::CONTENT_TYPE, media), (header::CACHE_CONTROL, "no-cache")], body).into_response()
        }
        None => error(StatusCode::NOT_FOUND, "no such page file"),
    }
}

async fn start(State(app): State<Arc<App>>) -> Response {
    axum::Json(answers::start(&app.start.0, &app.start.1, &app.jobs.backend)).into_response()
}

async fn progress(
    State(app): State<Arc<App>>,
    Query(q): Query<std::collections::HashMap<String, String>>,
) -> Response {
    axum::Json(app.jobs.progress(q.get("channel").map(String::as_str))).into_response()
}

/// The body, or the answer to a body that is too large or unreadable.
fn body(bytes: Result<Bytes, BytesRejection>) -> Result<Bytes, Response> {
    bytes.map_err(|e| {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            error(
                StatusCode::PAYLOAD_TOO_LARGE,
                &format!("the request body is larger than {MAX_BODY_BYTES} bytes"),
            )
        } else {
            error(StatusCode::BAD_REQUEST, &format!("the request body could not be read: {e}"))
        }
    })
}

/// Runs endpoint `what` (keys `own`) in `lane` with `work`, and answers.
async fn run(
    app: Arc<App>,
    bytes: Result<Bytes, BytesRejection>,
    (what, own, lane): (&'static str, &'static [&'static str], Lane),
    work: fn(&Request, &dyn navfield_engine::Backend, &crate::jobs::Job) -> navfield_files::Result<Answer>,
) -> Response {
    let bytes = match body(bytes) {
        Ok(b) => b,
        Err(r) => return r,
    };
    let endpoint = format!("/api/{what}");
    let req = match Request::parse(&bytes, &endpoint, own) {
        Ok(r) => r,
        Err(e) => return failure(&e),
    };
    let channel = match req.channel() {
        Ok(c) => c,
        Err(e) => return failure(&e),
    };
    respond(app.jobs.run(what, channel, lane, Box::new(move |backend, job| work(&req, backend, job))).await)
}

/// A job's answer as HTTP: JSON, or bytes to download, or the error's status and line.
fn respond(answer: navfield_files::Result<Answer>) -> Response {
    match answer {
        Ok(Answer::Json(v)) => axum::Json(v).into_response(),
        Ok(Answer::Bytes { media, bytes, file }) => {
            let mut headers = HeaderMap::new();
            headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(media));
            if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"{file}\"")) {
                headers.insert(header::CONTENT_DISPOSITION, v);
            }
            (headers, Body::from(bytes)).into_response()
        }
        Err(e) => failure(&e),
    }
}

/// A check runs beside the lanes, at once: it needs no backend, and the page asks for one at
/// every edit, while the view's lane may be busy with the last map.
async fn check(bytes: Result<Bytes, BytesRejection>) -> Response {
    let bytes = match body(bytes) {
        Ok(b) => b,
        Err(r) => return r,
    };
    let answer = tokio::task::spawn_blocking(move || {
        let req = Request::parse(&bytes, "/api/check", answers::CHECK_KEYS)?;
        answers::check(&req)
    })
    .await;
    match answer {
        Ok(a) => respond(a),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, &format!("the check failed: {e}")),
    }
}

async fn basin(State(app): State<Arc<App>>, bytes: Result<Bytes, BytesRejection>) -> Response {
    run(app, bytes, ("basin", answers::BASIN_KEYS, Lane::View), answers::basin).await
}

async fn field(State(app): State<Arc<App>>, bytes: Result<Bytes, BytesRejection>) -> Response {
    run(app, bytes, ("field", answers::FIELD_KEYS, Lane::View), answers::field).await
}

async fn equilibria(State(app): State<Arc<App>>, bytes: Result<Bytes, BytesRejection>) -> Response {
    run(app, bytes, ("equilibria", answers::EQUILIBRIA_KEYS, Lane::View), answers::equilibria).await
}

async fn trajectory(State(app): State<Arc<App>>, bytes: Result<Bytes, BytesRejection>) -> Response {
    run(app, bytes, ("trajectory", answers::TRAJECTORY_KEYS, Lane::View), answers::trajectory).await
}

async fn continuation(State(app): State<Arc<App>>, bytes: Result<Bytes, BytesRejection>) -> Response {
    run(app, bytes, ("continue", answers::CONTINUE_KEYS, Lane::Scan), answers::continuation).await
}
