//! Wind farm: per-turbine available power from the power table at each turbine's local speed,
//! and the low-level turbine response of Hercules 2.2's filter model.
//!
//! Each step, a turbine's target is `min(available, set point)`; its power moves toward the
//! target by the first-order filter `alpha = 1 - exp(-dt / tau)` and is then capped at the set
//! point again. So increases (and drops of the wind) are filtered with time constant `tau`, and
//! curtailment is immediate.

use super::turbine::PowerTable;
use crate::config::{Distribution, WindSpec};

/// Wind farm state.
#[derive(Debug, Clone)]
pub struct WindFarm {
    table: PowerTable,
    n: usize,
    rating_kw: f64,
    alpha: f64,
    distribution: Distribution,
    /// Turbine x, m (east).
    pub x_m: Vec<f64>,
    /// Turbine y, m (north).
    pub y_m: Vec<f64>,
    local_speed_mps: Vec<f64>,
    available_kw: Vec<f64>,
    setpoint_kw: Vec<f64>,
    power_kw: Vec<f64>,
    /// Per turbine, the power table interval of its last lookup (where the next one starts).
    hints: Vec<usize>,
}

/// One step's farm totals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindStep {
    /// Sum of the turbines' available power (unfiltered), kW.
    pub available_kw: f64,
    /// Farm power, kW.
    pub power_kw: f64,
}

impl WindFarm {
    /// A farm running uncurtailed with its turbines at `initial_speed_mps` (rotor average), as
    /// Hercules initialises its filter.
    pub fn new(spec: &WindSpec, table: PowerTable, dt_s: f64, initial_speed_mps: f64) -> Self {
        let n = spec.n_turbines;
        let rating_kw = farm_rating_kw(spec, &table);
        let (x_m, y_m) = if spec.layout_x_m.is_empty() {
            // A single north-south row at 5 D: a layout is only needed for wakes.
            let d = 5.0 * spec.rotor_diameter_m;
            (vec![0.0; n], (0..n).map(|i| i as f64 * d).collect())
        } else {
            (spec.layout_x_m.clone(), spec.layout_y_m.clone())
        };
        let p0 = table.power_kw(initial_speed_mps);
        WindFarm {
            alpha: 1.0 - (-dt_s / spec.filter_tau_s).exp(),
            distribution: spec.distribution,
            local_speed_mps: vec![initial_speed_mps; n],
            available_kw: vec![p0; n],
            setpoint_kw: vec![f64::INFINITY; n],
            hints: vec![0; n],
            power_kw: vec![p0; n],
            table,
            n,
            rating_kw,
            x_m,
            y_m,
        }
    }

    /// Puts every turbine at its available power for free stream `ambient_speed_mps` and wake
    /// `factors`, uncurtailed (the state before the first step).
    pub fn start(&mut self, ambient_speed_mps: f64, factors: &[f64], density_factor: f64) {
        for (i, f) in factors.iter().enumerate().take(self.n) {
            let v = ambient_speed_mps * f;
            self.local_speed_mps[i] = v;
            let p = self.table.power_kw(v * density_factor);
            self.available_kw[i] = p;
            self.power_kw[i] = p;
        }
    }

    /// Number of turbines.
    pub fn n_turbines(&self) -> usize {
        self.n
    }

    /// Farm rating, kW.
    pub fn rating_kw(&self) -> f64 {
        self.rating_kw
    }

    /// The turbine power table.
    pub fn table(&self) -> &PowerTable {
        &self.table
    }

    /// Per-turbine available power of the last step, kW.
    pub fn turbine_available_kw(&self) -> &[f64] {
        &self.available_kw
    }

    /// Per-turbine power of the last step, kW.
    pub fn turbine_power_kw(&self) -> &[f64] {
        &self.power_kw
    }

    /// Farm power of the last step, kW.
    pub fn power_kw(&self) -> f64 {
        self.power_kw.iter().sum()
    }

    /// Per-turbine rotor-average speeds of the last step, m/s.
    pub fn local_speed_mps(&self) -> &[f64] {
        &self.local_speed_mps
    }

