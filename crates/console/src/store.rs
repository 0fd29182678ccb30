//! The data folder: DATA/scenarios/NAME.toml (the user's scenarios) and DATA/runs/ID/ (one run
//! each, as `absbench rig` writes it). Every name is checked ([`crate::util::check_name`]) before
//! it is joined to a path, and every path read is resolved and must stay inside the folder (a
//! symbolic link pointing out is refused).

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use serde_json::{Value, json};

use crate::error::{ApiError, ApiResult};
use crate::live::decimate;
use crate::util::check_name;

/// Largest file the API reads into memory, bytes (a download, a trace to plot).
pub const MAX_READ_BYTES: u64 = 512 * 1024 * 1024;

/// The data folder.
#[derive(Debug, Clone)]
pub struct Store {
    root: PathBuf,
}

/// An I/O error as a 500 naming the path.
fn io(path: &Path, what: &str, e: &std::io::Error) -> ApiError {
    ApiError::internal(format!("{what} {}: {e}", path.display()))
}

impl Store {
    /// Opens (creating it if missing) the data folder at `path`.
    ///
    /// # Errors
    /// `path` is a file, or it cannot be created or read: the message names it.
    pub fn open(path: &Path) -> Result<Store, String> {
        if path.exists() && !path.is_dir() {
            return Err(format!(
                "--data {}: this is a file, not a folder; give a folder (it is created if missing)",
                path.display()
            ));
        }
        for sub in ["", "scenarios", "runs"] {
            let p = path.join(sub);
            fs::create_dir_all(&p).map_err(|e| {
                format!(
                    "--data {}: cannot create {}: {e}",
                    path.display(),
                    p.display()
                )
            })?;
        }
        let root = path
            .canonicalize()
            .map_err(|e| format!("--data {}: {e}", path.display()))?;
        let store = Store { root };
        for sub in ["scenarios", "runs"] {
            store
                .sub(sub)
                .map_err(|e| format!("--data {}: {}", path.display(), e.message))?;
        }
        Ok(store)
    }

    /// `DATA/scenarios` or `DATA/runs`, if it is a folder of the data folder itself: a symbolic
    /// link to elsewhere (made after the start, too) would have the server read and write
    /// outside `--data`, so it is refused.
    fn sub(&self, sub: &str) -> ApiResult<PathBuf> {
        let p = self.root.join(sub);
        match fs::symlink_metadata(&p) {
            Ok(m) if m.is_dir() => Ok(p),
            Ok(_) => Err(ApiError::internal(format!(
                "{sub} in the data folder is not a folder of its own (a symbolic link or a file): refused"
            ))),
            Err(e) => Err(io(&p, "reading", &e)),
        }
    }

    /// The folder (resolved).
    #[must_use]
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `p` resolved, if it exists and stays inside the data folder.
    fn inside(&self, p: &Path) -> ApiResult<PathBuf> {
        let r = p
            .canonicalize()
            .map_err(|_| ApiError::not_found(format!("no {}", self.shown(p))))?;
        if r.starts_with(&self.root) {
            Ok(r)
        } else {
            Err(ApiError::not_found(format!(
                "{} points outside the data folder: refused",
                self.shown(p)
            )))
        }
    }

    fn shown(&self, p: &Path) -> String {
        p.strip_prefix(&self.root)
            .map_or_else(|_| p.display().to_string(), |r| r.display().to_string())
    }

    /// Where a saved scenario lives (its folder is the base of its file names).
    ///
    /// # Errors
    /// 400 for a bad name.
    pub fn scenario_path(&self, name: &str) -> ApiResult<PathBuf> {
        let name = check_name("scenario name", name)?;
        Ok(self.sub("scenarios")?.join(format!("{name}.toml")))
    }

    /// The base path for a text that is not saved (its file names resolve in DATA/scenarios/).
    #[must_use]
    pub fn unsaved_path(&self) -> PathBuf {
        self.root.join("scenarios").join("console.toml")
    }

    /// `[{name, modified}]`, sorted by name.
    ///
    /// # Errors
    /// 500 if the folder cannot be read.
    pub fn list_scenarios(&self) -> ApiResult<Vec<Value>> {
        let dir = self.sub("scenarios")?;
        let rd = fs::read_dir(&dir).map_err(|e| io(&dir, "reading", &e))?;
        let mut out: Vec<(String, f64)> = rd
            .filter_map(Result::ok)
            .filter_map(|e| {
                let f = e.file_name().into_string().ok()?;
                let name = f.strip_suffix(".toml")?;
                if !crate::util::is_safe_name(name) || !e.file_type().ok()?.is_file() {
                    return None;
                }
                let modified = e
                    .metadata()
                    .ok()?
                    .modified()
                    .ok()?
                    .duration_since(UNIX_EPOCH)
                    .ok()?
                    .as_secs_f64();
                Some((name.to_owned(), modified))
            })
            .collect();
        out.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(out
            .into_iter()
            .map(|(name, modified)| json!({"name": name, "modified": modified}))
            .collect())
    }

