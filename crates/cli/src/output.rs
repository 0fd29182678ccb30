//! Output folders: absbench's own folders, marked by a manifest, written atomically.
//!
//! [`OutputDir::prepare`] creates the folder or reuses one that absbench wrote before (it holds a
//! manifest, [`MANIFEST_NAME`]); it refuses a non-empty folder that absbench did not write unless
//! forced, a path that is not a folder, and a symbolic link. Every file written is listed in the
//! manifest *before* it is written, so [`OutputDir::clear_owned`] can remove exactly the previous
//! run's files (a killed run's included), and never a user's.
//!
//! - [`OutputDir::write_atomic`]: whole files (summary, reports, plots): a temporary file in the same
//!   folder (`.NAME.absbench-tmp`), fsync, rename. A reader sees the old file or the new one.
//! - [`OutputDir::create_streaming`]: files written as they go (traces) under `NAME.partial`,
//!   renamed to `NAME` by [`StreamingFile::commit`]. A run that fails or is stopped keeps the
//!   `.partial` file, which holds every row flushed to it.
//! - [`OutputDir::subdir`]: a nested folder (`simulated/`, one per controller) sharing the
//!   manifest of the top folder.
//!
//! Paths given to these are relative, without `..`; no symbolic link is followed inside the folder.
//! Each error names the path and the reason (`writing out/x/trace.csv.partial: No space left on
//! device (os error 28)`).
//!
//! The manifest itself is replaced atomically but not fsynced (it only says which files are
//! absbench's; after a power loss the worst case is a folder that needs `--force`). Data files are
//! fsynced before their rename unless [`OutputDir::set_fsync`] turned that off (about 10 ms per file
//! on this machine's disk).

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

/// The manifest's file name, in the top output folder.
pub const MANIFEST_NAME: &str = ".absbench-output.json";
/// Suffix of a streaming file until it is committed.
pub const PARTIAL_SUFFIX: &str = ".partial";
/// Suffix of the temporary file of an atomic write (`.NAME.absbench-tmp`).
const TEMP_SUFFIX: &str = ".absbench-tmp";
/// What the manifest's `tool` field says.
const TOOL: &str = "absbench";

/// The manifest: which files and folders under the top folder absbench wrote.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Manifest {
    tool: String,
    version: String,
    /// The command that last wrote the folder (`run`, `compare`, `paper`).
    command: String,
    /// Files written, relative to the top folder, `/`-separated, in the order first written.
    files: Vec<String>,
    /// Folders created, relative to the top folder, `/`-separated, parents first.
    folders: Vec<String>,
}

#[derive(Debug)]
struct Shared {
    root: PathBuf,
    manifest: Manifest,
    fsync: bool,
}

/// An output folder of absbench (or a subfolder of one); see the module docs.
#[derive(Debug, Clone)]
pub struct OutputDir {
    /// This folder: `root/prefix`.
    path: PathBuf,
    /// Relative to the top folder, `/`-separated, empty for the top folder.
    prefix: String,
    shared: Arc<Mutex<Shared>>,
}

/// A file written as it goes under `NAME.partial`; [`StreamingFile::commit`] renames it to `NAME`.
///
/// Its write errors name the file. Dropped without `commit`, the `.partial` file stays on disk.
#[derive(Debug)]
pub struct StreamingFile {
    file: File,
    partial: PathBuf,
    path: PathBuf,
    fsync: bool,
}

/// Checks `rel` (relative, only plain components) and returns its components as strings.
fn components(rel: &Path) -> anyhow::Result<Vec<String>> {
    let mut parts = Vec::new();
    for c in rel.components() {
        match c {
            Component::Normal(s) => match s.to_str() {
                Some(s) => parts.push(s.to_owned()),
                None => bail!("{}: output names must be UTF-8", rel.display()),
            },
            Component::CurDir => {}
            _ => bail!(
                "{}: an output path must be relative and stay inside its folder",
                rel.display()
            ),
        }
    }
    if parts.is_empty() {
        bail!("`{}`: an output path needs a file name", rel.display());
    }
    Ok(parts)
}

