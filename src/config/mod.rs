//! Configuration: the serde types of every file format the workbench reads — scenarios
//! (with the supervisors' and forecasts' tables) — and nothing else. This layer is a leaf: it
//! depends on `error` and `limits` only, so the plant, the supervisors, the forecasts, the
//! runner and the loaders all read it and it reads none of them.

mod dispatch;
mod document;
mod fo;
mod fo_switching;
mod forecast;
mod inputs;
mod mode;
pub mod models;
mod plant;
mod rule;
mod run;
mod scenario;

pub use dispatch::*;
pub use document::*;
pub use fo::*;
pub use fo_switching::*;
pub use forecast::*;
pub use inputs::*;
pub use mode::*;
pub use plant::*;
pub use rule::*;
pub use run::*;
pub use scenario::*;
