//! The files of a run folder: tables, summaries, settings and checkpoints, each written
//! atomically (a temporary file renamed into place) so a killed run never leaves one
//! half-written.

use std::fmt::Write as _;
use std::fs;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use thiserror::Error;

use twolink_trainers::{
    Checkpoint, Evaluation, EvolveSettings, GenerationRecord, Genome, Learning, Sample,
};

/// Failure to read or write a run's files.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The file system refused.
    #[error("cannot {action} `{path}`: {cause}")]
    Io {
        /// What was attempted.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The cause, in the message (not a `source()`, which would print it twice in
        /// an error chain).
        cause: std::io::Error,
    },
    /// A file exists but its content is not what it should be.
    #[error("`{path}` is not a valid {what}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What it should have been.
        what: &'static str,
        /// The parser's words.
        message: String,
    },
    /// Another process writes the run folder.
    #[error(
        "`{path}` is in use by another evolve run (a run folder has one writer at a time): wait for it to end, or choose another folder"
    )]
    Busy {
        /// The folder.
        path: PathBuf,
    },
    /// A figure could not be drawn.
    #[error("cannot draw `{path}`: {message}")]
    Plot {
        /// The image file.
        path: PathBuf,
        /// The drawing library's words.
        message: String,
    },
}

impl OutputError {
    /// Whether the machine failed (a full disk, an I/O error), not the input: a folder that
    /// exists, lies below a file or may not be written is the input's fault.
    pub fn machine_failed(&self) -> bool {
        use std::io::ErrorKind::{
            AlreadyExists, DirectoryNotEmpty, InvalidFilename, InvalidInput, IsADirectory,
            NotADirectory, NotFound, PermissionDenied, ReadOnlyFilesystem,
        };
        matches!(self, OutputError::Io { cause, .. } if !matches!(
            cause.kind(),
            AlreadyExists | DirectoryNotEmpty | InvalidFilename | InvalidInput | IsADirectory
                | NotADirectory | NotFound | PermissionDenied | ReadOnlyFilesystem
        ))
    }
}

/// The error of `action` on `path` that the file system refused with the cause given.
pub(crate) fn io<'a>(
    action: &'static str,
    path: &'a Path,
) -> impl FnOnce(std::io::Error) -> OutputError + 'a {
    move |cause| OutputError::Io {
        action,
        path: path.to_owned(),
        cause,
    }
}

/// The error of a file `path` that is not a valid `what`, as the parser's message says.
fn invalid<'a>(path: &'a Path, what: &'static str) -> impl Fn(String) -> OutputError + 'a {
    move |message| OutputError::Invalid {
        path: path.to_owned(),
        what,
        message,
    }
}

/// The refusal to `action` `path`, of the `kind` the system would give, in our words.
pub(crate) fn refused(
    action: &'static str,
    path: &Path,
    kind: ErrorKind,
    message: impl Into<String>,
) -> OutputError {
    io(action, path)(std::io::Error::new(kind, message.into()))
}

/// Prefix of every temporary file of a run folder: `.tmp-PID-N-NAME`, named per process (and
/// per file within it) so that two writers never share one, with the final name at the end
/// so that its extension (e.g. `.png`) is kept.
pub const TMP_PREFIX: &str = ".tmp-";

fn tmp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!("{TMP_PREFIX}{}-{n}-{name}", std::process::id()))
}

/// Whether `name` is a temporary file of a writer (this version's `.tmp-PID-N-NAME`, or an
/// earlier version's `.NAME.tmp` of a run file: JSON, CSV, TOML, PNG or GIF): what a writer
/// killed before its rename leaves behind. A file of the user's own (`.notes.tmp`) is none.
pub fn is_temporary(name: &str) -> bool {
    let number = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let ours = name.strip_prefix(TMP_PREFIX).is_some_and(|rest| {
        let mut parts = rest.splitn(3, '-');
        let (pid, n, file) = (parts.next(), parts.next(), parts.next());
        pid.is_some_and(number) && n.is_some_and(number) && file.is_some_and(|f| !f.is_empty())
    });
    let before = name
        .strip_prefix('.')
        .and_then(|r| r.strip_suffix(".tmp"))
        .and_then(|file| file.rsplit_once('.'))
        .is_some_and(|(stem, ext)| {
            !stem.is_empty() && ["json", "csv", "toml", "png", "gif"].contains(&ext)
        });
    ours || before
}

