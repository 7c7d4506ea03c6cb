//! A turbine's power (and thrust) table, read from CSV and interpolated linearly as FLORIS and
//! Hercules do.

use crate::data::CsvTable;
use crate::error::{Error, ErrorKind, Result};
use crate::interp::interp_table;
use std::path::Path;

/// Power and thrust coefficient against wind speed.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerTable {
    /// Wind speeds, m/s, strictly increasing.
    pub wind_speed_mps: Vec<f64>,
    /// Electrical power, kW.
    pub power_kw: Vec<f64>,
    /// Thrust coefficient (zeros when the file has none).
    pub thrust_coefficient: Vec<f64>,
}

impl PowerTable {
    /// Reads `wind_speed_mps, power_kw[, thrust_coefficient]`.
    pub fn read(path: &Path) -> Result<Self> {
        let t = CsvTable::read(path, 0)?;
        let ws = t.numbers(t.column("wind_speed_mps")?)?;
        let p = t.numbers(t.column("power_kw")?)?;
        let ct = match t.column("thrust_coefficient") {
            Ok(c) => t.numbers(c)?,
            Err(_) => vec![0.0; ws.len()],
        };
        let lines = t.lines();
        for i in 0..ws.len() {
            let at = |e: Error| e.in_file(path).at_line(lines[i]);
            if i > 0 && ws[i] <= ws[i - 1] {
                return Err(at(Error::new(
                    ErrorKind::TimeNotIncreasing,
                    "wind speeds must increase",
                )
                .with_field("wind_speed_mps")));
            }
            // The declared ranges of a power table's columns (`crate::limits::COLUMNS`).
            for (field, quantity, v) in [
                ("wind_speed_mps", "turbine_wind_speed_mps", ws[i]),
                ("power_kw", "turbine_power_kw", p[i]),
                ("thrust_coefficient", "thrust_coefficient", ct[i]),
            ] {
                crate::limits::column(quantity)
                    .check(field, v)
                    .map_err(at)?;
            }
        }
        if ws.len() < 2 {
            return Err(
                Error::new(ErrorKind::Empty, "a power table needs at least two rows").in_file(path),
            );
        }
        if p.iter().all(|&x| x == 0.0) {
            return Err(
                Error::new(ErrorKind::InvalidValue, "power is zero at every speed")
                    .in_file(path)
                    .with_field("power_kw"),
            );
        }
        Ok(PowerTable {
            wind_speed_mps: ws,
            power_kw: p,
            thrust_coefficient: ct,
        })
    }

    /// Power at `speed_mps`, kW (0 outside the table, as Hercules' `np.interp(..., 0, 0)`).
    pub fn power_kw(&self, speed_mps: f64) -> f64 {
        interp_table(&self.wind_speed_mps, &self.power_kw, speed_mps, 0.0, 0.0)
    }

    /// [`PowerTable::power_kw`], the search started from `hint` (see
    /// [`crate::interp::interp_table_from`]): the same value.
    pub fn power_kw_from(&self, speed_mps: f64, hint: &mut usize) -> f64 {
        crate::interp::interp_table_from(
            &self.wind_speed_mps,
            &self.power_kw,
            speed_mps,
            (0.0, 0.0),
            hint,
        )
    }

    /// Thrust coefficient at `speed_mps` (end values outside the table).
    pub fn thrust_coefficient(&self, speed_mps: f64) -> f64 {
        let n = self.thrust_coefficient.len();
        interp_table(
            &self.wind_speed_mps,
            &self.thrust_coefficient,
            speed_mps,
            self.thrust_coefficient[0],
            self.thrust_coefficient[n - 1],
        )
    }

    /// Rated (maximum) power, kW.
    pub fn rated_kw(&self) -> f64 {
        self.power_kw.iter().cloned().fold(0.0, f64::max)
    }
}
