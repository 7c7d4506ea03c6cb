//! Every reader on a good (shipped) file and on the malformed corpus.

use super::common::{assert_error, bad, root};
use hwb::ErrorKind as K;
use hwb::data::{self, COL_DNI, COL_GHI, COL_WIND_SPEED, RegaColumn, TimeFormat, WeatherColumns};

fn data_file(rel: &str) -> std::path::PathBuf {
    root().join("scenarios/data").join(rel)
}

#[test]
fn good_files_read() {
    let w = data::read_wind_hycon(&data_file("wind/hycon_wind_input.csv")).unwrap();
    assert_eq!(w.t_unix_s.len(), 14_400);
    assert_eq!(w.median_step_s(), 0.5);
    let ws = w.get(COL_WIND_SPEED).unwrap();
    assert!(ws.iter().all(|v| (7.6..12.8).contains(v)));

    let w = data::read_wind_whoc(&data_file("wind/whoc_amr_standin_data.csv"), 0.0).unwrap();
    assert_eq!(w.t_unix_s.len(), 8_641);
    assert_eq!(*w.t_unix_s.last().unwrap(), 86_400.0);
    // The WHOC fixed-direction speeds are the hycon file's first 10 minutes (all but the last
    // of its 1,200 rows agree).
    let f =
        data::read_wind_whoc(&data_file("wind/whoc_floris_standin_data_fixedwd.csv"), 0.0).unwrap();
    let h = data::read_wind_hycon(&data_file("wind/hycon_wind_input.csv")).unwrap();
    let (a, b) = (
        f.get(COL_WIND_SPEED).unwrap(),
        h.get(COL_WIND_SPEED).unwrap(),
    );
    assert!((0..1199).all(|i| (a[i] - b[i]).abs() < 1e-12 * b[i]));

    let s = data::read_weather_csv(
        &data_file("solar/Flatirons_solar_data_sunset_1min.csv"),
        &WeatherColumns::srrl(),
        Some(-7.0),
    )
    .unwrap();
    assert_eq!(s.t_unix_s.len(), 660);
    // 11:00 on the clock read as MST is 18:00Z.
    assert_eq!(hwb::time::format_utc(s.t_unix_s[0]), "2024-06-24T18:00:00Z");
    assert!((s.get(COL_DNI).unwrap()[0] - 365.6313).abs() < 1e-9);

    let (p, meta) = data::read_psm3(&data_file("solar/test_read_psm3.csv"), None).unwrap();
    assert_eq!(p.t_unix_s.len(), 17_520);
    assert_eq!(
        (meta.latitude_deg, meta.longitude_deg, meta.utc_offset_h),
        (40.53, -108.54, -7.0)
    );
    assert_eq!(hwb::time::format_utc(p.t_unix_s[0]), "2017-01-01T07:00:00Z");
    assert_eq!(p.median_step_s(), 1800.0);
    // The per-row pressure (mbar) comes along for the PV chain's sun position.
    let pres = p.get(data::COL_PRESSURE).unwrap();
    assert_eq!((pres[0], pres[1]), (779.0, 778.0));

    let e = data::read_weather_csv(
        &data_file("solar/test_psm3_2019_5min.csv"),
        &WeatherColumns::nsrdb(),
        None,
    )
    .unwrap();
    assert_eq!(e.t_unix_s.len(), 288);
    assert_eq!(hwb::time::format_utc(e.t_unix_s[0]), "2019-01-01T07:00:00Z");
    assert!(e.get(COL_GHI).unwrap().iter().any(|v| *v > 300.0));

    let d = data::read_power_csv(
        &data_file("demand/hycon_plant_power_reference.csv"),
        "time_utc",
        "plant_power_reference",
        TimeFormat::ISO_UTC,
        data::Range::hard(0.0, 1e9),
    )
    .unwrap();
    assert_eq!(d.t_unix_s.len(), 204);
    assert!(
        d.get(data::COL_POWER)
            .unwrap()
            .iter()
            .all(|v| *v == 75_000.0)
    );
}

