//! Tests as data: scenario files, the closed-loop runner, traces and metrics.
//!
//! Where the crate sits in the data flow:
//!
//! ```text
//! scenario.toml ──► Scenario (validated, SI) ──► Bench (absbench-plant) + Box<dyn Controller> (absbench-control)
//!                                               └─► Runner: plant every dt_s, controller every 10 ms (held)
//!                                                     └─► Trace (columnar, Table II) ──► metrics::Summary
//! ```
//!
//! The library never writes files on its own: [`Trace::write_csv`] takes a writer and
//! [`metrics::Summary`] serialises with serde; the `absbench` binary does the I/O.
//!
//! # Examples
//!
//! ```
//! use absbench_sim::{metrics, Scenario};
//! let text = r#"
//! name = "wet"
//! initial_speed_mps = 10.0
//! duration_s = 3.0
//! [controller]
//! kind = "paper-fuzzy"
//! [[surface]]
//! from_s = 0.0
//! road = "wet-asphalt"
//! "#;
//! let scenario = Scenario::parse(text, std::path::Path::new("wet.toml"))?;
//! let run = absbench_sim::run(&scenario).map_err(|e| e.error)?;
//! let summary = metrics::summarize(&run.trace, &scenario.metrics_config(), &scenario.name, "paper-fuzzy");
//! assert!(summary.stopped);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod metrics;
mod plan;
pub mod runner;
pub mod scenario;
pub mod sink;
pub mod trace;

pub use absbench_plant::fmt_num;
pub use plan::RunPlan;
pub use runner::{RunControl, RunError, RunOutput, Runner, SimError, StopReason, run};
pub use scenario::{Problem, Scenario, ScenarioError};
pub use sink::TraceSink;
pub use trace::{Channel, Trace};