    /// Advances one step with farm set point `setpoint_kw`. Each turbine's rotor-average speed is
    /// the free-stream speed times its factor from the latest wake evaluation (`factors`, one per
    /// turbine; [`crate::plant::exogenous::WakeSeries`]); `density_factor` is the
    /// `(rho / 1.225)^(1/3)` scaling of the speed in the power lookup.
    pub fn step(
        &mut self,
        ambient_speed_mps: f64,
        factors: &[f64],
        density_factor: f64,
        setpoint_kw: f64,
    ) -> WindStep {
        for (v, f) in self.local_speed_mps.iter_mut().zip(factors) {
            *v = ambient_speed_mps * f;
        }
        let mut total_avail = 0.0;
        for i in 0..self.n {
            let a = self
                .table
                .power_kw_from(self.local_speed_mps[i] * density_factor, &mut self.hints[i]);
            self.available_kw[i] = a;
            total_avail += a;
        }
        let sp = setpoint_kw.clamp(0.0, self.rating_kw);
        match self.distribution {
            Distribution::Proportional if total_avail > 0.0 => {
                for i in 0..self.n {
                    self.setpoint_kw[i] = sp * self.available_kw[i] / total_avail;
                }
            }
            _ => self.setpoint_kw.fill(sp / self.n as f64),
        }
        let mut total = 0.0;
        for i in 0..self.n {
            let target = self.available_kw[i].min(self.setpoint_kw[i]).max(0.0);
            let p = self.alpha * target + (1.0 - self.alpha) * self.power_kw[i];
            let p = p.min(self.setpoint_kw[i]).max(0.0);
            self.power_kw[i] = p;
            total += p;
        }
        WindStep {
            available_kw: total_avail.min(self.rating_kw),
            power_kw: total,
        }
    }
}

/// The rotor must clear the ground: a hub height at or below the rotor's radius puts blade
/// tips below z = 0, where the shear profile `(z / z_hub)^alpha` of the rotor grid is undefined
/// (NaN available power). Field `field` names the hub height.
pub fn require_rotor_clears_ground(
    field: &str,
    rotor_diameter_m: f64,
    hub_height_m: f64,
) -> crate::error::Result<()> {
    if hub_height_m <= 0.5 * rotor_diameter_m {
        return Err(crate::error::Error::invalid(
            field,
            format!(
                "hub height {hub_height_m} m must exceed the rotor radius {} m (blade tips \
                 below ground)",
                0.5 * rotor_diameter_m
            ),
        ));
    }
    Ok(())
}

/// The farm's rating, kW: the declared `rating_kw`, else the turbines' rated power summed.
pub fn farm_rating_kw(spec: &WindSpec, table: &PowerTable) -> f64 {
    spec.rating_kw
        .unwrap_or(spec.n_turbines as f64 * table.rated_kw())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn farm(dt: f64) -> WindFarm {
        let table = PowerTable {
            wind_speed_mps: vec![0.0, 3.0, 12.0, 25.0, 25.1],
            power_kw: vec![0.0, 0.0, 5000.0, 5000.0, 0.0],
            thrust_coefficient: vec![0.0; 5],
        };
        let spec = WindSpec {
            n_turbines: 2,
            turbine_table: PathBuf::new(),
            rotor_diameter_m: 126.0,
            hub_height_m: 90.0,
            filter_tau_s: 12.0,
            layout_x_m: vec![],
            layout_y_m: vec![],
            rating_kw: None,
            distribution: Distribution::Proportional,
            wake: Default::default(),
        };
        WindFarm::new(&spec, table, dt, 7.5)
    }

    #[test]
    fn increases_are_filtered_and_curtailment_is_immediate() {
        let mut f = farm(1.0);
        assert_eq!(f.power_kw(), 5000.0); // 2 x 2500 at 7.5 m/s
        let s = f.step(12.0, &[1.0, 1.0], 1.0, 1e9);
        let alpha = 1.0 - (-1.0f64 / 12.0).exp();
        assert!((s.power_kw - (5000.0 + alpha * 5000.0)).abs() < 1e-9);
        assert_eq!(s.available_kw, 10_000.0);
        let s = f.step(12.0, &[1.0, 1.0], 1.0, 3000.0);
        assert!((s.power_kw - 3000.0).abs() < 1e-9);
    }
}
