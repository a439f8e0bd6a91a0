//! The routes: BOPTEST's paths, each in the single-test-case form (`/advance`, on the default
//! session) and the multi-session form (`/advance/{testid}`), plus `/testcases`,
//! `/testcases/{testcase}/select`, `/stop/{testid}`, `/status/{testid}`, the OpenAPI
//! description and the results page. Every test-case call runs on the blocking pool, one
//! request at a time per session.

use std::sync::Arc;
use std::time::Instant;

use axum::body::Bytes;
use axum::extract::{FromRequest, Path, Request, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post, put};
use axum::{Json, Router};
use serde_json::{json, Map, Value};
use tower_http::cors::CorsLayer;

use crate::body;
use crate::inputs;
use crate::reply::{ok, ApiError};
use crate::sessions::{Sessions, DEFAULT_ID};
use crate::stats::{AdvanceTiming, Stats};
use crate::testcase::{Advanced, TestCase};

/// The BOPTEST API version these paths, bodies and replies follow.
pub const BOPTEST_VERSION: &str = "0.8.0";

/// The committed OpenAPI description of this server.
pub const OPENAPI_JSON: &str = include_str!("../openapi.json");

/// What every handler shares.
#[derive(Clone)]
pub struct App {
    /// The sessions.
    pub sessions: Arc<Sessions>,
    /// The `/advance` timings.
    pub stats: Arc<Stats>,
}

type Reply = Result<Response, ApiError>;

/// The test id of a request: the path's `{testid}`, or the default session.
fn id(p: Option<Path<String>>) -> String {
    p.map_or_else(|| DEFAULT_ID.to_string(), |Path(id)| id)
}

/// A request's body as every test-case PUT and POST reads it: a JSON object (an empty body is
/// an empty object), refused as [`body::object`] says.
struct Fields(Map<String, Value>);

impl<S: Send + Sync> FromRequest<S> for Fields {
    type Rejection = Response;

    async fn from_request(req: Request, state: &S) -> Result<Self, Response> {
        let headers = req.headers().clone();
        let bytes = Bytes::from_request(req, state)
            .await
            .map_err(IntoResponse::into_response)?;
        body::object(&headers, &bytes)
            .map(Self)
            .map_err(IntoResponse::into_response)
    }
}

/// Answers a GET with what `read` reads from the test case: "Queried the `what`
/// successfully.".
async fn query<T: serde::Serialize + Send + 'static>(
    app: &App,
    p: Option<Path<String>>,
    what: &str,
    read: impl FnOnce(&mut dyn TestCase) -> Result<T, ApiError> + Send + 'static,
) -> Reply {
    let v = with_case(app, &id(p), read).await?;
    Ok(ok(format!("Queried the {what} successfully."), v))
}

/// Runs `op` on session `id`'s test case on the blocking pool.
async fn with_case<T: Send + 'static>(
    app: &App,
    id: &str,
    op: impl FnOnce(&mut dyn TestCase) -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    let session = app.sessions.get(id)?;
    tokio::task::spawn_blocking(move || {
        let mut case = session.lock();
        let out = op(&mut **case);
        // Idle time counts from the end of the last request.
        session.touch();
        out
    })
    .await
    .map_err(|e| ApiError::internal(format!("the request's task failed: {e}")))?
}

async fn name(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    query(&app, p, "name of the test case", |c| {
        Ok(json!({ "name": c.name() }))
    })
    .await
}

async fn version(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    app.sessions.get(&id(p))?;
    Ok(ok(
        "Queried the version number successfully.",
        json!({ "version": BOPTEST_VERSION }),
    ))
}

async fn inputs_meta(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    query(&app, p, "inputs", |c| Ok(c.inputs().clone())).await
}

async fn measurements(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    query(&app, p, "measurements", |c| Ok(c.measurements().clone())).await
}

async fn forecast_points(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    query(&app, p, "forecast points", |c| {
        Ok(c.forecast_points().clone())
    })
    .await
}

async fn get_step(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    query(&app, p, "control step", |c| Ok(c.step())).await
}

async fn put_step(State(app): State<App>, p: Option<Path<String>>, Fields(b): Fields) -> Reply {
    body::only(&b, &["step"])?;
    let step = body::required(&b, "step", true)?;
    with_case(&app, &id(p), move |c| Ok(c.set_step(step)?)).await?;
    Ok(ok(
        format!("Set the control step to {step} s successfully."),
        json!({ "step": step }),
    ))
}

async fn initialize(State(app): State<App>, p: Option<Path<String>>, Fields(b): Fields) -> Reply {
    body::only(&b, &["start_time", "warmup_period"])?;
    let start = body::required(&b, "start_time", true)?;
    let warmup = body::optional(&b, "warmup_period", true)?.unwrap_or(0.0);
    let v = with_case(&app, &id(p), move |c| Ok(c.initialize(start, warmup)?)).await?;
    Ok(ok(
        format!(
            "Initialized the test to {start} s with a warmup period of {warmup} s successfully."
        ),
        v,
    ))
}

