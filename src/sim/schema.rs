//! The trace schema: one list of typed column definitions (name, unit, kind) and, from the same
//! list, the function that hands out a row's cells. The CSV writer, the Parquet writer, the
//! in-memory columns and the Python package all read it (`hwb.trace_schema()`), so a column is
//! added, renamed or retyped in one place.

use super::Row;
use serde::Serialize;

/// A number as a CSV field, empty when not finite (the +inf demand of a run without a
/// reference: no demand, no tracking error).
struct Finite(f64);

impl std::fmt::Display for Finite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_finite() {
            write!(f, "{}", self.0)
        } else {
            Ok(())
        }
    }
}

/// Free text as one CSV field: quoted (RFC 4180) when it holds a comma, quote or line break, so
/// a reason such as `deficit, battery empty` stays one column.
pub(super) struct CsvText<'a>(pub(super) &'a str);

impl std::fmt::Display for CsvText<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.contains([',', '"', '\n', '\r']) {
            write!(f, "\"{}\"", self.0.replace('"', "\"\""))
        } else {
            f.write_str(self.0)
        }
    }
}

/// One cell of a trace row, as the CSV writes it and the columnar view holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    /// A number, written as is.
    Num(f64),
    /// A number that may be absent: empty when not finite (the +inf demand of a run without a
    /// reference, no limit).
    Finite(f64),
    /// No value (a supervisor that did not decide at the step, no plan).
    Blank,
    /// A count or flag.
    Int(u64),
    /// A label or free text.
    Text(&'static str),
}

impl std::fmt::Display for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Cell::Num(v) => write!(f, "{v}"),
            Cell::Finite(v) => write!(f, "{}", Finite(v)),
            Cell::Blank => Ok(()),
            Cell::Int(v) => write!(f, "{v}"),
            Cell::Text(t) => write!(f, "{}", CsvText(t)),
        }
    }
}

impl Cell {
    /// As a number: NaN when absent; `None` for text.
    pub fn number(&self) -> Option<f64> {
        match *self {
            Cell::Num(v) => Some(v),
            Cell::Finite(v) => Some(if v.is_finite() { v } else { f64::NAN }),
            Cell::Blank => Some(f64::NAN),
            // Counts stay far below 2^53.
            Cell::Int(v) => Some(v as f64),
            Cell::Text(_) => None,
        }
    }
}

impl Cell {
    /// Appends the cell as the CSV writes it (the bytes of its `Display`, without `core::fmt`).
    pub fn push_csv(&self, out: &mut Vec<u8>) {
        use super::csvfmt::{push_f64, push_u64};
        match *self {
            Cell::Num(v) => push_f64(out, v),
            Cell::Finite(v) if v.is_finite() => push_f64(out, v),
            Cell::Finite(_) | Cell::Blank => {}
            Cell::Int(v) => push_u64(out, v),
            Cell::Text(t) => {
                if t.contains([',', '"', '\n', '\r']) {
                    out.extend_from_slice(CsvText(t).to_string().as_bytes());
                } else {
                    out.extend_from_slice(t.as_bytes());
                }
            }
        }
    }
}

/// How a trace column is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// A number always present.
    Num,
    /// A number that may be absent (an empty CSV cell, a Parquet null).
    OptNum,
    /// A count or flag.
    Int,
    /// A label or free text (an empty CSV cell, a Parquet null when empty).
    Text,
}

impl Kind {
    /// Whether a cell of this kind may be absent.
    pub const fn nullable(self) -> bool {
        matches!(self, Kind::OptNum | Kind::Text)
    }
}

/// One fixed column of the trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ColumnDef {
    /// The CSV header's name and the Parquet field's.
    pub name: &'static str,
    /// Unit (`-` for none).
    pub unit: &'static str,
    /// How it is stored.
    pub kind: Kind,
    /// Whether a row may have no value.
    pub nullable: bool,
}

/// Whether `cell` is a value a column of `kind` holds.
pub fn fits(kind: Kind, cell: &Cell) -> bool {
    matches!(
        (kind, cell),
        (Kind::Num, Cell::Num(_))
            | (Kind::OptNum, Cell::Num(_) | Cell::Finite(_) | Cell::Blank)
            | (Kind::Int, Cell::Int(_))
            | (Kind::Text, Cell::Text(_))
    )
}

/// Declares the columns once: each `name unit kind => cell` line is a [`ColumnDef`] of
/// [`TRACE`] and, in the same order, a call of [`for_each_cell`]'s callback. The prelude's
/// bindings (written here, so the cell expressions can use them) are the row's parts.
macro_rules! trace_schema {
    (
        fn $fn:ident($r:ident) { $($prelude:stmt;)* }
        $( $name:literal $unit:literal $kind:ident => $cell:expr; )*
    ) => {
        /// The trace's fixed columns, in order (per-turbine columns follow when enabled).
        pub const TRACE: &[ColumnDef] = &[
            $( ColumnDef { name: $name, unit: $unit, kind: Kind::$kind, nullable: Kind::$kind.nullable() } ),*
        ];

        /// Hands `f` the cells of row `r` in [`TRACE`] order ([`row_cells`] without the
        /// array): inlined, each call knows its cell's variant, so a writer sorting cells by
        /// variant does no sorting at run time, and no cell goes through memory (the Parquet
        /// writer read an array back and waited on it: a third of its row-to-column time).
        #[inline(always)]
        pub fn $fn($r: &Row, mut f: impl FnMut(Cell)) {
            use Cell::{Blank, Finite, Int, Num, Text};
            $($prelude)*
            $( f($cell); )*
        }
    };
}