/// The kind of what is at `p`, without following a symbolic link; `None` if nothing is there.
fn kind(p: &Path) -> anyhow::Result<Option<fs::FileType>> {
    match fs::symlink_metadata(p) {
        Ok(m) => Ok(Some(m.file_type())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("reading {}", p.display())),
    }
}

fn remove_if_present(p: &Path) -> anyhow::Result<()> {
    match fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("removing {}", p.display())),
    }
}

/// `name` with `suffix` appended (`trace.csv` → `trace.csv.partial`).
fn with_suffix(p: &Path, suffix: &str) -> PathBuf {
    let mut s = p.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// The temporary sibling of `p` for an atomic write: `.NAME.absbench-tmp`.
fn temp_sibling(p: &Path) -> PathBuf {
    let name = p
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    p.with_file_name(format!(".{name}{TEMP_SUFFIX}"))
}

fn io_context(e: io::Error, what: &str, p: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{what} {}: {e}", p.display()))
}

impl Shared {
    fn save(&self) -> anyhow::Result<()> {
        let path = self.root.join(MANIFEST_NAME);
        let text =
            serde_json::to_string_pretty(&self.manifest).context("serialising the manifest")?;
        write_replace(&path, (text + "\n").as_bytes(), false)
    }

    fn note_file(&mut self, rel: &str) -> anyhow::Result<()> {
        if !self.manifest.files.iter().any(|f| f == rel) {
            self.manifest.files.push(rel.to_owned());
            self.save()?;
        }
        Ok(())
    }

    /// Creates the folders of `parts` under the root (recording the new ones) and checks that none
    /// of them is a symbolic link. Returns the full path of the last one.
    fn make_dirs(&mut self, parts: &[String]) -> anyhow::Result<PathBuf> {
        let mut p = self.root.clone();
        let mut rel = String::new();
        for part in parts {
            p.push(part);
            if !rel.is_empty() {
                rel.push('/');
            }
            rel.push_str(part);
            match kind(&p)? {
                Some(k) if k.is_dir() => {}
                Some(k) if k.is_symlink() => bail!(
                    "{}: is a symbolic link; absbench does not write through links",
                    p.display()
                ),
                Some(_) => bail!("{}: exists and is not a folder", p.display()),
                None => {
                    if !self.manifest.folders.contains(&rel) {
                        self.manifest.folders.push(rel.clone());
                        self.save()?;
                    }
                    match fs::create_dir(&p) {
                        Ok(()) => {}
                        // Another thread of this run made it in the meantime.
                        Err(e) if e.kind() == io::ErrorKind::AlreadyExists && p.is_dir() => {}
                        Err(e) => {
                            return Err(e).with_context(|| format!("creating {}", p.display()));
                        }
                    }
                }
            }
        }
        Ok(p)
    }
}

/// Writes `bytes` to `path` through a temporary sibling and a rename (fsync first if `fsync`).
fn write_replace(path: &Path, bytes: &[u8], fsync: bool) -> anyhow::Result<()> {
    let tmp = temp_sibling(path);
    remove_if_present(&tmp)?;
    let result = (|| -> io::Result<()> {
        // `create_new` does not follow a link planted at the temporary name.
        let mut f = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        if fsync {
            f.sync_all()?;
        }
        Ok(())
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    fs::rename(&tmp, path).with_context(|| {
        let _ = fs::remove_file(&tmp);
        format!("writing {} (renaming {})", path.display(), tmp.display())
    })
}

impl OutputDir {
    /// Creates `path` (and its parents) or reuses it.
    ///
    /// Refuses a non-empty folder that absbench did not write (no manifest) unless `force`; a path
    /// that exists and is not a folder; a symbolic link. Records `command` in the manifest.
    ///
    /// # Errors
    /// Each refusal above, and any I/O error, naming the path.
    pub fn prepare(path: &Path, command: &str, force: bool) -> anyhow::Result<OutputDir> {
        let manifest_path = path.join(MANIFEST_NAME);
        let manifest = match kind(path)? {
            Some(k) if k.is_symlink() => bail!(
                "{}: is a symbolic link; give the folder it points to, or another folder",
                path.display()
            ),
            Some(k) if !k.is_dir() => bail!(
                "{}: exists and is not a folder; choose another output folder",
                path.display()
            ),
            Some(_) => match Self::read_manifest(&manifest_path)? {
                Some(m) => m,
                None => {
                    let empty = fs::read_dir(path)
                        .with_context(|| format!("reading {}", path.display()))?
                        .next()
                        .is_none();
                    if !empty && !force {
                        bail!(
                            "{}: the folder is not empty and was not written by absbench (it has no {}); \
                             choose another folder, or give --force to write into it",
                            path.display(),
                            MANIFEST_NAME
                        );
                    }
                    Manifest::default()
                }
            },
            None => {
                fs::create_dir_all(path)
                    .with_context(|| format!("creating output folder {}", path.display()))?;
                Manifest::default()
            }
        };
        let shared = Shared {
            root: path.to_owned(),
            manifest: Manifest {
                tool: TOOL.to_owned(),
                version: env!("CARGO_PKG_VERSION").to_owned(),
                command: command.to_owned(),
                ..manifest
            },
            fsync: true,
        };
        shared.save()?;
        Ok(OutputDir {
            path: path.to_owned(),
            prefix: String::new(),
            shared: Arc::new(Mutex::new(shared)),
        })
    }

    /// The manifest at `p`: `None` if there is none; an error if it is not absbench's.
    fn read_manifest(p: &Path) -> anyhow::Result<Option<Manifest>> {
        match kind(p)? {
            None => return Ok(None),
            Some(k) if !k.is_file() => bail!(
                "{}: is not a regular file; this folder was not written by absbench",
                p.display()
            ),
            Some(_) => {}
        }
        let text = fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
        let m: Manifest = serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: not an absbench manifest; remove it to use this folder",
                p.display()
            )
        })?;
        if m.tool != TOOL {
            bail!(
                "{}: written by `{}`, not absbench; remove it to use this folder",
                p.display(),
                m.tool
            );
        }
        Ok(Some(m))
    }

    fn lock(&self) -> MutexGuard<'_, Shared> {
        // A panic while holding the lock leaves a consistent manifest: every change is saved whole.
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// This folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether data files are fsynced before their rename (default `true`).
    pub fn set_fsync(&self, on: bool) {
        self.lock().fsync = on;
    }

    /// The components of `rel` relative to the top folder.
    fn rooted(&self, rel: &Path) -> anyhow::Result<Vec<String>> {
        let mut parts: Vec<String> = if self.prefix.is_empty() {
            Vec::new()
        } else {
            self.prefix.split('/').map(str::to_owned).collect()
        };
        parts.extend(components(rel)?);
        Ok(parts)
    }

    /// Creates the parents of `rel`, records `rel` as absbench's and returns its full path (checked:
    /// not a link, not a folder).
    fn claim(&self, shared: &mut Shared, rel: &Path) -> anyhow::Result<PathBuf> {
        let parts = self.rooted(rel)?;
        let (name, dirs) = parts.split_last().context("empty path")?;
        let full = shared.make_dirs(dirs)?.join(name);
        match kind(&full)? {
            Some(k) if k.is_symlink() => bail!(
                "{}: is a symbolic link; absbench does not write through links",
                full.display()
            ),
            Some(k) if k.is_dir() => bail!("{}: is a folder, not a file", full.display()),
            _ => {}
        }
        shared.note_file(&parts.join("/"))?;
        Ok(full)
    }

    /// Writes `bytes` to `rel` atomically: a temporary file in the same folder, fsync, rename.
    /// Refuses a symbolic link at the output path. Returns the full path.
    ///
    /// # Errors
    /// A bad `rel`, a link or a folder in the way, any I/O error, naming the path.
    pub fn write_atomic(&self, rel: &Path, bytes: &[u8]) -> anyhow::Result<PathBuf> {
        let mut shared = self.lock();
        let full = self.claim(&mut shared, rel)?;
        let fsync = shared.fsync;
        drop(shared);
        write_replace(&full, bytes, fsync)?;
        Ok(full)
    }

    /// A file written as it goes, under `rel` + `.partial`, renamed to `rel` by
    /// [`StreamingFile::commit`].
    ///
    /// # Errors
    /// As [`OutputDir::write_atomic`].
    pub fn create_streaming(&self, rel: &Path) -> anyhow::Result<StreamingFile> {
        let mut shared = self.lock();
        let path = self.claim(&mut shared, rel)?;
        let fsync = shared.fsync;
        drop(shared);
        let partial = with_suffix(&path, PARTIAL_SUFFIX);
        remove_if_present(&partial)?;
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&partial)
            .with_context(|| format!("creating {}", partial.display()))?;
        Ok(StreamingFile {
            file,
            partial,
            path,
            fsync,
        })
    }

    /// A temporary stem in this folder, `.NAME-render`, for files that a library writes itself
    /// (a plot writes `STEM.png` and `STEM.svg`); [`OutputDir::adopt`] then moves each into place.
    #[must_use]
    pub fn render_stem(&self, name: &str) -> PathBuf {
        self.path.join(format!(".{name}-render"))
    }

    /// Moves a file a library rendered at `from` (inside this folder) to `rel`, recording it and
    /// refusing a symbolic link or a folder there; returns the final path.
    ///
    /// # Errors
    /// A bad `rel`, a link or a folder in the way, any I/O error.
    pub fn adopt(&self, from: &Path, rel: &Path) -> anyhow::Result<PathBuf> {
        let mut shared = self.lock();
        let full = self.claim(&mut shared, rel)?;
        drop(shared);
        fs::rename(from, &full)
            .with_context(|| format!("renaming {} to {}", from.display(), full.display()))?;
        Ok(full)
    }

    /// A subfolder (created if needed) whose files are recorded in this folder's manifest.
    ///
    /// # Errors
    /// A bad `rel`, a file or link in the way, any I/O error.
    pub fn subdir(&self, rel: &Path) -> anyhow::Result<OutputDir> {
        let parts = self.rooted(rel)?;
        let path = self.lock().make_dirs(&parts)?;
        Ok(OutputDir {
            path,
            prefix: parts.join("/"),
            shared: Arc::clone(&self.shared),
        })
    }

    /// The files the manifest lists under this folder, as full paths (written or about to be).
    pub fn owned_files(&self) -> Vec<PathBuf> {
        let shared = self.lock();
        shared
            .manifest
            .files
            .iter()
            .filter(|f| self.is_under(f))
            .map(|f| shared.root.join(f))
            .collect()
    }

    fn is_under(&self, rel: &str) -> bool {
        self.prefix.is_empty()
            || rel
                .strip_prefix(&self.prefix)
                .is_some_and(|rest| rest.starts_with('/'))
    }

    /// Removes the files and subfolders that the manifest lists as absbench's under this folder
    /// (with their `.partial` and temporary siblings), so that two runs never mix. A listed
    /// subfolder that still holds other files is kept.
    ///
    /// # Errors
    /// A listed path reached through a symbolic link, any I/O error, naming the path.
    pub fn clear_owned(&self) -> anyhow::Result<()> {
        let mut shared = self.lock();
        let root = shared.root.clone();
        let mut kept = Vec::new();
        for f in std::mem::take(&mut shared.manifest.files) {
            if !self.is_under(&f) {
                kept.push(f);
                continue;
            }
            let parts = components(Path::new(&f)).with_context(|| {
                format!("{}: bad entry `{f}`", root.join(MANIFEST_NAME).display())
            })?;
            // Never through a link: a listed folder replaced by a link to elsewhere is refused.
            let mut dir = root.clone();
            for d in &parts[..parts.len() - 1] {
                dir.push(d);
                if kind(&dir)?.is_some_and(|k| k.is_symlink()) {
                    bail!(
                        "{}: is a symbolic link; not clearing through it",
                        dir.display()
                    );
                }
            }
            let full = root.join(&f);
            if kind(&full)?.is_some_and(|k| k.is_dir()) {
                bail!("{}: is now a folder; not removing it", full.display());
            }
            remove_if_present(&full)?;
            remove_if_present(&with_suffix(&full, PARTIAL_SUFFIX))?;
            remove_if_present(&temp_sibling(&full))?;
        }
        shared.manifest.files = kept;
        let mut kept = Vec::new();
        let mut folders = std::mem::take(&mut shared.manifest.folders);
        // Deepest first.
        folders.sort_by_key(|f| std::cmp::Reverse(f.matches('/').count()));
        for f in folders {
            if !self.is_under(&f) {
                kept.push(f);
                continue;
            }
            let full = root.join(&f);
            // A folder that cannot be removed is not empty: something of the user's is in it. Keep
            // it, still ours.
            if kind(&full)?.is_some_and(|k| k.is_dir()) && fs::remove_dir(&full).is_err() {
                kept.push(f);
            }
        }
        kept.sort_by_key(|f| f.matches('/').count());
        shared.manifest.folders = kept;
        shared.save()
    }
}

