//! The rule-based baseline: the hybrid supervisory rules of NREL hycon's
//! `HybridSupervisoryControllerBaseline` (written from its behaviour, docs/src/models-rules.md).
//!
//! Per period, with `P_w`, `P_s` the first-order filtered measured powers (weight `filter_alpha`
//! on the new sample), `C` the battery charge rate and `ref` the demand:
//! 1. battery reference = `ref - (P_w + P_s)`;
//! 2. `K = ((P_w + P_s) - (ref + C)) / 2` when `P_w + P_s < ref + C`, the battery is not
//!    discharging and SOC <= threshold; `K = ((P_w + P_s) - ref) / 2` otherwise; `K` doubles
//!    when only one of wind and solar exists;
//! 3. when `P_w + P_s > ref + C`, or `P_w + P_s > ref` with SOC above the threshold, both
//!    generator references become `measured - K` (curtail);
//! 4. otherwise a generator whose previous reference exceeds its previous filtered power by more
//!    than `saturation_fraction` of that reference is saturated and keeps its reference; the
//!    others get `measured - K`.
//!
//! With `allow_grid_charging` the battery's charge reference is sent uncapped, as hycon 0.6 does
//! (the plant's limits still apply); without it, the five-way split caps a charge at the wind and
//! solar set points. Two documented departures, neither changing hycon's logic: references are clipped to the
//! component ratings before they are sent (the plant saturates them anyway, and the workbench
//! holds every supervisor to in-bounds set points), while the unclipped values are kept as the
//! rule's state, so the saturation test of step 4 sees exactly what hycon's sees; and the filter
//! may start from the first measurement instead of hycon's zero (`filter_init`).
//!
//! Active-constraint bits in the diagnostics: 1 = curtail branch (step 3), 2 = wind saturated,
//! 4 = solar saturated, 8 = SOC above threshold.
//!
//! **`variant = "generic"`**: hycon 0.8's `HybridSupervisoryControllerGeneric` over a
//! `WindFarmPowerTrackingController`, a `SolarPassthroughController` and a
//! `BatteryPassthroughController` (written from its source's behaviour), per period on the raw
//! measurements (no filter, no state):
//! 1. the battery's available charging power `A` is its charge rate, or 0 when the SOC is within
//!    0.01 of its maximum (numpy's `isclose` with `atol = 0.01`, so also `1e-5 × soc_max`);
//! 2. the reference is `R = min(interconnect limit, demand)`, each absent = unlimited;
//! 3. components are brought in along the reverse of the curtailment order (default: wind,
//!    solar, battery), with `E` the measured export of those already brought in: a generator's
//!    reference is `R + A − E`; the battery's is `R − E`, and without grid charging at least
//!    minus the measured local generation (wind + solar, plus the battery's own power once it
//!    has been brought in, as hycon adds it);
//! 4. the wind farm's set point is `P_w + g (ref − P_w)` (hycon's per-turbine `P_i + (g/n)(ref −
//!    ΣP)` summed; `g` = `proportional_gain`), solar's and the battery's are their references.
//!
//! Where hwb's plant differs from Hercules': hwb's wind farm takes one farm set point, so the
//! per-turbine split hycon sends (each turbine its own power plus an equal share of the error)
//! is summed into it and hwb's farm spreads it by its own rule; and set points are clipped to
//! the ratings (wind `[0, rating]`, solar `[0, AC rating]`, battery `[−charge rate, discharge
//! rate]`), where hycon passes unbounded references (an unlimited `R` is `+∞`) for the plant to
//! saturate. hycon's optional wind ramp-rate limit (none by default) is not modelled; its
//! `dynamic_interconnect_limit` measurement is the observation's `interconnect_limit_kw` (from
//! `[plant.dynamic_limit]` in a run; hycon 0.8's Hercules interface never fills it). Bits: 16 = the interconnect limit binds (`R` is the limit), 32 = no
//! reference (no demand and no limit), 64 = the battery counts as full (`A = 0`).