/// Writes `contents` to `path` through a temporary file of the same folder (with the same
/// extension), flushed to disk and renamed into place: a reader (or a run resumed after a
/// kill) sees the old file or the new one, never a part.
pub fn write_atomic(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), OutputError> {
    let tmp = tmp_path(path);
    if let Err(cause) = fs::write(&tmp, contents).and_then(|()| fs::File::open(&tmp)?.sync_all()) {
        let _ = fs::remove_file(&tmp);
        return Err(io("write", &tmp)(cause));
    }
    kill_hook::point(Some(&tmp));
    if let Err(cause) = fs::rename(&tmp, path) {
        let _ = fs::remove_file(&tmp);
        return Err(io("rename into place", path)(cause));
    }
    kill_hook::point(None);
    Ok(())
}

/// A test hook of the crash-consistency tests: with `TWOLINK_VE_TEST_KILL_AT=N` in the
/// environment, the process kills itself (SIGKILL, as `kill -9` would) at the N-th point of
/// its file writes, counted from 1. Each file written has two points: its temporary half
/// written (and not renamed), then the file renamed into place. Without the variable, it
/// does nothing.
pub mod kill_hook {
    use std::path::Path;
    use std::sync::OnceLock;
    use std::sync::atomic::{AtomicU64, Ordering};

    /// The environment variable read (once) by the hook.
    pub const VAR: &str = "TWOLINK_VE_TEST_KILL_AT";

    pub(crate) fn point(tmp: Option<&Path>) {
        static PLAN: OnceLock<Option<u64>> = OnceLock::new();
        static SEEN: AtomicU64 = AtomicU64::new(0);
        let Some(at) = *PLAN.get_or_init(|| std::env::var(VAR).ok()?.parse().ok()) else {
            return;
        };
        if SEEN.fetch_add(1, Ordering::SeqCst) + 1 != at {
            return;
        }
        if let Some(f) = tmp.and_then(|t| std::fs::OpenOptions::new().write(true).open(t).ok()) {
            let len = f.metadata().map_or(0, |m| m.len());
            let _ = f.set_len(len / 2);
        }
        eprintln!("{VAR}={at}: killed at this write point");
        die();
    }

    fn die() -> ! {
        #[cfg(unix)]
        {
            use rustix::process::{Signal, getpid, kill_process};
            let _ = kill_process(getpid(), Signal::KILL);
        }
        std::process::abort()
    }
}

/// The temporary files in `dir` (what writers killed before their rename leave), and
/// whether it holds anything else.
fn temporaries(dir: &Path) -> Result<(Vec<PathBuf>, bool), OutputError> {
    let (mut found, mut other) = (Vec::new(), false);
    for entry in fs::read_dir(dir).map_err(io("read", dir))? {
        let entry = entry.map_err(io("read", dir))?;
        let file = entry.file_type().is_ok_and(|t| t.is_file());
        if file && entry.file_name().to_str().is_some_and(is_temporary) {
            found.push(entry.path());
        } else {
            other = true;
        }
    }
    Ok((found, other))
}

/// Removes the temporary files a killed writer left in `dir`. Only a writer that holds the
/// folder's lock may call it (no other writer is then alive to own them).
pub fn remove_temporaries(dir: &Path) -> Result<(), OutputError> {
    for path in temporaries(dir)?.0 {
        fs::remove_file(&path).map_err(io("remove", &path))?;
    }
    Ok(())
}