impl StreamingFile {
    /// The final path (after [`commit`](Self::commit)).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path written to until the commit (`NAME.partial`).
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// Pushes what was written to the disk (fsync), e.g. before exiting on a signal.
    ///
    /// # Errors
    /// Any I/O error, naming the file.
    pub fn sync(&self) -> anyhow::Result<()> {
        self.file
            .sync_all()
            .with_context(|| format!("writing {}", self.partial.display()))
    }

    /// Renames the finished file to its final name (after an fsync, unless the folder turned that
    /// off); returns the final path. A symbolic link now at the final path is refused.
    ///
    /// # Errors
    /// Any I/O error, naming the file.
    pub fn commit(self) -> anyhow::Result<PathBuf> {
        if self.fsync {
            self.sync()?;
        }
        if kind(&self.path)?.is_some_and(|k| k.is_symlink() || k.is_dir()) {
            bail!(
                "{}: is now a symbolic link or a folder; the output stays in {}",
                self.path.display(),
                self.partial.display()
            );
        }
        fs::rename(&self.partial, &self.path).with_context(|| {
            format!(
                "renaming {} to {}",
                self.partial.display(),
                self.path.display()
            )
        })?;
        Ok(self.path)
    }
}

impl Write for StreamingFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file
            .write(buf)
            .map_err(|e| io_context(e, "writing", &self.partial))
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file
            .write_all(buf)
            .map_err(|e| io_context(e, "writing", &self.partial))
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file
            .flush()
            .map_err(|e| io_context(e, "writing", &self.partial))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_errors_name_the_file() {
        let Ok(full) = OpenOptions::new().write(true).open("/dev/full") else {
            return; // not on this system
        };
        let mut f = StreamingFile {
            file: full,
            partial: PathBuf::from("out/x/trace.csv.partial"),
            path: PathBuf::from("out/x/trace.csv"),
            fsync: false,
        };
        let e = f.write_all(&[b'x'; 4096]).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::StorageFull);
        assert_eq!(
            e.to_string(),
            "writing out/x/trace.csv.partial: No space left on device (os error 28)"
        );
    }
}