mod kind;
mod params;

pub use kind::KIND;
pub use params::{FilterInit, RuleComponent, RuleParams, RuleVariant};

use super::{Decision, Diagnostics, Observation, RunContext, SetPoints, Status, Supervisor};
use crate::error::{Error, Result};
use crate::forecast::Forecast;
use crate::plant::ComponentSetPoints;
use serde::{Deserialize, Serialize};

/// hycon's default curtailment order: the reverse of its component list (wind, solar, battery).
const DEFAULT_CURTAILMENT_ORDER: [RuleComponent; 3] = [
    RuleComponent::Battery,
    RuleComponent::Solar,
    RuleComponent::Wind,
];

/// The rule's state between periods (hycon's attributes).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RuleState {
    /// Filtered wind power, kW.
    pub filtered_wind_kw: f64,
    /// Filtered solar power, kW.
    pub filtered_solar_kw: f64,
    /// Previous (unclipped) wind reference, kW.
    pub wind_reference_kw: f64,
    /// Previous (unclipped) solar reference, kW.
    pub solar_reference_kw: f64,
    /// Whether the filter has been started.
    pub started: bool,
}

/// The rule-based supervisor.
#[derive(Debug, Clone)]
pub struct RuleBased {
    name: String,
    p: RuleParams,
    st: RuleState,
    has_wind: bool,
    has_solar: bool,
    has_battery: bool,
    wind_rating_kw: f64,
    solar_rating_kw: f64,
    charge_rate_kw: f64,
    discharge_rate_kw: f64,
    soc_max: f64,
    allow_grid_charging: bool,
    interconnect_limit_kw: f64,
    /// Whether `reset` has given it a plant (a step before is an error).
    ready: bool,
}

impl RuleBased {
    /// A supervisor called `name` with parameters `p`.
    pub fn new(name: &str, p: RuleParams) -> Self {
        RuleBased {
            name: name.to_string(),
            p,
            st: RuleState::default(),
            has_wind: true,
            has_solar: true,
            has_battery: true,
            wind_rating_kw: f64::INFINITY,
            solar_rating_kw: f64::INFINITY,
            charge_rate_kw: 0.0,
            discharge_rate_kw: 0.0,
            soc_max: 1.0,
            allow_grid_charging: false,
            interconnect_limit_kw: f64::INFINITY,
            ready: false,
        }
    }

    /// The export limit in force: the static one, or lower by the observation's dynamic one
    /// (`+inf` without either).
    fn limit_kw(&self, obs: &Observation) -> f64 {
        self.interconnect_limit_kw
            .min(obs.interconnect_limit_kw.unwrap_or(f64::INFINITY))
    }

