//! A window of a run's inputs on the simulation grid — weather and demand — as plain data. The
//! scenario's input stream fills it; the plant (which derives its own weather-only series from
//! it, `crate::plant::exogenous`), the forecasts and the runner read it. It depends on nothing
//! but `num`, so none of them depends on another through it.

/// Weather at one instant (what the inputs hold per step, what a supervisor measures and a
/// forecast predicts, what a trace row records).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Weather {
    /// Free-stream wind speed, m/s.
    pub wind_speed_mps: f64,
    /// Wind direction, deg.
    pub wind_dir_deg: f64,
    /// Global horizontal irradiance, W/m2.
    pub ghi_w_m2: f64,
    /// Direct normal irradiance, W/m2.
    pub dni_w_m2: f64,
    /// Diffuse horizontal irradiance, W/m2.
    pub dhi_w_m2: f64,
    /// Air temperature, deg C.
    pub air_temp_c: f64,
}

/// Inputs on a window of the simulation grid `t_k = t0 + k*dt`, `k = 0..n`: the steps
/// `k0 .. k0 + len()` (all of them unless the run streams its inputs, see `crate::scenario::InputStream`).
/// Vectors are indexed by position in the window, `k - k0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Inputs {
    /// Number of plant steps of the whole run.
    pub n: usize,
    /// Plant step, s.
    pub dt_s: f64,
    /// Start, Unix s.
    pub t0_unix_s: f64,
    /// Run step of the window's first element.
    pub k0: usize,
    /// Free-stream hub-height wind speed, m/s.
    pub wind_speed_mps: Vec<f64>,
    /// Wind direction (from), deg.
    pub wind_dir_deg: Vec<f64>,
    /// Global horizontal irradiance, W/m2.
    pub ghi_w_m2: Vec<f64>,
    /// Direct normal irradiance, W/m2.
    pub dni_w_m2: Vec<f64>,
    /// Diffuse horizontal irradiance, W/m2.
    pub dhi_w_m2: Vec<f64>,
    /// Air temperature, deg C.
    pub air_temp_c: Vec<f64>,
    /// Wind speed at the PV array (cell temperature), m/s.
    pub array_wind_mps: Vec<f64>,
    /// Air pressure, mbar, when the weather source has it (empty otherwise).
    pub pressure_mbar: Vec<f64>,
    /// Power demand, kW.
    pub demand_kw: Vec<f64>,
    /// The export limit in force at the point of interconnection, kW: the lower of the static
    /// and the dynamic limit, when the scenario has a dynamic one (empty otherwise).
    pub poi_limit_kw: Vec<f64>,
    /// Forecast reads that fell outside the window (a look-ahead shorter than the reads).
    pub misses: Misses,
}

/// A count of reads outside an input window; shared reads (`&Inputs`) may count, so it is
/// atomic. Not part of the inputs' equality.
#[derive(Debug, Default)]
pub struct Misses(std::sync::atomic::AtomicU64);

impl Misses {
    fn add(&self) {
        self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }

    /// The count so far, reset to zero.
    pub fn take(&self) -> u64 {
        self.0.swap(0, std::sync::atomic::Ordering::Relaxed)
    }
}

impl Clone for Misses {
    fn clone(&self) -> Self {
        Misses(std::sync::atomic::AtomicU64::new(
            self.0.load(std::sync::atomic::Ordering::Relaxed),
        ))
    }
}

impl PartialEq for Misses {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Inputs {
    /// An empty window at the start of a run of `n` steps.
    pub fn empty(n: usize, dt_s: f64, t0_unix_s: f64) -> Self {
        Inputs {
            n,
            dt_s,
            t0_unix_s,
            k0: 0,
            wind_speed_mps: Vec::new(),
            wind_dir_deg: Vec::new(),
            ghi_w_m2: Vec::new(),
            dni_w_m2: Vec::new(),
            dhi_w_m2: Vec::new(),
            air_temp_c: Vec::new(),
            array_wind_mps: Vec::new(),
            pressure_mbar: Vec::new(),
            demand_kw: Vec::new(),
            poi_limit_kw: Vec::new(),
            misses: Misses::default(),
        }
    }

    /// The weather at window position `i` (run step `k0 + i`).
    #[inline]
    pub fn weather(&self, i: usize) -> Weather {
        Weather {
            wind_speed_mps: self.wind_speed_mps[i],
            wind_dir_deg: self.wind_dir_deg[i],
            ghi_w_m2: self.ghi_w_m2[i],
            dni_w_m2: self.dni_w_m2[i],
            dhi_w_m2: self.dhi_w_m2[i],
            air_temp_c: self.air_temp_c[i],
        }
    }

    /// The dynamic export limit in force at window position `i`, kW (`+inf` without one).
    #[inline]
    pub fn poi_limit(&self, i: usize) -> f64 {
        self.poi_limit_kw.get(i).copied().unwrap_or(f64::INFINITY)
    }

