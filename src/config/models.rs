//! Defaults of the planners' and FO's own plant models, shared by their tables.

/// Default derate of the supervisors' solar model: PVWatts' 14.08 % system losses and 96 %
/// inverter efficiency lumped into one factor (serde default shared by FO and the planners).
pub fn default_solar_derate() -> f64 {
    (1.0 - 0.1408) * 0.96
}

/// Default ground albedo of the supervisors' irradiance model.
pub fn default_albedo() -> f64 {
    0.2
}

/// Serde default 1.0 (efficiencies that default to "no loss").
pub fn default_one() -> f64 {
    1.0
}