/// Refuses a folder to create that is, or lies below, a file: the file named, where the
/// system would say only "File exists" or "Not a directory".
fn refuse_a_file_on_the_way(dir: &Path) -> Result<(), OutputError> {
    let file = dir
        .ancestors()
        .filter(|a| !a.as_os_str().is_empty())
        .find(|a| a.exists() && !a.is_dir());
    match file {
        None => Ok(()),
        Some(file) => Err(refused(
            "create",
            dir,
            ErrorKind::NotADirectory,
            format!("`{}` is a file, not a folder", file.display()),
        )),
    }
}

/// Refuses, creating nothing, a folder that [`create_run_dir`] would refuse: one that is or
/// lies below a file, or exists and is not empty. A run checks it before a slow start (a Ray
/// cluster's); `create_run_dir` checks again, for a writer that came meanwhile.
pub fn check_run_dir(dir: &Path) -> Result<(), OutputError> {
    refuse_a_file_on_the_way(dir)?;
    if dir.is_dir() {
        ensure_empty(dir)
    } else {
        Ok(())
    }
}

/// Creates a new, empty run folder. A folder that exists and is not empty is refused, so a
/// run never mixes its files with another's (one that holds only temporary files of a
/// writer killed before its first file is empty).
pub fn create_run_dir(dir: &Path) -> Result<(), OutputError> {
    refuse_a_file_on_the_way(dir)?;
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(io("create", parent))?;
    }
    match fs::create_dir(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == ErrorKind::AlreadyExists && dir.is_dir() => ensure_empty(dir),
        Err(cause) => Err(io("create", dir)(cause)),
    }
}

/// Creates the folder `dir` (it must not exist, or be empty) and takes its lock, which the
/// returned [`DirLock`] holds: of the runs started at once into one folder, one writes it,
/// the others are refused before they write anything.
pub fn claim_dir(dir: &Path) -> Result<DirLock, OutputError> {
    create_run_dir(dir)?;
    lock_empty(dir)
}

/// [`claim_dir`] of a new folder named `base`, `base-2`, … (see [`create_unique_dir`]).
pub fn claim_unique_dir(base: &Path) -> Result<(PathBuf, DirLock), OutputError> {
    let dir = create_unique_dir(base)?;
    lock_empty(&dir).map(|lock| (dir, lock))
}

/// Takes the lock of the folder `dir`, made empty a moment ago, and checks it is still
/// empty under the lock: another writer may have come and gone meanwhile.
pub fn lock_empty(dir: &Path) -> Result<DirLock, OutputError> {
    let lock = lock_dir(dir)?;
    ensure_empty(dir)?;
    Ok(lock)
}

/// Refuses a folder that holds anything but temporary files (what writers killed before
/// their first rename leave): such a folder may be used for a new run.
pub fn ensure_empty(dir: &Path) -> Result<(), OutputError> {
    if temporaries(dir)?.1 {
        return Err(refused(
            "use",
            dir,
            ErrorKind::AlreadyExists,
            "the folder exists and is not empty; choose another",
        ));
    }
    Ok(())
}

/// Creates a folder of a name not taken yet: `base`, else `base-2`, `base-3`, … Each name is
/// taken by creating the folder (which fails if it exists), so runs started at the same
/// moment never share one. Returns the folder.
pub fn create_unique_dir(base: &Path) -> Result<PathBuf, OutputError> {
    if let Some(parent) = base.parent().filter(|p| !p.as_os_str().is_empty()) {
        refuse_a_file_on_the_way(parent)?;
        fs::create_dir_all(parent).map_err(io("create", parent))?;
    }
    let name = base.as_os_str().to_string_lossy().into_owned();
    for n in 1u64.. {
        let dir = if n == 1 {
            base.to_owned()
        } else {
            PathBuf::from(format!("{name}-{n}"))
        };
        match fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == ErrorKind::AlreadyExists => {}
            Err(cause) => return Err(io("create", &dir)(cause)),
        }
    }
    unreachable!("some name of the form base-N is free")
}

