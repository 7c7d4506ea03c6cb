//! Solar farm: available AC power from the weather, and `min(available, set point)` as its
//! low-level response (inverters curtail within a step).

use crate::config::SolarSpec;

/// Solar farm state.
#[derive(Debug, Clone)]
pub struct SolarFarm {
    capacity_dc_kw: f64,
    capacity_ac_kw: f64,
    gamma_per_c: f64,
    derate: f64,
}

/// One step's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolarStep {
    /// Available AC power, kW.
    pub available_kw: f64,
    /// Delivered AC power, kW.
    pub power_kw: f64,
}

impl SolarFarm {
    /// A farm from its specification.
    pub fn new(spec: &SolarSpec) -> Self {
        SolarFarm {
            capacity_dc_kw: spec.capacity_dc_kw,
            capacity_ac_kw: spec.capacity_dc_kw / spec.dc_ac_ratio,
            gamma_per_c: spec.temp_coefficient_per_c,
            derate: (1.0 - spec.losses_pct / 100.0) * spec.inverter_efficiency_pct / 100.0,
        }
    }

    /// AC capacity, kW.
    pub fn capacity_ac_kw(&self) -> f64 {
        self.capacity_ac_kw
    }

    /// Available AC power of the simple model, kW: horizontal irradiance on the DC rating,
    /// corrected for cell temperature (NOCT 45 deg C) and derated for losses and inverter.
    pub fn available_kw(&self, ghi_w_m2: f64, air_temp_c: f64) -> f64 {
        let g = ghi_w_m2.max(0.0);
        let t_cell = air_temp_c + g / 800.0 * (45.0 - 20.0);
        let dc = self.capacity_dc_kw * g / 1000.0 * (1.0 + self.gamma_per_c * (t_cell - 25.0));
        (dc * self.derate).clamp(0.0, self.capacity_ac_kw)
    }

    /// Advances one step with set point `setpoint_kw` and precomputed availability.
    pub fn step(&mut self, available_kw: f64, setpoint_kw: f64) -> SolarStep {
        SolarStep {
            available_kw,
            power_kw: available_kw.min(setpoint_kw.max(0.0)),
        }
    }
}