    /// One step of hycon 0.8's Generic rules (module docs).
    fn step_generic(&self, obs: &Observation) -> Decision {
        let wind_meas = if self.has_wind { obs.wind_kw } else { 0.0 };
        let solar_meas = if self.has_solar { obs.solar_kw } else { 0.0 };
        let battery_meas = if self.has_battery {
            obs.battery_kw
        } else {
            0.0
        };
        let mut bits = 0;
        // 1. Available charging: the passthrough asked for the full charge rate returns it.
        let full = (obs.soc - self.soc_max).abs() <= 0.01 + 1e-5 * self.soc_max.abs();
        let avail = if self.has_battery && !full {
            self.charge_rate_kw
        } else {
            if self.has_battery {
                bits |= 64;
            }
            0.0
        };
        // 2. The reference: a non-finite (absent) demand is no reference.
        let demand = if obs.demand_kw.is_finite() {
            obs.demand_kw
        } else {
            f64::INFINITY
        };
        // hycon 0.8: min(interconnect limit, dynamic limit, plant reference).
        let limit = self.limit_kw(obs);
        let r = demand.min(limit);
        if limit <= demand && limit.is_finite() {
            bits |= 16;
        }
        if !r.is_finite() {
            bits |= 32;
        }
        let r_storage = r + avail;
        // 3. Bring components in along the reverse of the curtailment order.
        let order = self
            .p
            .curtailment_order
            .as_deref()
            .unwrap_or(&DEFAULT_CURTAILMENT_ORDER);
        let mut local_kw = wind_meas + solar_meas;
        let mut export_kw = 0.0;
        let (mut wind_sp, mut solar_sp, mut battery_sp) = (0.0, 0.0, 0.0);
        for c in order.iter().rev() {
            match c {
                RuleComponent::Wind if self.has_wind => {
                    let reference = r_storage - export_kw;
                    let gain = self.p.proportional_gain.unwrap_or(1.0);
                    wind_sp = wind_meas + gain * (reference - wind_meas);
                    export_kw += wind_meas;
                }
                RuleComponent::Solar if self.has_solar => {
                    solar_sp = r_storage - export_kw;
                    export_kw += solar_meas;
                }
                RuleComponent::Battery if self.has_battery => {
                    battery_sp = if self.allow_grid_charging {
                        r - export_kw
                    } else {
                        let sp = (r - export_kw).max(-local_kw);
                        local_kw += battery_meas;
                        sp
                    };
                    export_kw += battery_meas;
                }
                _ => {}
            }
        }
        // The documented rating clip (an unlimited reference sends the ratings).
        let clip = |v: f64, lo: f64, hi: f64| {
            if v.is_nan() { 0.0 } else { v.clamp(lo, hi) }
        };
        let comps = ComponentSetPoints {
            wind_kw: clip(wind_sp, 0.0, self.wind_rating_kw),
            solar_kw: clip(solar_sp, 0.0, self.solar_rating_kw),
            battery_kw: clip(battery_sp, -self.charge_rate_kw, self.discharge_rate_kw),
        };
        Decision {
            // hycon bounds the battery's charge by the measured local generation (or not at
            // all with grid charging), not by the generators' set points.
            set_points: SetPoints::from_components_uncapped(&comps),
            status: Status::Ok,
            diagnostics: Diagnostics {
                active_constraints: bits,
                ..Diagnostics::default()
            },
        }
    }

    /// The rule's state.
    pub fn state(&self) -> &RuleState {
        &self.st
    }
}

impl Supervisor for RuleBased {
    fn name(&self) -> &str {
        &self.name
    }

    fn lookahead_s(&self) -> Option<f64> {
        // Rules on measurements only.
        Some(0.0)
    }

    fn runs_without_reference(&self) -> bool {
        self.p.variant == RuleVariant::Generic
    }

    fn reset(&mut self, ctx: &RunContext, _forecast: &dyn Forecast) -> Result<()> {
        let p = &ctx.plant;
        self.has_wind = p.wind.is_some();
        self.has_solar = p.solar.is_some();
        self.has_battery = p.battery.is_some();
        if !self.has_wind && !self.has_solar {
            return Err(Error::invalid(
                "rule_based",
                "the rule-based supervisor needs wind or solar (hycon requires one)",
            ));
        }
        self.wind_rating_kw = p.wind_rating_kw();
        self.solar_rating_kw = p.solar_rating_kw();
        self.charge_rate_kw = p.charge_rate_kw();
        self.discharge_rate_kw = p.discharge_rate_kw();
        self.soc_max = p.battery.as_ref().map_or(1.0, |b| b.soc_max);
        self.allow_grid_charging = p.battery.as_ref().is_some_and(|b| b.allow_grid_charging);
        self.interconnect_limit_kw = p.interconnect_limit_kw.unwrap_or(f64::INFINITY);
        self.st = RuleState::default();
        self.ready = true;
        Ok(())
    }