/// The exclusive lock of a run folder, held by its one writer for as long as this value
/// lives (the operating system drops it when the process ends, killed or not).
#[derive(Debug)]
pub struct DirLock {
    _file: fs::File,
}

/// Takes the exclusive lock of the folder `dir`, or says that another writer holds it.
pub fn lock_dir(dir: &Path) -> Result<DirLock, OutputError> {
    let file = fs::File::open(dir).map_err(io("open", dir))?;
    #[cfg(unix)]
    {
        use rustix::fs::{FlockOperation, flock};
        flock(&file, FlockOperation::NonBlockingLockExclusive).map_err(|e| match e {
            rustix::io::Errno::WOULDBLOCK => OutputError::Busy {
                path: dir.to_owned(),
            },
            e => io("lock", dir)(e.into()),
        })?;
    }
    Ok(DirLock { _file: file })
}

/// `generations.csv`: one row per generation, the columns of [`GenerationRecord::COLUMNS`].
pub fn generations_csv(history: &[GenerationRecord]) -> String {
    let mut s = GenerationRecord::COLUMNS.join(",");
    s.push('\n');
    for r in history {
        s.push_str(&r.values().join(","));
        s.push('\n');
    }
    s
}

/// The phenotype in the shape of the paper's Table 7.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table7 {
    /// Whether q1, q2 are part of the learner's state.
    pub q1_q2: String,
    /// Whether q̇1, q̇2 are part of the learner's state.
    pub dq1_dq2: String,
    /// Whether τ1, τ2 are actions.
    pub tau1_tau2: String,
    /// Joint-1 damping (N·m·s/rad).
    pub c1: f64,
    /// Joint-2 damping (N·m·s/rad).
    pub c2: f64,
    /// Joint-1 stiffness (N·m/rad).
    pub k1: f64,
    /// Joint-2 stiffness (N·m/rad).
    pub k2: f64,
}

impl Table7 {
    /// The Table 7 view of `genome`.
    pub fn of(genome: &Genome) -> Self {
        let p = genome.phenotype();
        // "used as state", "not used as action", ...
        let used =
            |yes: bool, role: &str| format!("{}used as {role}", if yes { "" } else { "not " });
        Self {
            q1_q2: used(p.observed.angles, "state"),
            dq1_dq2: used(p.observed.rates, "state"),
            tau1_tau2: used(genome.learns(), "action"),
            c1: p.body.c1,
            c2: p.body.c2,
            k1: p.body.k1,
            k2: p.body.k2,
        }
    }
}

/// The summary of one genome's learning run (`best.json`, `evolve eval --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GenomeSummary {
    /// The seven genes.
    pub genome: Genome,
    /// Its figures: Σ rewards, the trials' endings and the steps simulated.
    #[serde(flatten)]
    pub figures: Evaluation,
    /// The phenotype (Table 7).
    pub phenotype: Table7,
}

impl GenomeSummary {
    /// The summary of `genome` with its figures.
    pub fn new(genome: Genome, figures: &Evaluation) -> Self {
        Self {
            genome,
            figures: *figures,
            phenotype: Table7::of(&genome),
        }
    }
}

/// `response.csv`: the first row is the start state; each further row is the state at the
/// end of a step and the torques held during it.
pub fn response_csv(start: [f64; 4], samples: &[Sample]) -> String {
    let mut s = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    let [q1, q2, dq1, dq2] = start;
    let _ = writeln!(s, "0,{q1},{q2},{dq1},{dq2},0,0");
    for x in samples {
        let _ = writeln!(
            s,
            "{:.3},{},{},{},{},{},{}",
            x.t, x.state.q1, x.state.q2, x.state.dq1, x.state.dq2, x.tau[0], x.tau[1]
        );
    }
    s
}

