//! # hwb — a workbench for supervisory control of hybrid power plants
//!
//! Wind farm + solar farm + battery, simulated as a "truth" plant; supervisory controllers
//! behind one [`Supervisor`] trait (the seed paper's online feedback optimization, an offline
//! dispatch baseline, NREL hycon's rules, an experimental MILP mode selector) see only
//! measurements and forecasts, and are compared on the same weather and demand.
//!
//! The pieces, in the order data flows through them:
//! - [`scenario`]: TOML scenario files -> validated [`Scenario`] -> [`Inputs`] on the grid;
//! - [`data`]: readers of the wind, irradiance and regulation formats, with errors that name
//!   file, line and field;
//! - [`plant`]: the plant models (sign convention of battery power: + = discharging, written
//!   once in [`plant::battery`]);
//! - [`supervisor`]: the trait and the supervisors;
//! - [`sim`]: the runner, observers and trace recording;
//! - [`metrics`]: tracking, energy, battery and compute metrics;
//! - [`workbench`]: running and comparing supervisors and writing outputs;
//! - [`baseline`]: blessed metrics that regression tests hold runs to.

/// Declares the modules that read user input. In them parsed numbers reach integers only through
/// `crate::num`'s checked conversions, so clippy's truncating, sign-losing and wrapping casts are
/// errors (the rest of the crate casts values it has bounded itself). The one list of them; the
/// standalone plant readers are the one submodule elsewhere (`plant/mod.rs`).
macro_rules! reading_user_input {
    ($($m:ident),* $(,)?) => {
        $(
            #[deny(
                clippy::cast_possible_truncation,
                clippy::cast_sign_loss,
                clippy::cast_possible_wrap
            )]
            pub mod $m;
        )*
    };
}

reading_user_input!(
    benchmark, budget, data, files, forecast, limits, scenario, sweep, time, workbench
);

pub mod baseline;
pub mod config;
pub mod downscale;
pub mod error;
pub mod fuzzing;
pub mod interp;
pub mod metrics;
pub mod num;
pub mod plant;
pub mod progress;
pub mod qp;
pub mod report;
pub mod rng;
pub mod sim;
pub mod solar;
pub mod stats;
pub mod supervisor;
pub mod window;

pub use error::{Error, ErrorKind, Result};
pub use forecast::{Forecast, PerfectForecast, Weather};
pub use metrics::{Metrics, MetricsAccumulator};
pub use plant::{ComponentSetPoints, Plant, PlantInfo, PlantSeries, PlantStep};
pub use scenario::{Inputs, Scenario, build_inputs};
pub use sim::{Observer, Row, RunInfo, RunOutcome, TraceBuffer, run};
pub use supervisor::{
    BatteryMode, Decision, Diagnostics, Observation, RunContext, SetPoints, Status, Supervisor,
};

/// The workbench version recorded in baselines and reports.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
