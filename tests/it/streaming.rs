//! Streamed inputs: a run that holds only a window of its inputs (generated as it goes) gives
//! bit for bit the run that built them all first — every input kind, every supervisor kind.

use super::common::{root, scenario};
use hwb::Scenario;
use hwb::workbench::{self, InputMode, RunResult, TraceSink};

/// Rows and metrics with the wall-clock fields zeroed (they are the only ones allowed to differ).
fn comparable(r: &RunResult) -> (Vec<hwb::sim::Row>, serde_json::Value) {
    let rows = r
        .trace
        .as_ref()
        .expect("trace kept")
        .rows
        .iter()
        .map(|row| {
            let mut row = *row;
            row.compute_s = 0.0;
            row.decision.diagnostics.solve_time_s = 0.0;
            row
        })
        .collect();
    let mut m = serde_json::to_value(&r.metrics).unwrap();
    for k in ["compute_median_us", "compute_p99_us", "compute_max_us"] {
        m[k] = serde_json::Value::Null;
    }
    (rows, m)
}

pub fn assert_stream_matches(sc: &Scenario, segment_steps: usize) {
    let entries: Vec<_> = sc.spec.supervisor.iter().collect();
    let sinks = vec![TraceSink::Memory; entries.len()];
    let whole = workbench::run_entries(sc, &entries, &sinks, false, InputMode::Whole).unwrap();
    let streamed = workbench::run_entries(
        sc,
        &entries,
        &sinks,
        false,
        InputMode::Stream { segment_steps },
    )
    .unwrap();
    assert_eq!(whole.len(), streamed.len());
    for (w, s) in whole.iter().zip(&streamed) {
        let (wr, wm) = comparable(w);
        let (sr, sm) = comparable(s);
        assert_eq!(wr.len(), sc.n_steps, "{}", w.supervisor);
        if let Some(k) = (0..wr.len()).find(|&k| wr[k] != sr[k]) {
            panic!(
                "{} / {}: step {k} differs when streamed\nwhole:    {:?}\nstreamed: {:?}",
                sc.name, w.supervisor, wr[k], sr[k]
            );
        }
        assert_eq!(wm, sm, "{} / {} metrics", sc.name, w.supervisor);
    }
}

/// Two days at 60 s on files repeated daily (wind direction across the day boundary), each
/// wake cadence, REG-A-like demand, and planners with noisy, oracle and file forecasts.
fn two_day_text(wake_update: &str) -> String {
    let data = root().join("scenarios/data");
    let d = data.display();
    format!(
        r#"
name = "stream_{wake_update}"
[time]
start_utc = "2017-06-21T07:00:00Z"
duration_s = 172800.0
dt_s = 60.0
supervisory_period_s = 60.0
seed = 5
[wind]
n_turbines = 4
turbine_table = "{d}/turbines/nrel_5MW.csv"
rotor_diameter_m = 125.88
hub_height_m = 90.0
layout_x_m = [0.0, 629.4, 1258.8, 0.0]
layout_y_m = [0.0, 0.0, 0.0, 629.4]
[wind.wake]
update = "{wake_update}"
window_s = 600.0
[solar]
capacity_dc_kw = 20000.0
latitude_deg = 40.53
longitude_deg = -108.54
elevation_m = 2168.0
array_type = "single_axis_backtracking"
[battery]
charge_rate_kw = 5000.0
discharge_rate_kw = 5000.0
energy_kwh = 20000.0
soc_initial = 0.5
soc_min = 0.1
soc_max = 0.9
roundtrip_efficiency = 0.9
[inputs]
repeat_daily = true
[inputs.wind.whoc_csv]
path = "{d}/wind/whoc_amr_standin_data.csv"
[inputs.solar.psm3]
path = "{d}/solar/test_read_psm3.csv"
[demand.rega]
base_kw = 12000.0
band_kw = 3000.0
[[supervisor]]
name = "rule"
[supervisor.rule_based]
soc_threshold = 0.89
[[supervisor]]
name = "fo"
[supervisor.fo]
mode = "discharging"
eta = 0.95
beta = 0.01
qr = 0.01
qb = 0.5
[[supervisor]]
name = "rolling_noisy"
[supervisor.dispatch]
period_s = 300.0
replan_every_s = 1800.0
horizon_s = 7200.0
[supervisor.forecast.noisy]
spread_1h = 0.2
[[supervisor]]
name = "rolling_oracle"
[supervisor.dispatch]
period_s = 300.0
replan_every_s = 3600.0
horizon_s = 10800.0
interpolate = true
[supervisor.forecast.oracle]
[[supervisor]]
name = "switching_milp"
[supervisor.fo_switching]
selector = "milp"
eta = 0.95
beta = 0.01
qr = 0.01
qb_charging = 0.5
qb_discharging = 0.5
[supervisor.fo_switching.milp]
interval_s = 300.0
replan_every_s = 900.0
horizon_s = 3600.0
[[supervisor]]
name = "switching_hysteresis"
[supervisor.fo_switching]
selector = "hysteresis"
eta = 0.95
beta = 0.01
qr = 0.01
qb_charging = 0.5
qb_discharging = 0.5
"#
    )
}

