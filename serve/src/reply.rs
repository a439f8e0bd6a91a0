//! BOPTEST's reply envelope `{"status", "message", "payload"}`, for successes and errors alike.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use serde_json::Value;

use crate::testcase::CaseError;

/// The envelope of every JSON reply.
#[derive(Debug, Clone, Serialize)]
pub struct Envelope {
    /// The HTTP status code, repeated.
    pub status: u16,
    /// What happened, in words.
    pub message: String,
    /// The data (`null` on errors).
    pub payload: Value,
}

/// A successful reply.
pub fn ok(message: impl Into<String>, payload: impl Serialize) -> Response {
    let payload = serde_json::to_value(payload).unwrap_or(Value::Null);
    (
        StatusCode::OK,
        Json(Envelope {
            status: 200,
            message: message.into(),
            payload,
        }),
    )
        .into_response()
}

/// An error reply: a 4xx or 5xx status with a message that names the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// The HTTP status.
    pub status: StatusCode,
    /// What is wrong.
    pub message: String,
}

impl ApiError {
    /// 400 Bad Request.
    pub fn bad_request(message: impl Into<String>) -> Self {
        Self {
            status: StatusCode::BAD_REQUEST,
            message: message.into(),
        }
    }

    /// 404 Not Found.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self {
            status: StatusCode::NOT_FOUND,
            message: message.into(),
        }
    }

    /// 500 Internal Server Error.
    pub fn internal(message: impl Into<String>) -> Self {
        Self {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            message: message.into(),
        }
    }

    /// 503 Service Unavailable.
    pub fn unavailable(message: impl Into<String>) -> Self {
        Self {
            status: StatusCode::SERVICE_UNAVAILABLE,
            message: message.into(),
        }
    }
}

impl From<CaseError> for ApiError {
    fn from(e: CaseError) -> Self {
        let status = match e {
            CaseError::BadRequest(_) => StatusCode::BAD_REQUEST,
            CaseError::Conflict(_) => StatusCode::CONFLICT,
            CaseError::Failed(_) => StatusCode::INTERNAL_SERVER_ERROR,
        };
        Self {
            status,
            message: e.to_string(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (
            self.status,
            Json(Envelope {
                status: self.status.as_u16(),
                message: self.message,
                payload: Value::Null,
            }),
        )
            .into_response()
    }
}
