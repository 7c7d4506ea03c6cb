//! The fast PV chain (the sun tracked between ephemeris knots, the maximum power by Newton's
//! method along the diode voltage, the Fresnel terms without inverse trigonometry) against the
//! chain's reference numerics (the ephemeris at every record, golden-section maximum power,
//! trigonometric Fresnel terms): a year of sun positions at five sites, a day at 1 s for every
//! mounting and module type, and the PySAM validation records.

use super::common::root;
use hwb::config::{ArrayType, ModuleType};
use hwb::plant::exogenous::{pv_series, pv_system};
use hwb::plant::pvwatts::{
    PvStream, PvWatts, PvWeather, cec_max_power, cec_max_power_golden, through_cover,
    through_cover_trig,
};
use hwb::solar::position::{Site, SunTrack, topocentric};
use hwb::{Scenario, build_inputs};

/// Great-circle angle between two sun directions given as (elevation, azimuth), deg.
fn separation_deg(e1: f64, a1: f64, e2: f64, a2: f64) -> f64 {
    let v = |e: f64, a: f64| {
        let (e, a) = (e.to_radians(), a.to_radians());
        [a.sin() * e.cos(), a.cos() * e.cos(), e.sin()]
    };
    let (p, q) = (v(e1, a1), v(e2, a2));
    // The chord's length is robust for tiny angles, where acos of the dot product is not.
    let chord = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
    (2.0 * (chord / 2.0).asin()).to_degrees()
}

#[test]
fn the_sun_track_is_within_1e_6_deg_of_the_ephemeris_over_a_year() {
    let sites = [
        (40.53, -108.54, 2168.0),     // the shipped PSM3 site
        (39.7442, -105.1778, 1829.0), // SRRL
        (19.7, -155.1, 10.0),         // tropics: the sun passes within a degree of the zenith
        (-33.9, 18.4, 40.0),          // southern hemisphere
        (69.6, 18.9, 10.0),           // midnight sun and polar night
    ];
    // 2017 sampled every 97 s (prime to the knot spacing, so every offset inside an interval
    // is visited), one track per site as a run uses it.
    let t0 = 1_483_228_800.0; // 2017-01-01T00:00:00Z
    for (lat, lon, elev) in sites {
        let site = Site {
            latitude_deg: lat,
            longitude_deg: lon,
            elevation_m: elev,
        };
        let mut track = SunTrack::new(site);
        let (mut worst_e, mut worst_sep, mut worst_decl) = (0.0f64, 0.0f64, 0.0f64);
        let mut t = t0;
        while t < t0 + 365.0 * 86_400.0 {
            let fast = track.at(t);
            let exact = topocentric(t, &site);
            worst_e = worst_e.max((fast.elevation_deg - exact.elevation_deg).abs());
            worst_sep = worst_sep.max(separation_deg(
                fast.elevation_deg,
                fast.azimuth_deg,
                exact.elevation_deg,
                exact.azimuth_deg,
            ));
            worst_decl = worst_decl.max((fast.declination_deg - exact.declination_deg).abs());
            t += 97.0;
        }
        eprintln!(
            "site {lat} {lon}: worst elevation {worst_e:.2e} deg, direction {worst_sep:.2e} deg, declination {worst_decl:.2e} deg"
        );
        assert!(worst_e <= 1e-6, "{lat}: elevation off by {worst_e} deg");
        assert!(worst_sep <= 1e-6, "{lat}: direction off by {worst_sep} deg");
        assert!(
            worst_decl <= 1e-6,
            "{lat}: declination off by {worst_decl} deg"
        );
    }
}

#[test]
fn the_sun_track_gives_the_same_bits_whatever_the_order_of_its_calls() {
    // Knots sit on absolute time: a track that starts later, jumps or goes back agrees.
    let site = Site {
        latitude_deg: 40.53,
        longitude_deg: -108.54,
        elevation_m: 2168.0,
    };
    let t0 = 1_498_028_400.0;
    let mut a = SunTrack::new(site);
    let all: Vec<_> = (0..2000).map(|i| a.at(t0 + f64::from(i) * 0.5)).collect();
    let mut b = SunTrack::new(site);
    for i in (0..2000).rev().step_by(7) {
        assert_eq!(b.at(t0 + f64::from(i) * 0.5), all[i as usize]);
    }
}