#[test]
fn streamed_two_days_match_whole_for_every_wake_cadence() {
    for update in ["threshold", "window", "every_step"] {
        let text = two_day_text(update);
        let sc = Scenario::from_text(&text, &root().join("tests/stream.toml")).unwrap();
        // Odd segment lengths: window edges fall between supervisory and planning periods.
        for seg in [97, 1000] {
            assert_stream_matches(&sc, seg);
        }
    }
}

#[test]
fn streamed_shipped_scenarios_match_whole() {
    for name in ["paper_charging", "paper_discharging", "day_realistic"] {
        let sc = Scenario::load(&scenario(name)).unwrap();
        assert_stream_matches(&sc, 7777);
    }
}

#[test]
fn a_streamed_window_stays_bounded() {
    // Ten days at 60 s, advanced a day at a time: the window never holds more than a segment
    // plus the longest look-ahead (the rolling planner's 3 h horizon and margins).
    let text = two_day_text("threshold").replace("duration_s = 172800.0", "duration_s = 864000.0");
    let sc = Scenario::from_text(&text, &root().join("tests/stream.toml")).unwrap();
    let mut stream = hwb::scenario::InputStream::new(&sc).unwrap();
    let mut w = stream.window();
    let tables = hwb::plant::PlantTables::read(&sc).unwrap();
    let mut derive = hwb::plant::SeriesStream::new(&sc, &tables).unwrap();
    let mut series = derive.window();
    let (seg, ahead) = (1440, 200);
    let mut k = 0;
    let mut most = 0;
    while k < sc.n_steps {
        let k2 = (k + seg).min(sc.n_steps);
        stream.fill(&mut w, k2 + ahead).unwrap();
        derive.fill(&w, &mut series);
        most = most.max(w.len());
        assert_eq!(w.k0, k.max(w.k0));
        assert_eq!((series.k0, series.len()), (w.k0, w.len()));
        let wake = series.wake.as_ref().unwrap();
        assert_eq!(wake.index.len(), w.len());
        // Only the evaluations the window's steps use are kept.
        assert!(wake.factors.len() <= w.len() + 1);
        // Reads inside the window are not counted; past its end they are (a look-ahead too
        // short becomes an error of the run, not a silently clamped forecast).
        use hwb::Forecast;
        let f = hwb::PerfectForecast::new(&w);
        let inside = w.t_s(w.end() - 2);
        f.weather(inside, inside);
        assert_eq!(w.misses.take(), 0);
        if w.end() < sc.n_steps {
            f.weather(inside, w.t_s(w.end() + 10));
            assert!(w.misses.take() > 0);
        }
        w.drop_before(k2);
        series.drop_to(w.k0);
        k = k2;
    }
    assert!(most <= seg + ahead, "window grew to {most} steps");
    assert_eq!(stream.generated(), sc.n_steps);
}

