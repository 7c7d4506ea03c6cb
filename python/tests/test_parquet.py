"""Parquet traces (`--trace-format parquet`): pandas and polars read them, with the CSV's columns
and values and the declared types."""

import numpy as np
import pandas as pd
import polars as pl

# Wall-clock measurements: they differ between the two runs the test compares.
TIMING = ["solve_time_us", "compute_us"]


def test_parquet_traces_match_the_csv_in_pandas_and_polars(hwb_cli, tmp_path):
    traces = {}
    for fmt in ["csv", "parquet"]:
        out = tmp_path / fmt
        r = hwb_cli("run", "paper_discharging", "--trace-format", fmt, "--out", out)
        assert r.returncode == 0, r.stderr
        traces[fmt] = out / "paper_discharging" / "run" / "traces"
    names = sorted(p.stem for p in traces["csv"].glob("*.csv"))
    assert len(names) >= 5
    assert names == sorted(p.stem for p in traces["parquet"].glob("*.parquet"))
    for name in names:
        # round_trip: pandas' default CSV float parser is not exact in the last digit.
        a = pd.read_csv(traces["csv"] / f"{name}.csv", float_precision="round_trip")
        b = pd.read_parquet(traces["parquet"] / f"{name}.parquet")
        assert list(a.columns) == list(b.columns), name
        assert len(a) == len(b) > 1000, name
        # Declared types: numbers float64 (NaN where the CSV cell is empty), counts and flags
        # int64, labels strings; CSV's inference may call a whole-number column int64 or an
        # empty label column float64, so values are compared, not dtypes.
        for c in b.columns:
            assert b[c].dtype in (np.float64, np.int64, object), (name, c, b[c].dtype)
        assert b["decided"].dtype == np.int64 and b["status"].dtype == object
        assert b["t_s"].dtype == np.float64
        pd.testing.assert_frame_equal(
            a.drop(columns=TIMING), b.drop(columns=TIMING), check_dtype=False, check_exact=True
        )
        c = pl.read_parquet(traces["parquet"] / f"{name}.parquet")
        assert c.columns == list(b.columns)
        assert c.schema["status"] == pl.String and c.schema["decided"] == pl.Int64
        pd.testing.assert_frame_equal(c.to_pandas(), b, check_exact=True)


def test_plot_redraws_a_report_from_parquet_traces(hwb_cli, tmp_path):
    r = hwb_cli("compare", "paper_charging_1h", "--trace-format", "parquet", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    report = tmp_path / "paper_charging_1h"
    assert sorted(p.suffix for p in (report / "traces").iterdir()) == [".parquet"] * 3
    before = {p.name: p.read_bytes() for p in (report / "figures").glob("*.png")}
    r = hwb_cli("plot", report)
    assert r.returncode == 0, r.stderr
    after = {p.name: p.read_bytes() for p in (report / "figures").glob("*.png")}
    assert before.keys() == after.keys() and len(after) > 10
    # Redrawn from the files, every figure is the one the run drew.
    assert before == after


def test_a_trace_in_the_other_format_is_not_left_stale(hwb_cli, tmp_path):
    # CSV first, then Parquet into the same --out: `hwb plot` must not find the old CSV.
    for fmt in ["csv", "parquet"]:
        r = hwb_cli("compare", "tiny", "--trace-format", fmt, "--out", tmp_path)
        assert r.returncode == 0, r.stderr
    traces = sorted(p.name for p in (tmp_path / "tiny" / "traces").iterdir())
    assert traces and all(t.endswith(".parquet") for t in traces), traces
