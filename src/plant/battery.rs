//! Battery with the semantics of Hercules 2.2 `BatterySimple`.
//!
//! **Sign convention (the one place it is written):** battery power is positive when the
//! battery *discharges* into the plant bus and negative when it charges, so that
//! `plant = wind + solar + battery`. Hercules' component model uses the opposite sign inside
//! (positive = charging); only the validation test against its reference run converts.
//!
//! Semantics reproduced from Hercules (see docs/src/models-plant.md):
//! - charge and discharge efficiencies are both `sqrt(roundtrip_efficiency)`;
//! - the internal energy capacity is `energy_kwh / eta_discharge` (so a full discharge at the
//!   rated power lasts `energy_kwh / discharge_rate`), SOC = stored / internal capacity, and the
//!   SOC limits apply to the internal capacity;
//! - stored energy integrates `eta_c * P_charge` while charging and `P_charge / eta_d` while
//!   discharging, minus `E / tau` of self-discharge, by explicit Euler;
//! - the applied power is the request clipped to the tightest of: the energy headroom reachable
//!   in one step, the charge/discharge rate, and (unless grid charging is allowed) the locally
//!   generated power, each widened to include 0 as in Hercules; then the ramp limits around
//!   the last applied power; `reject = request - applied`.

use crate::config::BatterySpec;

/// One step's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryStep {
    /// Applied power, kW (+ discharging).
    pub power_kw: f64,
    /// Request minus applied, kW (same sign convention).
    pub reject_kw: f64,
    /// State of charge after the step, 0..1.
    pub soc: f64,
}

/// The battery's parameters (validated by the scenario loader).
#[derive(Debug, Clone, PartialEq)]
pub struct BatteryParams {
    /// Deliverable energy, kWh.
    pub energy_kwh: f64,
    /// Maximum charging power, kW.
    pub charge_rate_kw: f64,
    /// Maximum discharging power, kW.
    pub discharge_rate_kw: f64,
    /// SOC limits, 0..1.
    pub soc_min: f64,
    /// Maximum SOC.
    pub soc_max: f64,
    /// Initial SOC.
    pub soc_initial: f64,
    /// Round-trip efficiency.
    pub roundtrip_efficiency: f64,
    /// Ramp limit on increasing output, kW/s.
    pub ramp_up_kw_per_s: f64,
    /// Ramp limit on decreasing output, kW/s.
    pub ramp_down_kw_per_s: f64,
    /// Self-discharge time constant, s (infinite = none).
    pub self_discharge_tau_s: f64,
    /// Whether charging may exceed local generation.
    pub allow_grid_charging: bool,
}

impl From<&BatterySpec> for BatteryParams {
    fn from(b: &BatterySpec) -> Self {
        BatteryParams {
            energy_kwh: b.energy_kwh,
            charge_rate_kw: b.charge_rate_kw,
            discharge_rate_kw: b.discharge_rate_kw,
            soc_min: b.soc_min,
            soc_max: b.soc_max,
            soc_initial: b.soc_initial,
            roundtrip_efficiency: b.roundtrip_efficiency,
            ramp_up_kw_per_s: b.ramp_up_kw_per_s.unwrap_or(f64::INFINITY),
            ramp_down_kw_per_s: b.ramp_down_kw_per_s.unwrap_or(f64::INFINITY),
            self_discharge_tau_s: b.self_discharge_tau_s.unwrap_or(f64::INFINITY),
            allow_grid_charging: b.allow_grid_charging,
        }
    }
}

/// Battery state.
#[derive(Debug, Clone)]
pub struct Battery {
    p: BatteryParams,
    eta_c: f64,
    eta_d: f64,
    internal_kwh: f64,
    e_min_kwh: f64,
    e_max_kwh: f64,
    /// Stored energy, kWh.
    energy_kwh: f64,
    /// Last applied power, kW (+ discharging).
    power_kw: f64,
}

