//! A BOPTEST-compatible HTTP server for one test case.
//!
//! It follows BOPTEST's documented API (version [`api::BOPTEST_VERSION`] of its OpenAPI
//! description): the `{"status", "message", "payload"}` replies, the single-test-case paths
//! and the multi-session form (`POST /testcases/{testcase}/select` giving a test id, the same
//! paths with `/{testid}`, `PUT /stop/{testid}`), JSON or form bodies, CORS open. The test case
//! itself (its emulator, signals, scenario and KPIs) is a [`testcase::Factory`] of
//! [`testcase::TestCase`] sessions: this crate knows no plant.
//!
//! `openapi.json` beside this crate is the committed description, served at `/openapi.json`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod api;
pub mod body;
pub mod inputs;
pub mod reply;
pub mod sessions;
pub mod stats;
pub mod testcase;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use tokio::net::TcpListener;

pub use sessions::Limits;
pub use stats::Stats;

/// Errors of the server itself.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The address cannot be bound.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The server stopped with an error.
    #[error("server: {0}")]
    Serve(#[source] std::io::Error),
}

/// A server bound to its address, serving until [`Server::shutdown`] or its runtime ends.
pub struct Server {
    addr: SocketAddr,
    sessions: Arc<sessions::Sessions>,
    stats: Arc<Stats>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<Result<(), ServeError>>,
}

impl Server {
    /// Binds `addr` (port 0: any free port) and starts serving on the current tokio runtime.
    pub async fn start(
        addr: &str,
        factory: Arc<dyn testcase::Factory>,
        limits: Limits,
    ) -> Result<Self, ServeError> {
        let listener = TcpListener::bind(addr)
            .await
            .map_err(|source| ServeError::Bind {
                addr: addr.to_string(),
                source,
            })?;
        let local = listener.local_addr().map_err(ServeError::Serve)?;
        let sessions = Arc::new(sessions::Sessions::new(factory, limits));
        let stats = Arc::new(Stats::default());
        let app = api::App {
            sessions: Arc::clone(&sessions),
            stats: Arc::clone(&stats),
        };
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let reaper = Arc::clone(&sessions);
        let period = (limits.idle / 4).clamp(Duration::from_millis(50), Duration::from_secs(30));
        let task = tokio::spawn(async move {
            let expire = tokio::spawn(async move {
                let mut tick = tokio::time::interval(period);
                loop {
                    tick.tick().await;
                    let r = Arc::clone(&reaper);
                    // Dropping a session frees its emulator: off the async threads.
                    let _ = tokio::task::spawn_blocking(move || r.expire()).await;
                }
            });
            let served = axum::serve(listener, api::router(app))
                .with_graceful_shutdown(async {
                    let _ = stopped.await;
                })
                .await
                .map_err(ServeError::Serve);
            expire.abort();
            served
        });
        Ok(Self {
            addr: local,
            sessions,
            stats,
            stop: Some(stop),
            task,
        })
    }

    /// The address served.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The sessions running.
    pub fn sessions(&self) -> &sessions::Sessions {
        &self.sessions
    }

    /// The `/advance` timings.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Waits until the server stops (never, unless it fails or is shut down).
    pub async fn wait(self) -> Result<(), ServeError> {
        // Dropping the stop sender would shut the server down: keep it until the end.
        let Server { task, stop, .. } = self;
        let served = task
            .await
            .map_err(|e| ServeError::Serve(std::io::Error::other(e.to_string())));
        drop(stop);
        served?
    }

    /// Stops accepting requests, finishes those under way and stops.
    pub async fn shutdown(mut self) -> Result<(), ServeError> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.wait().await
    }
}