    /// The lowest dynamic export limit in force at any step of `[from_s, to_s)` s after start
    /// (at least the step holding `from_s`), kW; `+inf` without a dynamic limit. A planner's
    /// period must respect the tightest limit inside it, not the one at a sample instant. A
    /// step outside the window is counted in `misses` and clamped to it.
    pub fn poi_limit_min(&self, from_s: f64, to_s: f64) -> f64 {
        if self.poi_limit_kw.is_empty() || self.n == 0 {
            return f64::INFINITY;
        }
        let last = self.n - 1;
        let a = crate::num::floor_index((from_s / self.dt_s).max(0.0), last);
        let b = crate::num::floor_index((to_s / self.dt_s).ceil().max(0.0), self.n).max(a + 1);
        if a < self.k0 || b > self.end() {
            self.misses.add();
        }
        let held = self.poi_limit_kw.len() - 1;
        let (lo, hi) = (
            a.saturating_sub(self.k0).min(held),
            b.saturating_sub(self.k0).clamp(1, held + 1),
        );
        self.poi_limit_kw[lo..hi.max(lo + 1)]
            .iter()
            .fold(f64::INFINITY, |m, &v| m.min(v))
    }

    /// Time of run step `k`, s after start.
    pub fn t_s(&self, k: usize) -> f64 {
        k as f64 * self.dt_s
    }

    /// Steps held.
    pub fn len(&self) -> usize {
        self.demand_kw.len()
    }

    /// Whether no step is held.
    pub fn is_empty(&self) -> bool {
        self.demand_kw.is_empty()
    }

    /// One past the last run step held.
    pub fn end(&self) -> usize {
        self.k0 + self.len()
    }

    /// Position of run step `k` in the window.
    #[inline]
    pub fn at(&self, k: usize) -> usize {
        debug_assert!(
            k >= self.k0 && k < self.end(),
            "step {k} outside the window"
        );
        k - self.k0
    }

    /// Linear interpolation of the window series `v` at `at_s` s after start, clamped to the
    /// run (the same value whatever window holds the two steps around `at_s`; a read outside
    /// the window is clamped to it and counted in `misses`).
    pub fn sample(&self, v: &[f64], at_s: f64) -> f64 {
        if v.is_empty() || self.n == 0 {
            return 0.0;
        }
        let x = (at_s / self.dt_s).clamp(0.0, (self.n - 1) as f64);
        let i = crate::num::floor_index(x, self.n - 1);
        let j = (i + 1).min(self.n - 1);
        if i < self.k0 || j >= self.k0 + v.len() {
            self.misses.add();
        }
        let last = v.len() - 1;
        let (li, lj) = (
            i.saturating_sub(self.k0).min(last),
            j.saturating_sub(self.k0).min(last),
        );
        v[li] + (v[lj] - v[li]) * (x - i as f64)
    }

    /// Drops the steps before run step `k` (keeps at least the last step held).
    pub fn drop_before(&mut self, k: usize) {
        let d = k.saturating_sub(self.k0).min(self.len().saturating_sub(1));
        if d == 0 {
            return;
        }
        for v in [
            &mut self.wind_speed_mps,
            &mut self.wind_dir_deg,
            &mut self.ghi_w_m2,
            &mut self.dni_w_m2,
            &mut self.dhi_w_m2,
            &mut self.air_temp_c,
            &mut self.array_wind_mps,
            &mut self.demand_kw,
        ] {
            v.drain(..d);
        }
        for v in [&mut self.pressure_mbar, &mut self.poi_limit_kw] {
            if !v.is_empty() {
                v.drain(..d);
            }
        }
        self.k0 += d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A window of steps 10..20 of a 40-step run at 2 s, limit `k * 100` kW at step `k`.
    fn window() -> Inputs {
        let mut x = Inputs::empty(40, 2.0, 0.0);
        x.k0 = 10;
        x.demand_kw = vec![0.0; 10];
        x.poi_limit_kw = (10..20).map(|k| f64::from(k) * 100.0).collect();
        x
    }

    #[test]
    fn the_tightest_limit_of_a_period_is_its_lowest_step() {
        let x = window();
        // [24, 30) s: steps 12, 13, 14 (t = 24, 26, 28).
        assert_eq!(x.poi_limit_min(24.0, 30.0), 1200.0);
        // A period shorter than a step still reads the step holding its start.
        assert_eq!(x.poi_limit_min(27.0, 27.5), 1300.0);
        assert_eq!(x.misses.take(), 0);
        // Reads before the window are clamped to it and counted.
        assert_eq!(x.poi_limit_min(0.0, 4.0), 1000.0);
        assert_eq!(x.misses.take(), 1);
        // Without a dynamic limit: none.
        let mut y = window();
        y.poi_limit_kw.clear();
        assert_eq!(y.poi_limit_min(24.0, 30.0), f64::INFINITY);
        assert_eq!(y.poi_limit(3), f64::INFINITY);
    }
}
