//! Configuration: the serde types of the scenario format — time, plant, inputs, demand,
//! forecasts, outputs — and nothing else. It knows no supervisor kind: a `[[supervisor]]`
//! entry's kind table is kept as written and read by that kind's own parameters
//! (`crate::supervisor::<kind>`). This layer is a leaf: it depends on `error` and `limits`
//! only, so the plant, the supervisors, the forecasts, the runner and the loaders all read it
//! and it reads none of them.

mod document;
mod forecast;
mod inputs;
mod plant;
mod run;
mod scenario;

pub use document::*;
pub use forecast::*;
pub use inputs::*;
pub use plant::*;
pub use run::*;
pub use scenario::*;