    fn step(&mut self, obs: &Observation, _forecast: &dyn Forecast) -> Result<Decision> {
        if !self.ready {
            return Err(Error::internal(format!(
                "supervisor `{}` stepped before reset",
                self.name
            )));
        }
        if self.p.variant == RuleVariant::Generic {
            return Ok(self.step_generic(obs));
        }
        let a = self.p.filter_alpha;
        let wind_meas = if self.has_wind { obs.wind_kw } else { 0.0 };
        let solar_meas = if self.has_solar { obs.solar_kw } else { 0.0 };
        let (battery_power, soc) = if self.has_battery {
            (obs.battery_kw, obs.soc)
        } else {
            (0.0, 0.0)
        };
        if !self.st.started && self.p.filter_init == FilterInit::FirstMeasurement {
            self.st.filtered_wind_kw = wind_meas;
            self.st.filtered_solar_kw = solar_meas;
        }
        self.st.started = true;
        let prev_wind = self.st.filtered_wind_kw;
        let prev_solar = self.st.filtered_solar_kw;
        let wind = (1.0 - a) * prev_wind + a * wind_meas;
        let solar = (1.0 - a) * prev_solar + a * solar_meas;
        let gen_kw = wind + solar;
        // hycon's Baseline does not know the interconnect limit (hycon 0.7.1 has it only in
        // its MultiRef supervisor); hwb caps the reference at it so the rules respect it.
        let limit = self.limit_kw(obs);
        let r = obs.demand_kw.min(limit);
        let c = self.charge_rate_kw;
        let battery_ref = if self.has_battery { r - gen_kw } else { 0.0 };
        let high_soc = soc > self.p.soc_threshold;

        let mut k = if gen_kw < r + c && battery_power <= 0.0 && !high_soc {
            (gen_kw - (r + c)) / 2.0
        } else {
            (gen_kw - r) / 2.0
        };
        if !(self.has_wind && self.has_solar) {
            k *= 2.0;
        }
        let mut bits = if high_soc { 8 } else { 0 };
        let (mut wind_ref, mut solar_ref);
        if gen_kw > r + c || (gen_kw > r && high_soc) {
            wind_ref = wind - k;
            solar_ref = solar - k;
            bits |= 1;
        } else {
            let f = self.p.saturation_fraction;
            if self.st.solar_reference_kw > prev_solar + f * self.st.solar_reference_kw {
                solar_ref = self.st.solar_reference_kw;
                bits |= 4;
            } else {
                solar_ref = solar - k;
            }
            if self.st.wind_reference_kw > prev_wind + f * self.st.wind_reference_kw {
                wind_ref = self.st.wind_reference_kw;
                bits |= 2;
            } else {
                wind_ref = wind - k;
            }
        }
        if !self.has_wind {
            wind_ref = 0.0;
        }
        if !self.has_solar {
            solar_ref = 0.0;
        }
        self.st.filtered_wind_kw = wind;
        self.st.filtered_solar_kw = solar;
        self.st.wind_reference_kw = wind_ref;
        self.st.solar_reference_kw = solar_ref;

        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let comps = ComponentSetPoints {
            wind_kw: finite(wind_ref).clamp(0.0, self.wind_rating_kw),
            solar_kw: finite(solar_ref).clamp(0.0, self.solar_rating_kw),
            battery_kw: finite(battery_ref).clamp(-self.charge_rate_kw, self.discharge_rate_kw),
        };
        Ok(Decision {
            // With grid charging hycon 0.6 sends the battery reference uncapped (the plant's
            // limits still apply); without it the charge is capped at the generators' set points.
            set_points: if self.allow_grid_charging {
                SetPoints::from_components_uncapped(&comps)
            } else {
                SetPoints::from_components(&comps)
            },
            status: Status::Ok,
            diagnostics: Diagnostics {
                active_constraints: bits,
                ..Diagnostics::default()
            },
        })
    }

    fn state_json(&self) -> Option<serde_json::Value> {
        serde_json::to_value(self.st).ok()
    }