#[test]
fn the_newton_maximum_power_matches_the_golden_section_search() {
    for mt in [
        ModuleType::Standard,
        ModuleType::Premium,
        ModuleType::ThinFilm,
    ] {
        let m = mt.module();
        let mut worst = 0.0f64;
        for gi in 0..=300 {
            let g = 1.0 + f64::from(gi) * 5.0;
            for ti in 0..=50 {
                let tc = -30.0 + f64::from(ti) * 2.2;
                let fast = cec_max_power(&m, g, tc);
                let reference = cec_max_power_golden(&m, g, tc);
                assert!(fast > 0.0, "{mt:?} {g} {tc}");
                worst = worst.max((fast - reference).abs() / reference);
            }
        }
        eprintln!("{mt:?}: worst relative difference {worst:.2e}");
        assert!(worst <= 1e-9, "{mt:?}: {worst}");
    }
}

#[test]
fn the_cover_without_inverse_trigonometry_matches_the_trigonometric_one() {
    let mut worst = 0.0f64;
    for ai in 0..=180 {
        let aoi = f64::from(ai) * 0.5;
        for ti in 0..=90 {
            let tilt = f64::from(ti);
            let fast = through_cover(aoi, tilt, 700.0, 150.0, 30.0);
            let reference = through_cover_trig(aoi, tilt, 700.0, 150.0, 30.0);
            worst = worst.max((fast - reference).abs() / reference);
        }
    }
    eprintln!("diffuse transmittances: worst difference {worst:.2e}");
    assert!(worst <= 2e-10, "{worst}");
}