#[test]
fn rega_file_reads_and_clips() {
    let dir = super::common::tmp_dir("rega_good");
    let p = dir.join("rega.csv");
    let mut text = String::from("Time,2024-01-01,2024-01-02\n");
    for i in 0..43_200 {
        let s = 2 * i;
        text.push_str(&format!(
            "{:02}:{:02}:{:02},{},{}\n",
            s / 3600,
            (s % 3600) / 60,
            s % 60,
            ((i as f64) / 1000.0).sin(),
            -0.25
        ));
    }
    std::fs::write(&p, text).unwrap();
    let s = data::read_rega(&p, &RegaColumn::Name("2024-01-02".into()), 1_000.0).unwrap();
    assert_eq!(s.t_unix_s.len(), 43_200);
    assert_eq!(s.t_unix_s[1] - s.t_unix_s[0], 2.0);
    assert!(s.get(data::COL_SIGNAL).unwrap().iter().all(|v| *v == -0.25));
    let s = data::read_rega(&p, &RegaColumn::Index(0), 0.0).unwrap();
    assert!(
        s.get(data::COL_SIGNAL)
            .unwrap()
            .iter()
            .all(|v| (-1.0..=1.0).contains(v))
    );
}

type Reader = fn(&std::path::Path) -> hwb::Result<hwb::data::TimeSeries>;
/// (file, reader, kind, line, field)
type Case = (&'static str, Reader, K, Option<usize>, Option<&'static str>);

fn hycon(p: &std::path::Path) -> hwb::Result<hwb::data::TimeSeries> {
    data::read_wind_hycon(p)
}
fn whoc(p: &std::path::Path) -> hwb::Result<hwb::data::TimeSeries> {
    data::read_wind_whoc(p, 0.0)
}
fn srrl(p: &std::path::Path) -> hwb::Result<hwb::data::TimeSeries> {
    data::read_weather_csv(p, &WeatherColumns::srrl(), None)
}
fn psm3(p: &std::path::Path) -> hwb::Result<hwb::data::TimeSeries> {
    data::read_psm3(p, None).map(|x| x.0)
}
fn rega(p: &std::path::Path) -> hwb::Result<hwb::data::TimeSeries> {
    data::read_rega(p, &RegaColumn::Index(0), 0.0)
}
fn power(p: &std::path::Path) -> hwb::Result<hwb::data::TimeSeries> {
    data::read_power_csv(
        p,
        "time_utc",
        "plant_power_reference",
        TimeFormat::ISO_UTC,
        data::Range::hard(0.0, 1e9),
    )
}

const SRRL_GHI: &str = "SRRL BMS Global Horizontal Irradiance (W/m²_irr)";
const SRRL_TEMP: &str = "SRRL BMS Dry Bulb Temperature (°C)";

#[test]
fn malformed_files_name_file_line_and_field() {
    let cases: &[Case] = &[
        (
            "wind_missing_column.csv",
            hycon,
            K::MissingColumn,
            Some(1),
            Some("ws_mean"),
        ),
        (
            "wind_non_numeric.csv",
            hycon,
            K::NonNumeric,
            Some(4),
            Some("ws_mean"),
        ),
        (
            "wind_time_backwards.csv",
            hycon,
            K::TimeNotIncreasing,
            Some(5),
            Some("time_utc"),
        ),
        (
            "wind_duplicate_time.csv",
            hycon,
            K::DuplicateTime,
            Some(4),
            Some("time_utc"),
        ),
        (
            "wind_nan.csv",
            hycon,
            K::NonFinite,
            Some(3),
            Some("wd_mean"),
        ),
        (
            "wind_negative_speed.csv",
            hycon,
            K::OutOfRange,
            Some(3),
            Some("ws_mean"),
        ),
        (
            "wind_bad_timestamp.csv",
            hycon,
            K::BadTimestamp,
            Some(3),
            Some("time_utc"),
        ),
        ("wind_empty.csv", hycon, K::Empty, None, None),
        ("wind_header_only.csv", hycon, K::Empty, None, None),
        ("wind_ragged_row.csv", hycon, K::MalformedRow, Some(3), None),
        (
            "wind_inf_after_blank.csv",
            hycon,
            K::NonFinite,
            Some(4),
            Some("ws_mean"),
        ),
        (
            "whoc_direction_out_of_range.csv",
            whoc,
            K::OutOfRange,
            Some(3),
            Some("amr_wind_direction"),
        ),
        (
            "whoc_time_non_numeric.csv",
            whoc,
            K::NonNumeric,
            Some(3),
            Some("time"),
        ),
        (
            "whoc_speed_too_high.csv",
            whoc,
            K::OutOfRange,
            Some(3),
            Some("amr_wind_speed"),
        ),
        (
            "srrl_missing_dni.csv",
            srrl,
            K::MissingColumn,
            Some(1),
            Some("Direct Normal"),
        ),
        (
            "srrl_irradiance_too_high.csv",
            srrl,
            K::OutOfRange,
            Some(3),
            Some(SRRL_GHI),
        ),
        (
            "srrl_bad_offset.csv",
            srrl,
            K::BadTimestamp,
            Some(3),
            Some("Timestamp"),
        ),
        (
            "srrl_empty_cell.csv",
            srrl,
            K::NonNumeric,
            Some(3),
            Some(SRRL_TEMP),
        ),
        (
            "psm3_missing_time_zone.csv",
            psm3,
            K::MissingColumn,
            Some(1),
            Some("Time Zone"),
        ),
        (
            "psm3_bad_month.csv",
            psm3,
            K::BadTimestamp,
            Some(5),
            Some("Month"),
        ),
        (
            "psm3_temperature_out_of_range.csv",
            psm3,
            K::OutOfRange,
            Some(5),
            Some("Temperature"),
        ),
        (
            "psm3_missing_ghi.csv",
            psm3,
            K::MissingColumn,
            Some(3),
            Some("GHI"),
        ),
        (
            "rega_out_of_band.csv",
            rega,
            K::OutOfRange,
            Some(4),
            Some("2024-01-01"),
        ),
        (
            "rega_bad_clock.csv",
            rega,
            K::BadTimestamp,
            Some(3),
            Some("Time"),
        ),
        (
            "rega_no_day_column.csv",
            rega,
            K::MissingColumn,
            Some(1),
            Some("day column"),
        ),
        (
            "power_negative.csv",
            power,
            K::OutOfRange,
            Some(3),
            Some("plant_power_reference"),
        ),
    ];
    for (file, reader, kind, line, field) in cases {
        let p = bad(file);
        let e = match reader(&p) {
            Ok(_) => panic!("{file} was accepted"),
            Err(e) => e,
        };
        assert_error(&e, *kind, &p, *line, *field);
    }
}

