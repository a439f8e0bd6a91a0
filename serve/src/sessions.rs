//! The sessions: one [`TestCase`] each, by test id, expired after an idle time.
//!
//! A session is dropped (its emulator instance freed) by `/stop/{testid}` or when it has not
//! been used for [`Limits::idle`]; nothing of it stays behind, so memory does not grow with
//! sessions that ended. The single-test-case paths (`/advance`, ...) use the session with the
//! id [`DEFAULT_ID`], made on first use like any other.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::reply::ApiError;
use crate::testcase::{Factory, TestCase};

/// The test id of the single-test-case paths.
pub const DEFAULT_ID: &str = "default";

/// Bounds of the registry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Sessions idle this long are stopped.
    pub idle: Duration,
    /// Sessions at most at once (each holds an emulator instance and its results).
    pub max_sessions: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            idle: Duration::from_secs(15 * 60),
            max_sessions: 16,
        }
    }
}

/// One session.
pub struct Session {
    case: Mutex<Box<dyn TestCase>>,
    last_used: Mutex<Instant>,
}

impl Session {
    /// The test case, locked for one request (a poisoned lock, left by a request that
    /// panicked, is taken over: the test case reports its own state).
    pub fn lock(&self) -> MutexGuard<'_, Box<dyn TestCase>> {
        self.case.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Marks the session as used now.
    pub fn touch(&self) {
        *self.last_used.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
    }

    fn idle_for(&self, now: Instant) -> Duration {
        now.saturating_duration_since(*self.last_used.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// The registry.
pub struct Sessions {
    factory: Arc<dyn Factory>,
    limits: Limits,
    map: Mutex<HashMap<String, Arc<Session>>>,
}

impl Sessions {
    /// An empty registry making sessions with `factory`.
    pub fn new(factory: Arc<dyn Factory>, limits: Limits) -> Self {
        Self {
            factory,
            limits,
            map: Mutex::new(HashMap::new()),
        }
    }

    /// The factory's test case name.
    pub fn case_name(&self) -> &str {
        self.factory.name()
    }

    /// The limits in force.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    fn map(&self) -> MutexGuard<'_, HashMap<String, Arc<Session>>> {
        self.map.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Starts a session; returns its test id.
    pub fn select(&self) -> Result<String, ApiError> {
        let id = uuid::Uuid::new_v4().to_string();
        self.insert(id.clone())?;
        Ok(id)
    }

    fn insert(&self, id: String) -> Result<Arc<Session>, ApiError> {
        if self.len() >= self.limits.max_sessions {
            self.expire();
            if self.len() >= self.limits.max_sessions {
                return Err(ApiError::unavailable(format!(
                    "{} sessions are running, the most this server runs at once: stop one \
                     (PUT /stop/{{testid}}) or wait until one has been idle for {} s",
                    self.limits.max_sessions,
                    self.limits.idle.as_secs()
                )));
            }
        }
        let case = self
            .factory
            .create()
            .map_err(|e| ApiError::internal(format!("cannot start a session: {e}")))?;
        let session = Arc::new(Session {
            case: Mutex::new(case),
            last_used: Mutex::new(Instant::now()),
        });
        self.map().insert(id, Arc::clone(&session));
        Ok(session)
    }

    /// The session `id`, marked as used now. The default session is made when missing.
    pub fn get(&self, id: &str) -> Result<Arc<Session>, ApiError> {
        let found = self.map().get(id).cloned();
        let session = match found {
            Some(s) => s,
            None if id == DEFAULT_ID => self.insert(DEFAULT_ID.to_string())?,
            None => {
                return Err(ApiError::not_found(format!(
                    "no test with id {id:?}: it was never started, was stopped, or expired \
                     after {} s idle (start one with POST /testcases/{}/select)",
                    self.limits.idle.as_secs(),
                    self.case_name()
                )))
            }
        };
        session.touch();
        Ok(session)
    }

    /// Stops the session `id` (its emulator instance is freed when the last request using it
    /// returns).
    pub fn stop(&self, id: &str) -> Result<(), ApiError> {
        match self.map().remove(id) {
            Some(_) => Ok(()),
            None => Err(ApiError::not_found(format!(
                "no test with id {id:?} to stop"
            ))),
        }
    }

    /// Stops every session idle for longer than the limit (a session a request is using is
    /// not idle); returns how many.
    pub fn expire(&self) -> usize {
        let now = Instant::now();
        let mut map = self.map();
        let before = map.len();
        map.retain(|_, s| Arc::strong_count(s) > 1 || s.idle_for(now) <= self.limits.idle);
        before - map.len()
    }

    /// Sessions running.
    pub fn len(&self) -> usize {
        self.map().len()
    }

    /// No session running.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Test ids running.
    pub fn ids(&self) -> Vec<String> {
        self.map().keys().cloned().collect()
    }
}
