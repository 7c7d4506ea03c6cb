//! Integration tests: one binary, one module per area.

mod it {
    pub mod accounting;
    pub mod architecture;
    pub mod battery_reference;
    pub mod benchmark;
    pub mod cli;
    pub mod common;
    pub mod dispatch;
    pub mod docs;
    pub mod downscale;
    pub mod faults;
    pub mod fo;
    pub mod hostile;
    pub mod hycon_generic;
    pub mod invariants;
    pub mod modes;
    pub mod paper;
    pub mod parquet;
    pub mod plant_reference;
    pub mod poi;
    pub mod poi_dynamic;
    pub mod pv_fast;
    pub mod qp_equivalence;
    pub mod readers;
    pub mod registry;
    pub mod regression;
    pub mod report;
    pub mod runs;
    pub mod scenarios;
    pub mod settings;
    pub mod setup;
    pub mod stats;
    pub mod streaming;
    pub mod sweep;
}