/// `success_rate.csv`: success rate per window of trials.
pub fn success_rate_csv(rates: &[(usize, f64)]) -> String {
    let mut s = String::from("trials_end,success_rate\n");
    for (end, rate) in rates {
        let _ = writeln!(s, "{end},{rate}");
    }
    s
}

/// Writes a value as pretty JSON with a final newline.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| invalid(path, "JSON value")(e.to_string()))?;
    text.push('\n');
    write_atomic(path, text)
}

/// The settings as TOML, with a header saying what the file is.
pub fn settings_toml(settings: &EvolveSettings) -> String {
    let body = toml::to_string(settings).expect("settings are plain data");
    format!("# Settings of this evolve run; `evolve --config` accepts this file as it is.\n{body}")
}

/// The largest settings file read (1 MiB); a settings file is a few hundred bytes.
pub const MAX_SETTINGS_BYTES: u64 = 1 << 20;

/// The largest checkpoint read (1 GiB); the paper's run writes about 0.5 MiB.
pub const MAX_CHECKPOINT_BYTES: u64 = 1 << 30;

/// Reads a regular file of at most `limit` bytes. Anything else (a folder, a device such as
/// `/dev/zero`, a FIFO, which would block) is refused before it is opened, and a file that
/// grows past the limit while being read is refused too.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, OutputError> {
    use std::io::Read as _;
    let refuse = |message: String| refused("read", path, ErrorKind::InvalidInput, message);
    let meta = fs::metadata(path).map_err(io("read", path))?;
    if !meta.is_file() {
        return Err(refuse("not a regular file".into()));
    }
    let too_large = || refuse(format!("larger than the {limit} bytes read at most"));
    if meta.len() > limit {
        return Err(too_large());
    }
    let file = fs::File::open(path).map_err(io("read", path))?;
    if !file.metadata().map_err(io("read", path))?.is_file() {
        return Err(refuse("not a regular file".into()));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(io("read", path))?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

/// Reads settings from a TOML file; unknown keys and out-of-range values are errors.
pub fn read_settings(path: &Path) -> Result<EvolveSettings, OutputError> {
    read_settings_as(path, false)
}

/// [`read_settings`] of a run folder's `config.toml`, which names every setting as the run
/// wrote it: a file cut short or edited is refused, not read as the defaults.
pub fn read_run_settings(path: &Path) -> Result<EvolveSettings, OutputError> {
    read_settings_as(path, true)
}

fn read_settings_as(path: &Path, all: bool) -> Result<EvolveSettings, OutputError> {
    let bytes = read_bounded(path, MAX_SETTINGS_BYTES)?;
    let invalid = invalid(path, "evolve config");
    let text = String::from_utf8(bytes).map_err(|e| invalid(format!("not UTF-8 text: {e}")))?;
    settings_from(&text, all).map_err(invalid)
}

/// The settings' keys, nested as in the file (the defaults', serialised), with the keys a
/// file holds only when they are not at their default (see [`OPTIONAL_KEYS`]).
fn settings_shape() -> Value {
    let mut s = EvolveSettings::default();
    s.ga.learning = Learning::Off;
    serde_json::to_value(s).expect("settings are plain data")
}

/// Keys left out of a file at their default, so that files made before them read the same:
/// `ga.learning` (gene 3 free, the paper). Paths from the settings' root.
const OPTIONAL_KEYS: &[&str] = &["ga.learning"];

/// Whether `path` (from the root of a file, e.g. `settings.ga.learning` in a checkpoint)
/// names one of [`OPTIONAL_KEYS`].
fn optional(path: &str) -> bool {
    OPTIONAL_KEYS
        .iter()
        .any(|o| path == *o || path.strip_suffix(o).is_some_and(|p| p.ends_with('.')))
}

/// The path of `key` in the section at `at` (`section.key`; the key alone at the root).
fn key_path(at: &str, key: &str) -> String {
    if at.is_empty() {
        key.to_owned()
    } else {
        format!("{at}.{key}")
    }
}

/// Checks the nesting of `given` against `shape`: each section a table (not, e.g., an array
/// read position by position), and no key that `shape` does not have; with `all`, no key of
/// `shape` missing either. Values themselves are the parser's to check.
fn check_keys(given: &Value, shape: &Value, at: &str, all: bool) -> Result<(), String> {
    let Value::Object(fields) = shape else {
        return Ok(());
    };
    let names = || fields.keys().cloned().collect::<Vec<_>>().join(", ");
    let Value::Object(map) = given else {
        return Err(format!(
            "`{at}` must be a table of named keys ({}), not {}",
            names(),
            match given {
                Value::Array(_) => "an array",
                _ => "a single value",
            }
        ));
    };
    let path = |key: &str| key_path(at, key);
    for (key, value) in map {
        let Some(inner) = fields.get(key) else {
            return Err(format!(
                "unknown key `{}`: expected one of {}",
                path(key),
                names()
            ));
        };
        check_keys(value, inner, &path(key), all)?;
    }
    if all {
        if let Some(key) = fields
            .keys()
            .find(|k| !map.contains_key(*k) && !optional(&path(k)))
        {
            return Err(format!("missing key `{}`", path(key)));
        }
    }
    Ok(())
}

/// The first key of a section whose value alone the settings refuse, as `section.key`. The
/// parser points a value it reads through the task's settings (`dt`, `max_steps`, `start`
/// of `[learning]`) at the section's header, not at the key.
fn refused_key(table: &toml::Table) -> Option<String> {
    table.iter().find_map(|(section, inner)| {
        inner.as_table()?.iter().find_map(|(key, value)| {
            let lone = toml::Table::from_iter([(key.clone(), value.clone())]);
            let file = toml::Table::from_iter([(section.clone(), lone.into())]);
            EvolveSettings::deserialize(file)
                .is_err()
                .then(|| format!("{section}.{key}"))
        })
    })
}

/// Parses and validates settings from TOML text.
pub fn parse_settings(text: &str) -> Result<EvolveSettings, String> {
    settings_from(text, false)
}

/// [`parse_settings`]; with `all`, every key must be given.
fn settings_from(text: &str, all: bool) -> Result<EvolveSettings, String> {
    let table: toml::Table = toml::from_str(text).map_err(|e| in_words(&e.to_string()))?;
    let given = serde_json::to_value(&table).map_err(|e| e.to_string())?;
    check_keys(&given, &settings_shape(), "", all)?;
    let s: EvolveSettings = toml::from_str(text).map_err(|e| {
        let message = in_words(&e.to_string());
        let line_start =
            |r: std::ops::Range<usize>| text[..r.start].rfind('\n').map_or(0, |i| i + 1);
        let at_header = e
            .span()
            .is_some_and(|r| text[line_start(r)..].trim_start().starts_with('['));
        match refused_key(&table) {
            Some(key) if at_header => format!("{message} (the value of `{key}`)"),
            _ => message,
        }
    })?;
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}

/// The parser's message with the Rust type it expected (`expected u32`) said in words.
/// The range is the type's only for a number too large for it; a negative one or another
/// kind of value is told what kind of value the setting takes (its own range is checked
/// once it is one).
fn in_words(message: &str) -> String {
    let whole = |max: u64| {
        if message.contains("invalid value: integer `-") {
            "expected a whole number, 0 or more".to_owned()
        } else if message.contains("invalid value: integer") {
            format!("expected a whole number of at most {max}")
        } else {
            "expected a whole number".to_owned()
        }
    };
    [
        ("expected u32", whole(u32::MAX.into())),
        ("expected u64", whole(u64::MAX)),
        ("expected usize", whole(usize::MAX as u64)),
        ("expected f64", "expected a number".to_owned()),
        ("expected i64", "expected a whole number".to_owned()),
        (
            "u64 value was too large",
            "expected a whole number no larger than 9223372036854775807 (the largest integer a \
             TOML file holds)"
                .to_owned(),
        ),
    ]
    .iter()
    .fold(shortened(message), |m, (rust, words)| {
        m.replace(rust, words)
    })
}

/// The parser's message with each quoted line of the file cut to its first 120 characters:
/// a file of one long line (a checkpoint given as a config) is not printed whole.
fn shortened(message: &str) -> String {
    const MOST: usize = 120;
    message
        .lines()
        .map(|line| match line.char_indices().nth(MOST) {
            Some((cut, _)) => format!("{} …", &line[..cut]),
            None => line.to_owned(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The first setting in which two runs' settings differ, as `section.key` with both
/// values, or None if they agree.
pub fn settings_difference(
    a: &EvolveSettings,
    b: &EvolveSettings,
) -> Option<(String, String, String)> {
    fn walk(a: &Value, b: &Value, at: String) -> Option<(String, String, String)> {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => x.iter().find_map(|(k, v)| {
                let value = y.get(k).unwrap_or(&Value::Null);
                walk(v, value, key_path(&at, k))
            }),
            _ if a == b => None,
            _ => Some((at, a.to_string(), b.to_string())),
        }
    }
    if a == b {
        return None;
    }
    let (x, y) = (
        serde_json::to_value(a).expect("plain data"),
        serde_json::to_value(b).expect("plain data"),
    );
    walk(&x, &y, String::new())
        .or_else(|| Some(("settings".into(), format!("{a:?}"), format!("{b:?}"))))
}

/// Name of the checkpoint file inside a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";

/// A checkpoint as the JSON text of `checkpoint.json`.
pub fn checkpoint_json(cp: &Checkpoint) -> String {
    serde_json::to_string(cp).expect("checkpoint is plain data")
}

/// Parses the JSON text of a checkpoint (the parser's words on failure). Its settings must
/// name every key, so that a deleted section is not read as the defaults.
pub fn parse_checkpoint(text: &[u8]) -> Result<Checkpoint, String> {
    let value: Value = serde_json::from_slice(text).map_err(|e| e.to_string())?;
    let settings = value
        .get("settings")
        .ok_or_else(|| "missing key `settings`".to_owned())?;
    check_keys(settings, &settings_shape(), "settings", true)?;
    // A history row's keys are the columns of generations.csv (serde cannot refuse others
    // in a flattened struct).
    let rows = value.get("history").and_then(|h| h.as_array());
    for (i, row) in rows.into_iter().flatten().enumerate() {
        let keys = row.as_object().into_iter().flat_map(|m| m.keys());
        if let Some(k) = keys
            .into_iter()
            .find(|k| !GenerationRecord::COLUMNS.contains(&k.as_str()))
        {
            return Err(format!(
                "unknown key `history[{i}].{k}`: expected one of {}",
                GenerationRecord::COLUMNS.join(", ")
            ));
        }
    }
    serde_path_to_error::deserialize(value).map_err(|e| {
        let at = e.path().to_string();
        format!("`{at}`: {}", in_words(&e.into_inner().to_string()))
    })
}

/// Saves a checkpoint atomically.
pub fn write_checkpoint(dir: &Path, cp: &Checkpoint) -> Result<(), OutputError> {
    write_atomic(&dir.join(CHECKPOINT_FILE), checkpoint_json(cp))
}

/// Loads the checkpoint of a run folder.
pub fn read_checkpoint(dir: &Path) -> Result<Checkpoint, OutputError> {
    let path = dir.join(CHECKPOINT_FILE);
    let text = read_bounded(&path, MAX_CHECKPOINT_BYTES)?;
    parse_checkpoint(&text).map_err(invalid(&path, "evolve checkpoint"))
}
