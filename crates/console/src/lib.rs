//! The bench console: one web page, served by the binary, and the JSON / WebSocket API under
//! `/api/` that the page itself uses (see `docs/console.md` for the API and the user's guide).
//!
//! This crate knows HTTP, the control lease, the live fan-out and the data folder. How a test is
//! run and recorded is the caller's: a [`TestRunner`] (the command-line tool's runs a test through
//! the rig's main application and writes the folder `absbench rig` writes) that tees the trace's
//! rows into a [`LiveTap`].
//!
//! ```text
//!  browser ──HTTP/JSON──► router (axum) ──► store (DATA/scenarios, DATA/runs)
//!     ▲                      │ POST /api/runs
//!     │ WebSocket            ▼
//!     └──── hub ◄── LiveTap ◄── TestRunner (rig: control, movements, supervisor, acquisition)
//!       (20 Hz rows, 5 Hz status from the RigMonitor, end, lease changes)
//! ```

pub mod api;
pub mod assets;
pub mod check;
pub mod error;
pub mod live;
pub mod store;
pub mod surface;
pub mod util;

use std::future::Future;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use absbench_sim::{RunPlan, Scenario};

pub use error::{ApiError, ProblemOut};
pub use live::{Hub, LiveTap, RunControls, RunEnd, RunInfo, RunMode};
pub use store::Store;

/// Largest request body, bytes (1 MiB): larger ones are answered 413.
pub const MAX_BODY_BYTES: usize = 1024 * 1024;

/// A control lease not renewed for this long lapses (the page renews every 3 s).
pub const LEASE_FOR: Duration = Duration::from_secs(10);

/// A test to run, checked: nothing has moved yet.
#[derive(Debug)]
pub struct Job {
    /// The run id: its folder's name under DATA/runs/.
    pub id: String,
    /// The scenario's name.
    pub name: String,
    /// The scenario text that runs (written as `scenario.toml` beside the results).
    pub text: String,
    /// The scenario.
    pub scenario: Scenario,
    /// Its plan.
    pub plan: RunPlan,
    /// Real time or lockstep.
    pub mode: RunMode,
    /// The run's folder (does not exist yet).
    pub dir: PathBuf,
}

/// A test the runner would not start: nothing moved.
#[derive(Debug, Clone)]
pub struct Refused {
    /// Why (the supervisor's refusal, a bench unreachable or busy).
    pub message: String,
    /// The problems, for the editor (line 0 when they concern the whole test).
    pub problems: Vec<ProblemOut>,
}

/// How a test is run and recorded (the command-line tool's: through the rig).
pub trait TestRunner: Send + Sync + 'static {
    /// `sim` or `udp://HOST:PORT`.
    fn bench(&self) -> String;

    /// The bench's ranges, for `/api/info` (JSON, SI units).
    fn limits(&self) -> serde_json::Value;

    /// The supervisor's check before the start, against the bench's ranges.
    ///
    /// # Errors
    /// The refusal as a sentence.
    fn check(&self, plan: &RunPlan, mode: RunMode) -> Result<(), String>;

    /// Starts the test on its own threads and returns at once. The runner tees the trace's rows
    /// into `live` as they are acquired, takes `controls` (the operator's fail-safe request and
    /// the monitor) into the rig's options, writes the run's folder, and ends with
    /// [`LiveTap::finish`].
    ///
    /// # Errors
    /// [`Refused`] when the test could not start; nothing moved.
    fn start(&self, job: Job, live: LiveTap, controls: RunControls) -> Result<(), Refused>;
}

/// What the server shares between requests.
pub struct AppState {
    /// The runner.
    pub runner: Arc<dyn TestRunner>,
    /// The data folder.
    pub store: Store,
    /// The live run, the lease, the viewers.
    pub hub: Arc<Hub>,
    /// The token every /api/ request needs, if set.
    pub token: Option<String>,
    /// The runnable example scenarios.
    pub examples: Vec<assets::Example>,
    /// Set at shutdown: the WebSocket viewers close.
    pub closing: tokio::sync::watch::Sender<bool>,
}

impl std::fmt::Debug for AppState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AppState")
            .field("store", &self.store)
            .field("token", &self.token.as_ref().map(|_| "…"))
            .finish_non_exhaustive()
    }
}

impl AppState {
    /// The state of a server on `store` with `runner`; the lease lapses after `lease_for`.
    pub fn new(
        runner: Arc<dyn TestRunner>,
        store: Store,
        token: Option<String>,
        lease_for: Duration,
    ) -> Arc<AppState> {
        let base = store.unsaved_path();
        let examples = assets::examples(|text, _| {
            check::runnable(text, &base).map(|s| (s.name, s.description))
        });
        Arc::new(AppState {
            runner,
            store,
            hub: Arc::new(Hub::new(lease_for)),
            token,
            examples,
            closing: tokio::sync::watch::channel(false).0,
        })
    }
}