impl Battery {
    /// A battery at its initial SOC, idle.
    pub fn new(p: BatteryParams) -> Self {
        let eta = p.roundtrip_efficiency.sqrt();
        let internal = p.energy_kwh / eta;
        Battery {
            eta_c: eta,
            eta_d: eta,
            internal_kwh: internal,
            e_min_kwh: p.soc_min * internal,
            e_max_kwh: p.soc_max * internal,
            energy_kwh: p.soc_initial * internal,
            power_kw: 0.0,
            p,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &BatteryParams {
        &self.p
    }

    /// State of charge, 0..1.
    pub fn soc(&self) -> f64 {
        self.energy_kwh / self.internal_kwh
    }

    /// Stored energy, kWh (of the internal capacity).
    pub fn stored_kwh(&self) -> f64 {
        self.energy_kwh
    }

    /// Last applied power, kW (+ discharging).
    pub fn power_kw(&self) -> f64 {
        self.power_kw
    }

    /// Charge-side power (positive = charging) -> rate of change of stored energy, kW.
    fn stored_rate(&self, p_charge: f64) -> f64 {
        if p_charge >= 0.0 {
            self.eta_c * p_charge
        } else {
            p_charge / self.eta_d
        }
    }

    /// Inverse of [`Self::stored_rate`]: the charge-side power giving a stored-energy rate.
    fn charge_for_rate(&self, rate: f64) -> f64 {
        if rate >= 0.0 {
            rate / self.eta_c
        } else {
            rate * self.eta_d
        }
    }

    /// Applies `request_kw` (+ discharge) for `dt_s`, with `local_generation_kw` available for
    /// charging. Returns the applied power, the rejected part and the new SOC.
    pub fn step(&mut self, request_kw: f64, local_generation_kw: f64, dt_s: f64) -> BatteryStep {
        // Work in Hercules' charge-positive sign inside the limits, so each bound reads as theirs.
        let req = -request_kw;
        let prev = -self.power_kw;
        let dt_h = dt_s / 3600.0;
        let hi_energy = self.charge_for_rate((self.e_max_kwh - self.energy_kwh) / dt_h);
        let lo_energy = self.charge_for_rate((self.e_min_kwh - self.energy_kwh) / dt_h);
        let hi_avail = if self.p.allow_grid_charging {
            f64::INFINITY
        } else {
            local_generation_kw
        };
        // Hercules' bounds, each widened to include 0 (idle is always allowed).
        let hi = hi_energy.min(self.p.charge_rate_kw).min(hi_avail).max(0.0);
        let lo = lo_energy.max(-self.p.discharge_rate_kw).min(0.0);
        // Ramp limits (unused in Hercules, whose are infinite) form a window around the last
        // power that is *not* widened to 0, or crossing zero would escape them. Charging
        // faster is "output down", discharging faster "output up". Where the ramp window and
        // the energy/rate window do not meet, energy and rate win: they protect the cells.
        let ramp_lo = prev - self.p.ramp_up_kw_per_s * dt_s;
        let ramp_hi = prev + self.p.ramp_down_kw_per_s * dt_s;
        let (lo, hi) = if ramp_lo > hi {
            (hi, hi)
        } else if ramp_hi < lo {
            (lo, lo)
        } else {
            (lo.max(ramp_lo), hi.min(ramp_hi))
        };
        let applied = if req.is_nan() { 0.0 } else { req.clamp(lo, hi) };
        let rate =
            self.stored_rate(applied) - self.energy_kwh / (self.p.self_discharge_tau_s / 3600.0);
        self.energy_kwh += rate * dt_h;
        self.power_kw = -applied;
        BatteryStep {
            power_kw: -applied,
            reject_kw: request_kw - (-applied),
            soc: self.soc(),
        }
    }

    /// The battery's own one-step power limits at the current state, kW (+ discharge):
    /// `(max charge as a negative number, max discharge)`, ignoring local generation.
    pub fn power_window_kw(&self, dt_s: f64) -> (f64, f64) {
        let dt_h = dt_s / 3600.0;
        let hi_charge = self
            .charge_for_rate((self.e_max_kwh - self.energy_kwh) / dt_h)
            .min(self.p.charge_rate_kw)
            .max(0.0);
        let hi_discharge = (-self.charge_for_rate((self.e_min_kwh - self.energy_kwh) / dt_h))
            .min(self.p.discharge_rate_kw)
            .max(0.0);
        (-hi_charge, hi_discharge)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BatteryParams {
        BatteryParams {
            energy_kwh: 100.0,
            charge_rate_kw: 50.0,
            discharge_rate_kw: 40.0,
            soc_min: 0.1,
            soc_max: 0.9,
            soc_initial: 0.5,
            roundtrip_efficiency: 0.81,
            ramp_up_kw_per_s: f64::INFINITY,
            ramp_down_kw_per_s: f64::INFINITY,
            self_discharge_tau_s: f64::INFINITY,
            allow_grid_charging: false,
        }
    }

    #[test]
    fn hand_computed_efficiency_sequence() {
        // eta = 0.9 each way; internal capacity 100/0.9 = 111.11 kWh; start 55.556 kWh.
        let mut b = Battery::new(params());
        let e0 = 0.5 * 100.0 / 0.9;
        // Charge 36 kW for 1 h: stores 0.9*36 = 32.4 kWh.
        let s = b.step(-36.0, 1000.0, 3600.0);
        assert_eq!((s.power_kw, s.reject_kw), (-36.0, 0.0));
        assert!((b.stored_kwh() - (e0 + 32.4)).abs() < 1e-9);
        // Discharge 18 kW for 1 h: removes 18/0.9 = 20 kWh.
        let s = b.step(18.0, 0.0, 3600.0);
        assert_eq!(s.power_kw, 18.0);
        assert!((b.stored_kwh() - (e0 + 12.4)).abs() < 1e-9);
        assert!((s.soc - (e0 + 12.4) / (100.0 / 0.9)).abs() < 1e-12);
    }

    #[test]
    fn rate_energy_and_local_generation_limits() {
        let mut b = Battery::new(params());
        // Discharge rate 40 kW.
        let s = b.step(100.0, 0.0, 1.0);
        assert_eq!((s.power_kw, s.reject_kw), (40.0, 60.0));
        // Charging capped by local generation (no grid charging).
        let s = b.step(-45.0, 30.0, 1.0);
        assert_eq!((s.power_kw, s.reject_kw), (-30.0, -15.0));
        // Energy headroom: from 0.5 to 0.9 of 111.1 kWh at 0.9 efficiency in one hour:
        // (0.4*111.11)/0.9 = 49.38 kW < 50 kW rate.
        let mut b = Battery::new(params());
        let s = b.step(-50.0, 1e9, 3600.0);
        let expect = 0.4 * (100.0 / 0.9) / 0.9;
        assert!((s.power_kw + expect).abs() < 1e-9, "{}", s.power_kw);
        assert!((s.soc - 0.9).abs() < 1e-12);
        // Full: nothing more goes in, and the request is rejected whole.
        let s = b.step(-10.0, 1e9, 1.0);
        assert!(s.power_kw.abs() < 1e-9 && (s.reject_kw + 10.0).abs() < 1e-9);
    }

    #[test]
    fn ramp_limits_apply_both_ways() {
        let mut p = params();
        p.ramp_up_kw_per_s = 5.0;
        p.ramp_down_kw_per_s = 2.0;
        let mut b = Battery::new(p);
        assert_eq!(b.step(30.0, 0.0, 1.0).power_kw, 5.0);
        assert_eq!(b.step(30.0, 0.0, 2.0).power_kw, 15.0);
        assert_eq!(b.step(-30.0, 1e9, 1.0).power_kw, 13.0);
    }

    #[test]
    fn self_discharge_decays() {
        let mut p = params();
        p.self_discharge_tau_s = 100.0;
        let mut b = Battery::new(p);
        let e0 = b.stored_kwh();
        b.step(0.0, 0.0, 1.0);
        assert!((b.stored_kwh() - e0 * (1.0 - 0.01)).abs() < 1e-12);
    }
}