    /// A saved scenario's text.
    ///
    /// # Errors
    /// 400 bad name, 404 none.
    pub fn read_scenario(&self, name: &str) -> ApiResult<String> {
        let p = self.scenario_path(name)?;
        if !p.exists() {
            return Err(ApiError::not_found(format!("no saved scenario `{name}`")));
        }
        let p = self.inside(&p)?;
        let bytes = read_bounded(&p, 1024 * 1024)?;
        String::from_utf8(bytes)
            .map_err(|_| ApiError::internal(format!("scenario `{name}` is not utf-8 text")))
    }

    /// Saves a scenario (written to a temporary file, then renamed).
    ///
    /// # Errors
    /// 400 bad name, 500 on a write error (a full disk: named).
    pub fn save_scenario(&self, name: &str, text: &str) -> ApiResult<()> {
        let p = self.scenario_path(name)?;
        write_atomic(&p, text.as_bytes())
    }

    /// Deletes a saved scenario.
    ///
    /// # Errors
    /// 400 bad name, 404 none.
    pub fn delete_scenario(&self, name: &str) -> ApiResult<()> {
        let p = self.scenario_path(name)?;
        if !p.is_file() {
            return Err(ApiError::not_found(format!("no saved scenario `{name}`")));
        }
        fs::remove_file(&p).map_err(|e| io(&p, "deleting", &e))
    }

    /// A new run id `STAMP-NAME` (with `-2`, `-3`, … if taken) whose folder does not exist yet.
    #[must_use]
    pub fn new_run_id(&self, stamp: &str, name: &str) -> String {
        let base = format!("{stamp}-{}", crate::util::sanitise(name, 60));
        let mut id = base.clone();
        for k in 2..1000 {
            if !self.root.join("runs").join(&id).exists() {
                break;
            }
            id = format!("{base}-{k}");
        }
        id
    }

    /// The folder of run `id` (need not exist).
    ///
    /// # Errors
    /// 400 bad id.
    pub fn run_dir(&self, id: &str) -> ApiResult<PathBuf> {
        let id = check_name("run id", id)?;
        Ok(self.sub("runs")?.join(id))
    }

    fn existing_run(&self, id: &str) -> ApiResult<PathBuf> {
        let d = self.run_dir(id)?;
        if !d.is_dir() {
            return Err(ApiError::not_found(format!("no run `{id}`")));
        }
        self.inside(&d)
    }

    fn summary(dir: &Path) -> Value {
        read_bounded(&dir.join("summary.json"), 16 * 1024 * 1024)
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
            .unwrap_or(Value::Null)
    }