#[test]
fn a_sweep_of_long_runs_streams_each_run_and_matches_whole_runs() {
    // Three days at 60 s: long enough that every sweep run streams its own inputs.
    let dir = super::common::tmp_dir("stream_sweep");
    let text = two_day_text("threshold").replace("duration_s = 172800.0", "duration_s = 259200.0");
    let base = dir.join("three_days.toml");
    std::fs::write(&base, &text).unwrap();
    let sweep_path = dir.join("sweep.toml");
    std::fs::write(
        &sweep_path,
        format!(
            "base = {:?}\nsupervisors = [\"rule\", \"fo\", \"rolling_noisy\"]\n[axes]\nseed = [1, 2]\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    let sweep = hwb::sweep::Sweep::load(&sweep_path).unwrap();
    let first = sweep.scenario_for(&sweep.runs[0]).unwrap();
    assert!(workbench::streams_inputs(&first));
    let opt = hwb::sweep::SweepOptions {
        jobs: 2,
        ..Default::default()
    };
    let results = hwb::sweep::execute(&sweep, &opt).unwrap();
    assert_eq!(results.len(), 6);
    for r in &results {
        let sc = sweep.scenario_for(&r.run).unwrap();
        let entry = sc.supervisor(&r.run.supervisor).unwrap();
        let whole =
            workbench::run_entries(&sc, &[entry], &[TraceSink::None], false, InputMode::Whole)
                .unwrap();
        assert_eq!(
            r.metrics.deterministic(),
            whole[0].metrics.deterministic(),
            "run {} ({}, seed {})",
            r.run.id,
            r.run.supervisor,
            r.run.seed
        );
    }
}

#[test]
fn decide_on_a_window_matches_decide_on_whole_inputs() {
    // Late in a two-day run, so `decide` streams and drops what is behind the observation.
    let text = two_day_text("threshold");
    let sc = Scenario::from_text(&text, &root().join("tests/stream.toml")).unwrap();
    let obs = hwb::Observation {
        t_s: 150_000.0,
        demand_kw: 12_000.0,
        wind_kw: 6_000.0,
        solar_kw: 4_000.0,
        battery_kw: 0.0,
        soc: 0.6,
        weather: hwb::Weather {
            wind_speed_mps: 9.0,
            wind_dir_deg: 270.0,
            ghi_w_m2: 500.0,
            dni_w_m2: 600.0,
            dhi_w_m2: 100.0,
            air_temp_c: 20.0,
        },
        interconnect_limit_kw: None,
    };
    let inputs = hwb::build_inputs(&sc).unwrap();
    let series = hwb::PlantSeries::of(&sc, &inputs).unwrap();
    for name in [
        "fo",
        "rule",
        "rolling_noisy",
        "rolling_oracle",
        "switching_milp",
    ] {
        let entry = sc.supervisor(name).unwrap();
        let plant = hwb::Plant::new(&sc, &inputs, &series).unwrap();
        let ctx = hwb::sim::context(&sc, &inputs, entry, plant.info());
        let f = workbench::build_forecast(&sc, &inputs, entry).unwrap();
        let mut sup = hwb::supervisor::build(entry, &sc).unwrap();
        sup.reset(&ctx, f.as_ref()).unwrap();
        let mut whole = sup.step(&obs, f.as_ref()).unwrap();
        let mut windowed = workbench::decide(&sc, name, &obs, None).unwrap().decision;
        whole.diagnostics.solve_time_s = 0.0;
        windowed.diagnostics.solve_time_s = 0.0;
        assert_eq!(whole, windowed, "{name}");
    }
}

/// A supervisor that reads as far ahead as `inner` but says it reads `fraction` of that.
struct ShortSighted {
    inner: Box<dyn hwb::Supervisor>,
    fraction: f64,
}

impl hwb::Supervisor for ShortSighted {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn reset(&mut self, ctx: &hwb::RunContext, f: &dyn hwb::Forecast) -> hwb::Result<()> {
        self.inner.reset(ctx, f)
    }
    fn step(&mut self, o: &hwb::Observation, f: &dyn hwb::Forecast) -> hwb::Result<hwb::Decision> {
        self.inner.step(o, f)
    }
    fn lookahead_s(&self) -> Option<f64> {
        self.inner.lookahead_s().map(|s| s * self.fraction)
    }
}

#[test]
fn an_under_reported_look_ahead_stops_the_run_naming_the_supervisor() {
    // The rolling planner of day_realistic (6-h horizon) on streamed windows of 1 000 steps:
    // with its look-ahead told truly the run completes; cut to a quarter, the planner reads
    // past the window, and the run stops with an error naming it rather than planning on
    // clamped values.
    let sc = Scenario::load(&scenario("day_realistic")).unwrap();
    let entry = sc.supervisor("dispatch_rolling").unwrap();
    let mode = workbench::InputMode::Stream {
        segment_steps: 1000,
    };
    let run = |fraction: f64| {
        let build = move |e: &hwb::scenario::SupervisorEntry, s: &Scenario| {
            Ok(Box::new(ShortSighted {
                inner: hwb::supervisor::build(e, s)?,
                fraction,
            }) as Box<dyn hwb::Supervisor>)
        };
        workbench::run_entries_with(&sc, &[entry], &[TraceSink::None], false, mode, &build)
    };
    let ok = run(1.0).unwrap();
    assert_eq!(ok[0].metrics.n_steps, 86_400);
    let e = run(0.25).unwrap_err();
    assert!(
        e.message.contains("dispatch_rolling") && e.message.contains("lookahead_s is too short"),
        "{e}"
    );
}

#[test]
fn runs_taken_slowest_first_match_each_run_alone() {
    // More runs than threads: the group measures each run over a sixteenth of the window, then
    // hands the rest out slowest first. Every run must be the one it is alone (where no such
    // scheduling happens), and the results must come back in the scenario's order.
    // Two threads, as on this project's machine, whatever the host has.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for name in ["paper_discharging", "poi_limit"] {
        let sc = Scenario::load(&scenario(name)).unwrap();
        let entries: Vec<_> = sc.spec.supervisor.iter().collect();
        assert!(entries.len() > 2, "{name}");
        let sinks = vec![TraceSink::Memory; entries.len()];
        let together = pool
            .install(|| workbench::run_entries(&sc, &entries, &sinks, false, InputMode::Whole))
            .unwrap();
        for (e, t) in entries.iter().zip(&together) {
            assert_eq!(t.supervisor, e.name, "{name}: out of order");
            let alone =
                workbench::run_entries(&sc, &[*e], &[TraceSink::Memory], false, InputMode::Whole)
                    .unwrap();
            assert!(
                comparable(t) == comparable(&alone[0]),
                "{name} / {}: differs in the group",
                e.name
            );
        }
    }
}
