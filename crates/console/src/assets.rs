//! What the binary carries: the page (crates/console/web/dist, built by the web's own script and
//! committed) and the example scenarios (every runnable scenarios/**/*.toml).

use std::borrow::Cow;
use std::path::Path;

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use rust_embed::RustEmbed;
use serde::Serialize;

use crate::error::ApiError;

#[derive(RustEmbed)]
#[folder = "web/dist/"]
struct Web;

#[derive(RustEmbed)]
#[folder = "../../scenarios/"]
#[include = "**/*.toml"]
struct Scenarios;

/// `GET /` and the page's other files: the embedded file at `path` with its content type;
/// `index.html` is never cached, the hashed files under `assets/` are cached for a year.
///
/// # Errors
/// 404 when there is no such file.
pub fn page_file(path: &str) -> Result<Response, ApiError> {
    let path = if path.is_empty() { "index.html" } else { path };
    let Some(file) = Web::get(path) else {
        return Err(ApiError::not_found(format!(
            "no file `{path}` in the console's page"
        )));
    };
    let mime = file.metadata.mimetype().to_owned();
    let cache = if path.starts_with("assets/") {
        "public, max-age=31536000, immutable"
    } else {
        "no-cache"
    };
    let body: Cow<'static, [u8]> = file.data;
    let mut r = (StatusCode::OK, body.into_owned()).into_response();
    let h = r.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&mime) {
        h.insert(header::CONTENT_TYPE, v);
    }
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static(cache));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    Ok(r)
}

/// One example scenario.
#[derive(Debug, Clone, Serialize)]
pub struct Example {
    /// Its path under scenarios/ without `.toml` (`paper/fig14-dry-wet`).
    pub name: String,
    /// The scenario's `name`.
    pub title: String,
    /// The scenario's `description`.
    pub description: String,
    /// The text.
    #[serde(skip)]
    pub text: String,
}

/// The embedded scenarios that run as they are from the console (`check` says whether a text
/// is runnable: a sweep, tune or R13-H spec is not; nor a scenario that reads files beside it),
/// sorted by name.
pub fn examples(check: impl Fn(&str, &Path) -> Option<(String, String)>) -> Vec<Example> {
    let mut out: Vec<Example> = Scenarios::iter()
        .filter_map(|p| {
            let path = p.as_ref();
            let name = path.strip_suffix(".toml")?;
            let parts: Vec<&str> = name.split('/').collect();
            if parts.len() > 2 || !parts.iter().all(|s| crate::util::is_safe_name(s)) {
                return None;
            }
            let file = Scenarios::get(path)?;
            let text = String::from_utf8(file.data.into_owned()).ok()?;
            let (title, description) = check(&text, Path::new(path))?;
            Some(Example {
                name: name.to_owned(),
                title,
                description,
                text,
            })
        })
        .collect();
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}