/// The worst relative AC difference between the fast chain and the reference over a day at 1 s
/// of `day_realistic`'s weather, for every mounting and module type.
#[test]
fn a_day_at_1_s_of_the_fast_chain_is_within_1e_6_of_the_reference() {
    let sc = Scenario::load(&root().join("scenarios/day_realistic.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let base = sc.spec.solar.clone().unwrap();
    for array in [
        ArrayType::FixedOpenRack,
        ArrayType::FixedRoofMount,
        ArrayType::SingleAxis,
        ArrayType::SingleAxisBacktracking,
    ] {
        for module in [
            ModuleType::Standard,
            ModuleType::Premium,
            ModuleType::ThinFilm,
        ] {
            let mut spec = base.clone();
            spec.array_type = array;
            spec.module_type = module;
            spec.tilt_deg = if matches!(
                array,
                ArrayType::SingleAxis | ArrayType::SingleAxisBacktracking
            ) {
                0.0
            } else {
                30.0
            };
            let series = pv_series(&spec, &inputs);
            let mut stream = PvStream::new(PvWatts::new(pv_system(&spec)));
            let reference = PvWatts::reference(pv_system(&spec));
            let pso_kw = 0.004931 * reference.capacity_ac_kw();
            let (mut worst, mut worst_dc, mut energy) = (0.0f64, 0.0f64, 0.0);
            let mut sun_hours = 0;
            for i in 0..inputs.len() {
                let t = inputs.t0_unix_s + inputs.t_s(inputs.k0 + i);
                let w = PvWeather {
                    dni: inputs.dni_w_m2[i],
                    dhi: inputs.dhi_w_m2[i],
                    tdry_c: inputs.air_temp_c[i],
                    wspd_mps: inputs.array_wind_mps[i],
                    pressure_mbar: None,
                };
                let f = stream.evaluate(t, &w);
                let r =
                    reference.evaluate(t, inputs.ghi_w_m2[i], w.dni, w.dhi, w.tdry_c, w.wspd_mps);
                assert_eq!(series.available_kw[i].to_bits(), f.ac_kw.to_bits());
                energy += f.ac_kw;
                if r.ac_kw > 0.0 {
                    sun_hours += 1;
                }
                // Relative to the value, or to the inverter's self-consumption near zero: the AC
                // output is `k (DC - Pso)`, so where DC barely exceeds Pso (the minutes after
                // sunrise) a relative AC difference only measures the subtraction.
                worst = worst.max((f.ac_kw - r.ac_kw).abs() / r.ac_kw.abs().max(pso_kw));
                worst_dc = worst_dc.max((f.dc_kw - r.dc_kw).abs() / r.dc_kw.abs().max(1e-3));
                assert!((f.poa_w_m2 - r.poa_w_m2).abs() <= 1e-6 * r.poa_w_m2.abs().max(1.0));
            }
            eprintln!(
                "{array:?} {module:?}: {:.1} MWh, {sun_hours} s producing, worst relative AC difference {worst:.2e}, DC {worst_dc:.2e}",
                energy / 3.6e6
            );
            assert!(sun_hours > 30_000, "{array:?} {module:?}");
            assert!(worst <= 1e-6, "{array:?} {module:?}: {worst}");
            assert!(worst_dc <= 1e-6, "{array:?} {module:?}: DC {worst_dc}");
        }
    }
}

#[test]
fn the_validation_records_through_the_stream_match_the_reference_chain() {
    // The SRRL minute records PySAM's PVWatts was run on, through the stream (as `hwb plant
    // solar` evaluates them) and through the reference numerics.
    let mut rdr =
        csv::Reader::from_path(root().join("tests/data/reference/pvwatts_srrl_2024-06-24.csv"))
            .unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let sc = Scenario::load(&root().join("scenarios/day_realistic.toml")).unwrap();
    let mut spec = sc.spec.solar.clone().unwrap();
    spec.latitude_deg = 39.7442;
    spec.longitude_deg = -105.1778;
    spec.elevation_m = 1829.0;
    let mut worst = 0.0f64;
    for array in [
        ArrayType::FixedOpenRack,
        ArrayType::SingleAxis,
        ArrayType::SingleAxisBacktracking,
    ] {
        spec.array_type = array;
        let mut stream = PvStream::new(PvWatts::new(pv_system(&spec)));
        let reference = PvWatts::reference(pv_system(&spec));
        for r in &rows {
            let t = hwb::time::parse_iso8601(&r[col("time_utc_used")], 0.0, None)
                .unwrap()
                .unix_s;
            let g = |n: &str| r[col(n)].parse::<f64>().unwrap();
            let w = PvWeather {
                dni: g("dni_w_m2"),
                dhi: g("dhi_w_m2"),
                tdry_c: g("tdry_c"),
                wspd_mps: g("wspd_mps"),
                pressure_mbar: None,
            };
            let f = stream.evaluate(t, &w).ac_kw;
            let e = reference
                .evaluate(t, g("ghi_w_m2"), w.dni, w.dhi, w.tdry_c, w.wspd_mps)
                .ac_kw;
            worst = worst.max((f - e).abs() / e.abs().max(1e-3));
        }
    }
    eprintln!("validation records: worst relative AC difference {worst:.2e}");
    assert!(worst <= 1e-6, "{worst}");
}

#[test]
fn the_interpolated_diffuse_transmittances_match_the_direct_ones() {
    let mut worst = 0.0f64;
    for i in 0..18_000 {
        let tilt = f64::from(i) * 0.01;
        let a = hwb::plant::pvwatts::diffuse_transmittances(tilt, true);
        let b = hwb::plant::pvwatts::diffuse_transmittances(tilt, false);
        worst = worst.max((a.0 - b.0).abs()).max((a.1 - b.1).abs());
    }
    eprintln!("diffuse transmittances: worst difference {worst:.2e}");
    assert!(worst <= 2e-10, "{worst}");
}

#[test]
fn wake_evaluations_in_parallel_chunks_equal_the_step_by_step_stream() {
    // day_realistic's 1-s wind makes ~56 000 threshold evaluations a day: the parallel path.
    let sc = Scenario::load(&root().join("scenarios/day_realistic.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let wind = sc.spec.wind.clone().unwrap();
    let table = hwb::plant::PlantTables::read(&sc)
        .unwrap()
        .power()
        .unwrap()
        .clone();
    for update in [
        hwb::config::WakeUpdate::Threshold,
        hwb::config::WakeUpdate::Window,
        hwb::config::WakeUpdate::EveryStep,
    ] {
        let mut spec = wind.clone();
        spec.wake.update = update;
        let n = if update == hwb::config::WakeUpdate::EveryStep {
            20_000
        } else {
            inputs.len()
        };
        let mut a = hwb::plant::exogenous::WakeStream::new(&spec, table.clone(), sc.dt_s());
        let mut b = hwb::plant::exogenous::WakeStream::new(&spec, table.clone(), sc.dt_s());
        let (mut sa, mut sb) = (Default::default(), Default::default());
        for i in 0..n {
            a.push(inputs.wind_speed_mps[i], inputs.wind_dir_deg[i], &mut sa);
        }
        // In two calls, as a streamed window feeds it.
        let h = n / 3;
        b.extend(
            &inputs.wind_speed_mps[..h],
            &inputs.wind_dir_deg[..h],
            &mut sb,
        );
        b.extend(
            &inputs.wind_speed_mps[h..n],
            &inputs.wind_dir_deg[h..n],
            &mut sb,
        );
        let (sa, sb): (
            hwb::plant::exogenous::WakeSeries,
            hwb::plant::exogenous::WakeSeries,
        ) = (sa, sb);
        eprintln!(
            "{update:?}: {} evaluations over {n} steps",
            sa.evaluations()
        );
        assert!(sa.evaluations() > 200, "{update:?}");
        assert_eq!(sa, sb, "{update:?}");
    }
}

#[test]
fn the_wake_evaluation_keeps_the_bits_of_its_first_version() {
    // The terms of an upstream rotor are computed once per rotor instead of per downstream
    // turbine; the same expressions on the same inputs must give the same bits, for the paper's
    // farm, a tight irregular one (near wakes, partial overlaps) and hostile speeds.
    use hwb::plant::turbine::PowerTable;
    use hwb::plant::wake::{WakeFarm, WakeParams, WakeResult};
    let table = PowerTable::read(&root().join("scenarios/data/turbines/nrel_5MW.csv")).unwrap();
    let s = 629.4;
    let mut rng = hwb::rng::Rng::new(19);
    let layouts = [
        (
            vec![0.0, 0.0, 0.0, 0.0, s, s, s, 2.0 * s, 2.0 * s, 2.0 * s],
            vec![0.0, s, 2.0 * s, 3.0 * s, 0.0, s, 2.0 * s, 0.0, s, 2.0 * s],
        ),
        (
            (0..12).map(|_| 1500.0 * rng.uniform()).collect(),
            (0..12).map(|_| 1500.0 * rng.uniform()).collect(),
        ),
    ];
    for (x, y) in layouts {
        let mut farm = WakeFarm::new(x, y, 125.88, 90.0, table.clone(), WakeParams::default());
        let (mut a, mut b) = (WakeResult::default(), WakeResult::default());
        let mut n = 0;
        for k in 0..120 {
            let ws = [0.0, 1e-7, 2.9, 3.0, 11.4, 25.0, 25.1, 60.0][k % 8] + 0.37 * (k / 8) as f64;
            for m in 0..90 {
                let wd = 4.0 * m as f64 + 0.123 * k as f64;
                farm.evaluate(ws, wd, &mut a);
                farm.evaluate_reference(ws, wd, &mut b);
                for (p, q) in a.rotor_speed_mps.iter().zip(&b.rotor_speed_mps) {
                    assert_eq!(p.to_bits(), q.to_bits(), "ws {ws} wd {wd}");
                }
                for (p, q) in a.power_kw.iter().zip(&b.power_kw) {
                    assert_eq!(p.to_bits(), q.to_bits(), "ws {ws} wd {wd}");
                }
                n += 1;
            }
        }
        assert_eq!(n, 10_800);
        // One direction held while the speed moves (what the powers kept between evaluations
        // are for), then the parameters changed under the kept values: each evaluation, and
        // the speeds-only one, has the bits of the first version on a farm built afresh with
        // the parameters in force (which shares nothing kept with `farm`).
        let mut speeds = WakeResult::default();
        let fresh = |f: &WakeFarm| {
            WakeFarm::new(
                f.x_m.clone(),
                f.y_m.clone(),
                f.rotor_diameter_m,
                f.hub_height_m,
                f.table.clone(),
                f.params,
            )
        };
        let mut reference = fresh(&farm);
        for k in 0..400 {
            // Mid-way through a run of one direction, so kept values are met again.
            if k == 210 {
                farm.params.shear_exponent = 0.2;
                farm.params.turbulence_intensity = 0.09;
                farm.params.ch_initial = 0.1;
                farm.params.ch_downstream = -0.4;
                farm.rotor_diameter_m = 110.0;
                reference = fresh(&farm);
            }
            let ws = 4.0 + 0.061 * (k % 100) as f64;
            let wd = if k % 50 < 25 { 270.0 } else { 263.5 };
            farm.evaluate(ws, wd, &mut a);
            reference.evaluate_reference(ws, wd, &mut b);
            assert!(farm.evaluate_speeds(ws, wd, &mut speeds));
            for ((p, q), r) in a
                .rotor_speed_mps
                .iter()
                .zip(&b.rotor_speed_mps)
                .zip(&speeds.rotor_speed_mps)
            {
                assert_eq!(p.to_bits(), q.to_bits(), "ws {ws} wd {wd}");
                assert_eq!(r.to_bits(), q.to_bits(), "speeds only: ws {ws} wd {wd}");
            }
            for (p, q) in a.power_kw.iter().zip(&b.power_kw) {
                assert_eq!(p.to_bits(), q.to_bits(), "ws {ws} wd {wd}");
            }
        }
    }
}