    fn load_state_json(&mut self, state: &serde_json::Value) -> Result<()> {
        self.st = serde_json::from_value(state.clone())
            .map_err(|e| Error::invalid("state", format!("not a rule-based state: {e}")))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArrayType;
    use crate::forecast::Weather;
    use crate::plant::{BatteryInfo, PlantInfo, SolarInfo, WindInfo};

    struct NoForecast;
    impl Forecast for NoForecast {
        fn name(&self) -> &str {
            "none"
        }
        fn weather(&self, _: f64, _: f64) -> Weather {
            Weather::default()
        }
        fn demand_kw(&self, _: f64, _: f64) -> f64 {
            0.0
        }
        fn poi_limit_kw(&self, _: f64, _: f64) -> f64 {
            f64::INFINITY
        }
    }

    fn ctx(wind: bool, solar: bool) -> RunContext {
        RunContext {
            plant: PlantInfo {
                wind: wind.then(|| WindInfo {
                    n_turbines: 10,
                    rating_kw: 50_000.0,
                    turbine_rated_kw: 5000.0,
                    curve_speed_mps: vec![],
                    curve_power_kw: vec![],
                    rotor_diameter_m: 126.0,
                    hub_height_m: 90.0,
                }),
                solar: solar.then(|| SolarInfo {
                    capacity_ac_kw: 100_000.0,
                    capacity_dc_kw: 100_000.0,
                    latitude_deg: 39.7,
                    longitude_deg: -105.2,
                    elevation_m: 1829.0,
                    array_type: ArrayType::SingleAxis,
                    tilt_deg: 0.0,
                    azimuth_deg: 180.0,
                    gcr: 0.4,
                    temp_coefficient_per_c: -0.0037,
                }),
                battery: Some(BatteryInfo {
                    charge_rate_kw: 20_000.0,
                    discharge_rate_kw: 20_000.0,
                    energy_kwh: 80_000.0,
                    soc_min: 0.1,
                    soc_max: 0.9,
                    roundtrip_efficiency: 1.0,
                    ramp_up_kw_per_s: f64::INFINITY,
                    ramp_down_kw_per_s: f64::INFINITY,
                    allow_grid_charging: false,
                }),
                interconnect_limit_kw: None,
                dynamic_limit: false,
            },
            t0_unix_s: 0.0,
            duration_s: 10.0,
            dt_s: 1.0,
            period_s: 1.0,
        }
    }

    fn sup(wind: bool, solar: bool, alpha: f64) -> RuleBased {
        let mut r = RuleBased::new(
            "rule",
            RuleParams {
                filter_alpha: alpha,
                filter_init: FilterInit::FirstMeasurement,
                ..RuleParams::default()
            },
        );
        r.reset(&ctx(wind, solar), &NoForecast).unwrap();
        r
    }

    fn obs(demand: f64, w: f64, s: f64, b: f64, soc: f64) -> Observation {
        Observation {
            demand_kw: demand,
            wind_kw: w,
            solar_kw: s,
            battery_kw: b,
            soc,
            ..Observation::default()
        }
    }

    #[test]
    fn surplus_beyond_charge_rate_curtails_both() {
        // P = 30 + 50 = 80 MW > ref + C = 50 + 20: K = (80 - 50)/2 = 15 MW.
        let mut r = sup(true, true, 1.0);
        let d = r
            .step(&obs(50_000.0, 30_000.0, 50_000.0, 0.0, 0.5), &NoForecast)
            .unwrap();
        let c = d.set_points.components();
        assert_eq!(c.wind_kw, 15_000.0);
        assert_eq!(c.solar_kw, 35_000.0);
        assert_eq!(c.battery_kw, -20_000.0); // ref - P = -30 MW, clipped at the charge rate
        assert_eq!(d.diagnostics.active_constraints & 1, 1);
    }

    #[test]
    fn moderate_surplus_charges_and_asks_for_more() {
        // P = 60 MW, ref 50, C 20: P < ref + C, not discharging, SOC low:
        // K = (60 - 70)/2 = -5 MW, both generators asked for 5 MW more; battery ref = -10 MW.
        let mut r = sup(true, true, 1.0);
        let d = r
            .step(&obs(50_000.0, 20_000.0, 40_000.0, 0.0, 0.5), &NoForecast)
            .unwrap();
        let c = d.set_points.components();
        assert_eq!(
            (c.wind_kw, c.solar_kw, c.battery_kw),
            (25_000.0, 45_000.0, -10_000.0)
        );
    }

    #[test]
    fn high_soc_curtails_to_the_demand() {
        // SOC 0.95 > 0.89 and P = 60 > ref = 50: curtail branch with K = (60 - 50)/2 = 5 MW.
        let mut r = sup(true, true, 1.0);
        let d = r
            .step(&obs(50_000.0, 20_000.0, 40_000.0, 0.0, 0.95), &NoForecast)
            .unwrap();
        let c = d.set_points.components();
        assert_eq!((c.wind_kw, c.solar_kw), (15_000.0, 35_000.0));
        assert_eq!(d.diagnostics.active_constraints, 1 | 8);
    }

    #[test]
    fn saturated_generator_keeps_its_reference() {
        // Deficit while discharging: P = 10 + 70 = 80 < ref 82, K = (80 - 82)/2 = -1 MW.
        let mut r = sup(true, true, 1.0);
        let d1 = r
            .step(
                &obs(82_000.0, 10_000.0, 70_000.0, 5_000.0, 0.5),
                &NoForecast,
            )
            .unwrap();
        let c1 = d1.set_points.components();
        assert_eq!((c1.wind_kw, c1.solar_kw), (11_000.0, 71_000.0));
        // hycon compares the previous reference with the previous filtered power:
        // wind 11 > 10 + 0.05*11 is saturated and keeps 11 MW; solar 71 <= 70 + 0.05*71 is not,
        // and gets measured - K with K = (10 + 71 - 82)/2 = -0.5 MW.
        let d2 = r
            .step(
                &obs(82_000.0, 10_000.0, 71_000.0, 5_000.0, 0.5),
                &NoForecast,
            )
            .unwrap();
        let c = d2.set_points.components();
        assert_eq!(c.wind_kw, 11_000.0, "saturated wind keeps its reference");
        assert_eq!(c.solar_kw, 71_500.0);
        assert_eq!(d2.diagnostics.active_constraints, 2);
        assert_eq!(c.battery_kw, 1_000.0);
    }

    #[test]
    fn single_generator_doubles_the_gain() {
        // Solar only: P = 60, ref 50, C 20, so K = 2 * (60 - 70)/2 = -10 MW.
        let mut r = sup(false, true, 1.0);
        let d = r
            .step(&obs(50_000.0, 0.0, 60_000.0, 0.0, 0.5), &NoForecast)
            .unwrap();
        let c = d.set_points.components();
        assert_eq!((c.wind_kw, c.solar_kw), (0.0, 70_000.0));
    }

    #[test]
    fn filter_weights_the_new_sample() {
        let mut r = sup(true, true, 0.1);
        r.step(&obs(50_000.0, 10_000.0, 10_000.0, 0.0, 0.5), &NoForecast)
            .unwrap();
        r.step(&obs(50_000.0, 20_000.0, 10_000.0, 0.0, 0.5), &NoForecast)
            .unwrap();
        assert!((r.state().filtered_wind_kw - 11_000.0).abs() < 1e-9);
        // hycon's own start: from zero.
        let mut z = RuleBased::new("z", RuleParams::default());
        z.reset(&ctx(true, true), &NoForecast).unwrap();
        z.step(&obs(50_000.0, 10_000.0, 10_000.0, 0.0, 0.5), &NoForecast)
            .unwrap();
        assert!((z.state().filtered_wind_kw - 1_000.0).abs() < 1e-9);
    }
}