#[test]
fn unreadable_path_is_an_io_error() {
    let p = bad("does_not_exist.csv");
    let e = data::read_wind_hycon(&p).unwrap_err();
    assert_error(&e, K::Io, &p, None, None);
}

#[test]
fn nsrdb_years_read_with_their_clear_sky_and_wind() {
    use data::{COL_CLEARSKY_GHI, COL_WIND_DIR};
    for (file, year) in [
        ("solar/test_read_psm3.csv", 2017),
        ("solar/test_read_psm4.csv", 2023),
    ] {
        let (s, meta) = data::read_nsrdb_year(&data_file(file), None).unwrap();
        assert_eq!(s.t_unix_s.len(), 17_520, "{file}");
        assert_eq!(s.median_step_s(), 1800.0);
        assert_eq!((meta.latitude_deg, meta.longitude_deg), (40.53, -108.54));
        assert_eq!(meta.utc_offset_h, -7.0);
        // Local standard time: 00:00 on 1 January is 07:00Z.
        let t0 = if year == 2017 {
            1_483_254_000.0
        } else {
            1_672_556_400.0
        };
        assert_eq!(s.t_unix_s[0], t0);
        let (ghi, cs) = (s.get(COL_GHI).unwrap(), s.get(COL_CLEARSKY_GHI).unwrap());
        // NSRDB caps its GHI at its clear sky: the clear-sky index of the source is at most 1.
        assert!(ghi.iter().zip(cs).all(|(g, c)| *g <= *c + 1e-9));
        assert!(cs.iter().cloned().fold(0.0, f64::max) > 900.0);
        assert!(s.get(COL_WIND_SPEED).unwrap().iter().all(|v| *v >= 0.0));
        assert!(
            s.get(COL_WIND_DIR)
                .unwrap()
                .iter()
                .all(|v| (0.0..=360.0).contains(v))
        );
    }
}