/// The ticker: `rows` at 20 Hz, `status` at 5 Hz, `end`, lease changes (see [`Hub::tick`]).
pub async fn ticker(hub: Arc<Hub>) {
    let mut iv = tokio::time::interval(live::TICK);
    iv.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut n = 0u64;
    loop {
        iv.tick().await;
        n += 1;
        hub.tick(n);
    }
}

/// Serves `state` on `listener` until `shutdown` resolves; then waits (at most `drain`) for the
/// live run to end (the caller has asked it to stop), lets the viewers get its `end`, closes the
/// WebSockets and returns.
///
/// # Errors
/// The listener's I/O errors.
pub async fn serve(
    listener: tokio::net::TcpListener,
    state: Arc<AppState>,
    shutdown: impl Future<Output = ()> + Send + 'static,
    drain: Duration,
) -> std::io::Result<()> {
    let app = api::router(Arc::clone(&state));
    let tick = tokio::spawn(ticker(Arc::clone(&state.hub)));
    let st = Arc::clone(&state);
    let r = axum::serve(listener, app)
        .with_graceful_shutdown(async move {
            shutdown.await;
            let until = tokio::time::Instant::now() + drain;
            while !st.hub.is_idle() && tokio::time::Instant::now() < until {
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            // The end message is queued: give the viewers a moment to get it.
            tokio::time::sleep(Duration::from_millis(200)).await;
            let _ = st.closing.send(true);
        })
        .await;
    tick.abort();
    r
}

/// The bench's ranges as `/api/info` gives them (SI units).
#[must_use]
pub fn limits_json(d: &absbench_link::BenchDescription) -> serde_json::Value {
    let l = &d.limits;
    let r = |x: absbench_plant::Range| serde_json::json!([x.min, x.max]);
    serde_json::json!({
        "max_belt_speed_mps": l.max_belt_speed_mps,
        "normal_load_n": r(l.normal_load_n),
        "pressure_pa": r(l.pressure_pa),
        "dt_s": r(l.dt_s),
        "camber_rad": r(l.camber_rad),
        "slip_angle_rad": r(l.slip_angle_rad),
        "lateral_position_m": r(l.lateral_position_m),
        "camber_rate_rad_per_s": l.camber_rate_rad_per_s,
        "slip_angle_rate_rad_per_s": l.slip_angle_rate_rad_per_s,
        "normal_load_rate_n_per_s": l.normal_load_rate_n_per_s,
        "lateral_rate_m_per_s": l.lateral_rate_m_per_s,
        "valve_max_voltage_v": d.amplifier.max_voltage_v,
        "valve_pressure_per_volt_pa_per_v": d.amplifier.pressure_per_volt_pa_per_v,
        "bench_dt_s": d.dt_s,
        "sensor_period_s": d.sensor_period_s,
        "rolling_radius_m": d.rolling_radius_m,
        "initial_speed_mps": d.initial_speed_mps,
    })
}

/// Why the server could not start or serve.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The address could not be bound (in use, not this machine's, no permission).
    #[error("--listen {addr}: {reason}")]
    Bind {
        /// The address.
        addr: std::net::SocketAddr,
        /// Why, in words.
        reason: String,
    },
    /// Any other I/O error.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// Serves `state` at `addr` on a runtime of its own (2 worker threads) until `stop` is set;
/// `bound` is called with the bound address (the port when `addr`'s is 0) before the first
/// request is taken.
///
/// # Errors
/// [`ServeError::Bind`] naming the address and why (an address in use is said so).
pub fn serve_blocking(
    addr: std::net::SocketAddr,
    state: Arc<AppState>,
    stop: &'static std::sync::atomic::AtomicBool,
    drain: Duration,
    bound: impl FnOnce(std::net::SocketAddr) -> std::io::Result<()>,
) -> Result<(), ServeError> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("console")
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| ServeError::Bind {
                addr,
                reason: match e.kind() {
                    std::io::ErrorKind::AddrInUse => {
                        "the address is in use (another server listens there): choose another port"
                            .to_owned()
                    }
                    std::io::ErrorKind::AddrNotAvailable => {
                        "the address is not one of this machine's".to_owned()
                    }
                    std::io::ErrorKind::PermissionDenied => {
                        "permission denied (ports below 1024 need privileges)".to_owned()
                    }
                    _ => e.to_string(),
                },
            })?;
        bound(listener.local_addr()?)?;
        let shutdown = async move {
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        };
        serve(listener, state, shutdown, drain).await?;
        Ok(())
    })
}
