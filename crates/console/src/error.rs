//! Every error answer: a status and `{"error": "message"}` (plus `problems` for a scenario that
//! does not parse or is refused).

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// One problem of a scenario text, as the API gives it (1-based line and column, 0 = unknown).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ProblemOut {
    /// 1-based line, 0 when the problem concerns the whole text.
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub col: usize,
    /// What is wrong.
    pub message: String,
    /// `error` or `warning`.
    pub severity: &'static str,
}

impl ProblemOut {
    /// An error at `line`, `col`.
    #[must_use]
    pub fn error(line: usize, col: usize, message: impl Into<String>) -> ProblemOut {
        ProblemOut {
            line,
            col,
            message: message.into(),
            severity: "error",
        }
    }
}

/// An error answer.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// The HTTP status.
    pub status: StatusCode,
    /// The message: names what is wrong.
    pub message: String,
    /// The scenario's problems (422 answers).
    pub problems: Option<Vec<ProblemOut>>,
}

impl ApiError {
    /// An answer with `status` and `message`.
    pub fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            message: message.into(),
            problems: None,
        }
    }

    /// 400.
    pub fn bad_request(message: impl Into<String>) -> ApiError {
        Self::new(StatusCode::BAD_REQUEST, message)
    }

    /// 404.
    pub fn not_found(message: impl Into<String>) -> ApiError {
        Self::new(StatusCode::NOT_FOUND, message)
    }

    /// 500, for an I/O error of the data folder.
    pub fn internal(message: impl Into<String>) -> ApiError {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, message)
    }

    /// 422 with the scenario's problems.
    pub fn unprocessable(message: impl Into<String>, problems: Vec<ProblemOut>) -> ApiError {
        ApiError {
            status: StatusCode::UNPROCESSABLE_ENTITY,
            message: message.into(),
            problems: Some(problems),
        }
    }
}

#[derive(Serialize)]
struct Body<'a> {
    error: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    problems: Option<&'a [ProblemOut]>,
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = Body {
            error: &self.message,
            problems: self.problems.as_deref(),
        };
        (self.status, axum::Json(body)).into_response()
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.status.as_u16(), self.message)
    }
}

/// The result of a handler.
pub type ApiResult<T> = Result<T, ApiError>;