#[test]
fn malformed_nsrdb_years_name_file_line_and_column() {
    let dir = super::common::tmp_dir("nsrdb_bad");
    let good = std::fs::read_to_string(data_file("solar/test_read_psm4.csv")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    // A missing clear-sky column: the header line (3) is named.
    let p = dir.join("no_clearsky.csv");
    let renamed = lines[2].replace("Clearsky GHI", "Clearsky GHX");
    let text = [lines[0], lines[1], renamed.as_str()]
        .iter()
        .chain(lines[3..40].iter())
        .copied()
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&p, text).unwrap();
    let e = data::read_nsrdb_year(&p, None).unwrap_err();
    assert_eq!(e.kind, K::MissingColumn, "{e}");
    assert!(e.to_string().contains("Clearsky GHI"), "{e}");
    assert_eq!(e.path.as_deref(), Some(p.as_path()));
    // A clear-sky value out of range on file line 10 (row 7 of the data).
    let p = dir.join("bad_value.csv");
    let header: Vec<&str> = lines[2].split(',').collect();
    let c = header.iter().position(|h| *h == "Clearsky DNI").unwrap();
    let mut rows: Vec<String> = lines[..40].iter().map(|l| l.to_string()).collect();
    let mut cells: Vec<String> = rows[9].split(',').map(str::to_string).collect();
    cells[c] = "99999".into();
    rows[9] = cells.join(",");
    std::fs::write(&p, rows.join("\n")).unwrap();
    let e = data::read_nsrdb_year(&p, None).unwrap_err();
    assert_error(&e, K::OutOfRange, &p, Some(10), Some("Clearsky DNI"));
    // A missing row (line 12 dropped): the row after the gap, now on line 12, is named.
    let p = dir.join("gap.csv");
    let mut rows: Vec<String> = lines[..40].iter().map(|l| l.to_string()).collect();
    rows.remove(11);
    std::fs::write(&p, rows.join("\n")).unwrap();
    let e = data::read_nsrdb_year(&p, None).unwrap_err();
    assert_error(&e, K::Gap, &p, Some(12), Some("Year..Minute"));
    // A month 13 on line 5.
    let p = dir.join("bad_month.csv");
    let mut rows: Vec<String> = lines[..40].iter().map(|l| l.to_string()).collect();
    rows[4] = rows[4].replacen("2023,1,", "2023,13,", 1);
    std::fs::write(&p, rows.join("\n")).unwrap();
    let e = data::read_nsrdb_year(&p, None).unwrap_err();
    assert_error(&e, K::BadTimestamp, &p, Some(5), Some("Month"));
}

#[test]
fn midc_minutes_read_and_malformed_ones_are_located() {
    let p = data_file("solar/midc_20181014.txt");
    let s = data::read_midc(&p, "Global PSP").unwrap();
    assert_eq!(s.t_unix_s.len(), 1_440);
    assert_eq!(s.median_step_s(), 60.0);
    // 00:00 MST on 14 October 2018 is 07:00Z.
    assert_eq!(s.t_unix_s[0], 1_539_500_400.0);
    let ghi = s.get(COL_GHI).unwrap();
    assert!(ghi.iter().all(|g| *g >= 0.0), "night offsets clamped");
    assert!(ghi.iter().cloned().fold(0.0, f64::max) > 500.0);

    let dir = super::common::tmp_dir("midc_bad");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = text.lines().take(30).map(str::to_string).collect();
    lines[7] = lines[7].replacen("10/14/2018,00:06", "10/14/2018,00:61", 1);
    let bad_clock = dir.join("clock.txt");
    std::fs::write(&bad_clock, lines.join("\n")).unwrap();
    let e = data::read_midc(&bad_clock, "Global PSP").unwrap_err();
    assert_error(&e, K::BadTimestamp, &bad_clock, Some(8), Some("MST"));
    let e = data::read_midc(&p, "Direct Normal").unwrap_err();
    assert_eq!(e.kind, K::MissingColumn, "{e}");
}

#[test]
fn bsrn_months_read_and_malformed_ones_are_located() {
    let p = data_file("solar/bsrn-lr0100-pay0616.dat");
    let m = data::read_bsrn_lr0100(&p).unwrap();
    assert_eq!(m.t_unix_s.len(), 30 * 1440);
    // Payerne: 46.815 N 6.944 E, 491 m; June 2016 from 00:00Z on the 1st.
    assert!((m.latitude_deg - 46.815).abs() < 1e-9 && (m.longitude_deg - 6.944).abs() < 1e-9);
    assert_eq!(m.elevation_m, 491.0);
    assert_eq!(m.t_unix_s[0], 1_464_739_200.0);
    assert!(
        m.ghi_w_m2
            .iter()
            .filter(|g| g.is_finite())
            .all(|g| *g >= 0.0)
    );
    assert!(
        m.ghi_w_m2
            .iter()
            .cloned()
            .filter(|g| g.is_finite())
            .fold(0.0, f64::max)
            > 800.0
    );

    let dir = super::common::tmp_dir("bsrn_bad");
    let text = std::fs::read_to_string(&p).unwrap();
    let start = text.lines().position(|l| l == "*U0100").unwrap();
    let mut lines: Vec<String> = text.lines().take(start + 41).map(str::to_string).collect();
    // A GHI of 5000 W/m2 on the 11th minute's first line.
    let l = start + 1 + 20;
    lines[l] = lines[l].replacen("      0   ", "   5000   ", 1);
    let bad = dir.join("ghi.dat");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let e = data::read_bsrn_lr0100(&bad).unwrap_err();
    assert_error(&e, K::OutOfRange, &bad, Some(l + 1), Some("GHI"));
}