async fn advance(State(app): State<App>, p: Option<Path<String>>, Fields(b): Fields) -> Reply {
    let stats = Arc::clone(&app.stats);
    with_case(&app, &id(p), move |c| {
        let start = Instant::now();
        let o = inputs::overwrites(c.inputs(), &b)?;
        let (advanced, step) = c.advance(&o)?;
        let reply = match advanced {
            Advanced::Step(values) => ok("Advanced the simulation successfully.", values),
            Advanced::End => ok(
                "The test has reached the end of its scenario: nothing was simulated \
                 (PUT /initialize or /scenario starts again).",
                json!({}),
            ),
        };
        stats.record(AdvanceTiming {
            handler_s: start.elapsed().as_secs_f64(),
            step,
        });
        Ok(reply)
    })
    .await
}

async fn forecast(State(app): State<App>, p: Option<Path<String>>, Fields(b): Fields) -> Reply {
    body::only(&b, &["point_names", "horizon", "interval"])?;
    let points = body::names(&b, "point_names")?;
    let horizon = body::required(&b, "horizon", true)?;
    let interval = body::required(&b, "interval", true)?;
    query(&app, p, "forecast", move |c| {
        Ok(c.forecast(&points, horizon, interval)?)
    })
    .await
}

async fn get_scenario(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    query(&app, p, "scenario", |c| Ok(c.scenario())).await
}

async fn put_scenario(State(app): State<App>, p: Option<Path<String>>, Fields(b): Fields) -> Reply {
    let v = with_case(&app, &id(p), move |c| Ok(c.set_scenario(&b)?)).await?;
    Ok(ok("Set the scenario successfully.", v))
}

async fn results(State(app): State<App>, p: Option<Path<String>>, Fields(b): Fields) -> Reply {
    body::only(&b, &["point_names", "start_time", "final_time"])?;
    let points = body::names(&b, "point_names")?;
    let start = body::optional(&b, "start_time", false)?.unwrap_or(f64::NEG_INFINITY);
    let end = body::optional(&b, "final_time", false)?.unwrap_or(f64::INFINITY);
    query(&app, p, "results", move |c| {
        Ok(c.results(&points, start, end)?)
    })
    .await
}

async fn kpi(State(app): State<App>, p: Option<Path<String>>) -> Reply {
    query(&app, p, "KPIs", |c| Ok(c.kpis()?)).await
}

async fn page(State(app): State<App>, p: Option<Path<String>>) -> Result<Html<String>, ApiError> {
    with_case(&app, &id(p), |c| Ok(Html(c.results_page()?))).await
}

async fn testcases(State(app): State<App>) -> Response {
    Json(json!([{ "testcaseid": app.sessions.case_name() }])).into_response()
}

async fn select(State(app): State<App>, Path(testcase): Path<String>, Fields(b): Fields) -> Reply {
    if testcase != app.sessions.case_name() {
        return Err(ApiError::not_found(format!(
            "no test case {testcase:?}: this server runs {:?}",
            app.sessions.case_name()
        )));
    }
    body::only(&b, &[])?;
    let sessions = Arc::clone(&app.sessions);
    let testid = tokio::task::spawn_blocking(move || sessions.select())
        .await
        .map_err(|e| ApiError::internal(format!("the request's task failed: {e}")))??;
    Ok(Json(json!({ "testid": testid })).into_response())
}

async fn stop(State(app): State<App>, Path(testid): Path<String>) -> Reply {
    let sessions = Arc::clone(&app.sessions);
    let id = testid.clone();
    // The emulator instance is freed on the blocking pool (FMU termination may take a while).
    tokio::task::spawn_blocking(move || sessions.stop(&id))
        .await
        .map_err(|e| ApiError::internal(format!("the request's task failed: {e}")))??;
    Ok(ok(format!("Stopped test {testid}."), Value::Null))
}

async fn status(State(app): State<App>, Path(testid): Path<String>) -> Reply {
    app.sessions.get(&testid)?;
    Ok("Running".into_response())
}

async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI_JSON).into_response()
}

async fn not_found() -> ApiError {
    ApiError::not_found("no such path (GET /openapi.json describes this server's API)")
}

/// The router over `app`, CORS open to every origin (BOPTEST's own server does the same).
pub fn router(app: App) -> Router {
    let both = |path: &str| [format!("/{path}"), format!("/{path}/{{testid}}")];
    let mut r = Router::new()
        .route("/testcases", get(testcases))
        .route("/testcases/{testcase}/select", post(select))
        .route("/stop/{testid}", put(stop))
        .route("/status/{testid}", get(status))
        .route("/openapi.json", get(openapi))
        // Browsers ask for it with every page; there is none.
        .route("/favicon.ico", get(|| async { StatusCode::NO_CONTENT }));
    // Every test-case path, on its own (single test case) and with a test id.
    let paths = [
        ("name", get(name)),
        ("version", get(version)),
        ("inputs", get(inputs_meta)),
        ("measurements", get(measurements)),
        ("forecast_points", get(forecast_points)),
        ("step", get(get_step).put(put_step)),
        ("initialize", put(initialize)),
        ("advance", post(advance)),
        ("forecast", put(forecast)),
        ("scenario", get(get_scenario).put(put_scenario)),
        ("results", put(results)),
        ("kpi", get(kpi)),
        ("page", get(page)),
    ];
    for (path, handlers) in paths {
        for p in both(path) {
            r = r.route(&p, handlers.clone());
        }
    }
    r.fallback(not_found)
        .method_not_allowed_fallback(|| async {
            ApiError {
                status: StatusCode::METHOD_NOT_ALLOWED,
                message: "this path does not take that method (GET /openapi.json lists them)"
                    .into(),
            }
        })
        .layer(CorsLayer::permissive())
        .with_state(app)
}