trace_schema! {
    fn for_each_cell(r) {
        let p = &r.plant;
        let sp = &r.decision.set_points;
        let c = sp.components();
        let d = &r.decision.diagnostics;
        let decided_us = |s: f64| if r.decided { Num(s * 1e6) } else { Blank };
        let plan = |get: fn(&crate::supervisor::PlanPoint) -> f64| {
            d.plan.as_ref().map_or(Blank, |p| Num(get(p)))
        };
    }
    "t_s" "s" Num => Num(r.t_s);
    "demand_kw" "kW" OptNum => Finite(r.demand_kw);
    "plant_kw" "kW" Num => Num(p.plant_kw);
    "error_kw" "kW" OptNum => Finite(r.error_kw());
    "wind_speed_mps" "m/s" Num => Num(r.weather.wind_speed_mps);
    "wind_dir_deg" "deg" Num => Num(r.weather.wind_dir_deg);
    "ghi_w_m2" "W/m2" Num => Num(r.weather.ghi_w_m2);
    "dni_w_m2" "W/m2" Num => Num(r.weather.dni_w_m2);
    "dhi_w_m2" "W/m2" Num => Num(r.weather.dhi_w_m2);
    "air_temp_c" "degC" Num => Num(r.weather.air_temp_c);
    "poa_w_m2" "W/m2" Num => Num(r.poa_w_m2);
    "aoi_deg" "deg" Num => Num(r.aoi_deg);
    "wind_available_kw" "kW" Num => Num(p.wind_available_kw);
    "wind_setpoint_kw" "kW" Num => Num(c.wind_kw);
    "wind_kw" "kW" Num => Num(p.wind_kw);
    "solar_available_kw" "kW" Num => Num(p.solar_available_kw);
    "solar_setpoint_kw" "kW" Num => Num(c.solar_kw);
    "solar_kw" "kW" Num => Num(p.solar_kw);
    "battery_setpoint_kw" "kW" Num => Num(c.battery_kw);
    "battery_kw" "kW" Num => Num(p.battery_kw);
    "battery_reject_kw" "kW" Num => Num(p.battery_reject_kw);
    "soc" "-" Num => Num(p.soc);
    "curtailment_kw" "kW" Num => Num(r.curtailment_kw());
    "poi_excess_kw" "kW" Num => Num(p.poi_excess_kw);
    "poi_limit_kw" "kW" OptNum => Finite(p.poi_limit_kw.unwrap_or(f64::INFINITY));
    "sp_wind_to_load_kw" "kW" Num => Num(sp.wind_to_load_kw);
    "sp_solar_to_load_kw" "kW" Num => Num(sp.solar_to_load_kw);
    "sp_battery_to_load_kw" "kW" Num => Num(sp.battery_to_load_kw);
    "sp_wind_to_battery_kw" "kW" Num => Num(sp.wind_to_battery_kw);
    "sp_solar_to_battery_kw" "kW" Num => Num(sp.solar_to_battery_kw);
    "decided" "-" Int => Int(u64::from(r.decided));
    "status" "-" Text => Text(r.decision.status.label());
    "mode" "-" Text => Text(d.mode.map_or("", |m| m.label()));
    "mode_reason" "-" Text => Text(d.mode_reason);
    "iterations" "-" Int => Int(u64::from(d.iterations));
    "active_constraints" "-" Int => Int(u64::from(d.active_constraints));
    "backend" "-" Text => Text(d.backend);
    "solve_time_us" "us" OptNum => decided_us(d.solve_time_s);
    "compute_us" "us" OptNum => decided_us(r.compute_s);
    "within_bounds" "-" Int => Int(u64::from(r.within_bounds));
    "fallbacks_total" "-" Int => Int(r.fallbacks_total);
    "bad_measurements" "-" Int => Int(u64::from(r.bad_measurements));
    "plan_plant_kw" "kW" OptNum => plan(|p| p.plant_kw);
    "plan_soc" "-" OptNum => plan(|p| p.soc);
    "plan_wind_available_kw" "kW" OptNum => plan(|p| p.wind_available_kw);
    "plan_solar_available_kw" "kW" OptNum => plan(|p| p.solar_available_kw);
}

/// The names of [`TRACE`], in order.
pub const TRACE_COLUMNS: [&str; TRACE.len()] = {
    let mut names = [""; TRACE.len()];
    let mut i = 0;
    while i < TRACE.len() {
        names[i] = TRACE[i].name;
        i += 1;
    }
    names
};

/// The cells of row `r`, one per [`TRACE`] entry, in order.
pub fn row_cells(r: &Row) -> [Cell; TRACE.len()] {
    let mut cells = [Cell::Blank; TRACE.len()];
    let mut i = 0;
    for_each_cell(r, |c| {
        if let Some(to) = cells.get_mut(i) {
            *to = c;
        }
        i += 1;
    });
    debug_assert_eq!(i, TRACE.len(), "one cell per trace column");
    cells
}