    /// The runs, newest first: `[{id, name, status, controller, started, mode, reason,
    /// stopping_distance_m, stopping_time_s, adhesion_utilization}]`.
    ///
    /// # Errors
    /// 500 if the folder cannot be read.
    pub fn list_runs(&self) -> ApiResult<Vec<Value>> {
        let dir = self.sub("runs")?;
        let rd = fs::read_dir(&dir).map_err(|e| io(&dir, "reading", &e))?;
        let mut ids: Vec<String> = rd
            .filter_map(Result::ok)
            .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| crate::util::is_safe_name(n))
            .collect();
        ids.sort_by(|a, b| b.cmp(a));
        Ok(ids
            .into_iter()
            .map(|id| {
                let s = Self::summary(&dir.join(&id));
                let started = dir
                    .join(&id)
                    .join("summary.json")
                    .metadata()
                    .and_then(|m| m.created().or_else(|_| m.modified()))
                    .ok()
                    .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
                    .map(|d| d.as_secs_f64());
                json!({
                    "id": id,
                    "name": s.get("scenario").cloned().unwrap_or(Value::Null),
                    "status": s.get("status").cloned().unwrap_or(json!("unknown")),
                    "reason": s.get("reason").cloned().unwrap_or(Value::Null),
                    "controller": s.get("controller").cloned().unwrap_or(Value::Null),
                    "mode": s.pointer("/rig/mode").cloned().unwrap_or(Value::Null),
                    "started": started,
                    "stopping_distance_m": s.get("stopping_distance_m").cloned().unwrap_or(Value::Null),
                    "stopping_time_s": s.get("stopping_time_s").cloned().unwrap_or(Value::Null),
                    "adhesion_utilization": s.get("adhesion_utilization").cloned().unwrap_or(Value::Null),
                })
            })
            .collect())
    }

    /// The regular files of run `id`, sorted.
    ///
    /// # Errors
    /// 400 bad id, 404 none.
    pub fn files(&self, id: &str) -> ApiResult<Vec<String>> {
        let d = self.existing_run(id)?;
        let rd = fs::read_dir(&d).map_err(|e| io(&d, "reading", &e))?;
        let mut out: Vec<String> = rd
            .filter_map(Result::ok)
            .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| crate::util::is_safe_name(n))
            .collect();
        out.sort();
        Ok(out)
    }

    /// `{id, summary, files}` of run `id`.
    ///
    /// # Errors
    /// 400 bad id, 404 none.
    pub fn run(&self, id: &str) -> ApiResult<Value> {
        let files = self.files(id)?;
        let d = self.existing_run(id)?;
        Ok(json!({"id": id, "summary": Self::summary(&d), "files": files}))
    }

    /// One file of run `id`, opened for streaming, with its length (it must be one of [`Store::files`]).
    ///
    /// # Errors
    /// 400 bad names, 404 no such run or file, 500 unreadable.
    pub fn open_file(&self, id: &str, file: &str) -> ApiResult<(fs::File, u64)> {
        let file = check_name("file name", file)?;
        let files = self.files(id)?;
        if !files.iter().any(|f| f == file) {
            return Err(ApiError::not_found(format!(
                "run `{id}` has no file `{file}`"
            )));
        }
        let p = self.inside(&self.run_dir(id)?.join(file))?;
        let f = fs::File::open(&p).map_err(|e| io(&p, "opening", &e))?;
        let len = f.metadata().map_err(|e| io(&p, "reading", &e))?.len();
        Ok((f, len))
    }

    /// The trace of run `id` for plotting: the named channels, every `stride`-th row so that at
    /// most `max_points` remain.
    ///
    /// # Errors
    /// 400 an unknown channel or a bad bound, 404 no run or no trace yet.
    pub fn trace(&self, id: &str, channels: &[String], max_points: usize) -> ApiResult<Value> {
        let files = self.files(id)?;
        let name = ["trace.csv", "trace.csv.partial"]
            .into_iter()
            .find(|n| files.iter().any(|f| f == n))
            .ok_or_else(|| ApiError::not_found(format!("run `{id}` has no trace.csv")))?;
        let p = self.inside(&self.run_dir(id)?.join(name))?;
        let bytes = read_bounded(&p, MAX_READ_BYTES)?;
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .from_reader(bytes.as_slice());
        let header: Vec<String> = rdr
            .headers()
            .map_err(|e| ApiError::internal(format!("{name} of run `{id}`: {e}")))?
            .iter()
            .map(str::to_owned)
            .collect();
        let mut idx = Vec::with_capacity(channels.len());
        for c in channels {
            match header.iter().position(|h| h == c) {
                Some(i) => idx.push(i),
                None => {
                    return Err(ApiError::bad_request(format!(
                        "unknown channel `{}` (the trace has: {})",
                        c.chars().take(60).collect::<String>(),
                        header.join(", ")
                    )));
                }
            }
        }
        let mut rows: Vec<Vec<f64>> = Vec::new();
        for rec in rdr.records() {
            // A torn last line (a run stopped mid-write) ends the rows.
            let Ok(rec) = rec else { break };
            if rec.len() != header.len() {
                break;
            }
            rows.push(
                idx.iter()
                    .map(|&i| rec.get(i).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        let total = rows.len();
        let (kept, stride) = decimate(&rows, max_points);
        let columns: Vec<Vec<f64>> = (0..idx.len())
            .map(|c| kept.iter().map(|r| r[c]).collect())
            .collect();
        Ok(json!({
            "channels": channels,
            "columns": columns,
            "rows_total": total,
            "stride": stride,
        }))
    }
}

/// Reads at most `max` bytes of `p`.
///
/// # Errors
/// 404 no file, 413 larger than `max`, 500 other errors.
pub fn read_bounded(p: &Path, max: u64) -> ApiResult<Vec<u8>> {
    let meta =
        fs::metadata(p).map_err(|_| ApiError::not_found(format!("no file {}", p.display())))?;
    if meta.len() > max {
        return Err(ApiError::new(
            axum::http::StatusCode::PAYLOAD_TOO_LARGE,
            format!("{} has {} bytes: more than {max}", p.display(), meta.len()),
        ));
    }
    fs::read(p).map_err(|e| io(p, "reading", &e))
}

/// Writes `bytes` to `p` through a temporary file beside it, then renames.
///
/// # Errors
/// 500 naming the file (a full disk).
pub fn write_atomic(p: &Path, bytes: &[u8]) -> ApiResult<()> {
    let tmp = p.with_extension("toml.tmp");
    let r = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, p)
    })();
    r.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        io(p, "writing", &e)
    })
}
