"""hwb from Python: scenarios, runs, compare, supervisors stepped in memory, errors."""

import json

import numpy as np
import pytest

import hwb


def test_run_gives_the_clis_metrics_bit_for_bit(root, hwb_cli, tmp_path):
    # The same scenario through the CLI and through hwb.run: metrics.json's numbers and the
    # returned dict's are the same floats (both are serde_json's shortest round-trip text of
    # the same f64, and the runs are deterministic).
    for name in ("tiny", "paper_discharging"):
        path = root / "scenarios" / f"{name}.toml"
        p = hwb_cli("run", path, "--no-trace", "--out", tmp_path)
        assert p.returncode == 0, p.stderr
        cli = json.loads((tmp_path / name / "run" / "metrics.json").read_text())["supervisors"]
        py = hwb.run(hwb.Scenario.load(str(path)), trace=False)
        assert list(py) == list(cli)
        # Every metric but the supervisor's compute times (wall-clock, never the same twice).
        timing = lambda m: {k: v for k, v in m.items() if not k.startswith("compute_")}  # noqa: E731
        for sup, m in py.items():
            assert timing(m["metrics"]) == timing(cli[sup]), sup
            assert len(timing(m["metrics"])) > 30
            assert m["trace"] is None


def test_a_trace_is_numpy_columns_named_as_the_csv(root, hwb_cli, tmp_path):
    path = root / "scenarios" / "tiny.toml"
    r = hwb.run(hwb.Scenario.load(str(path)))["rule"]
    tr = r["trace"]
    assert isinstance(tr["plant_kw"], np.ndarray) and tr["plant_kw"].dtype == np.float64
    assert len(tr["t_s"]) == r["steps"] == 240
    assert tr["status"][0] == "ok"
    p = hwb_cli("run", path, "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    lines = (tmp_path / "tiny" / "run" / "traces" / "rule.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header == list(tr)
    row = lines[17].split(",")
    for k, cell in zip(header, row):
        v = tr[k][16]
        if k in ("solve_time_us", "compute_us"):
            continue  # wall-clock
        if isinstance(v, str):
            assert v == cell, k
        elif cell == "":
            assert np.isnan(v), k
        else:
            assert v == float(cell), k
    df = hwb.to_pandas(tr)
    assert df.shape[0] == 240 and "soc" in df.columns


def test_compare_writes_the_clis_report(root, tmp_path):
    sc = hwb.Scenario.load(str(root / "scenarios" / "tiny.toml"))
    out = hwb.compare(sc, str(tmp_path))
    for f in ("metrics.json", "metrics.csv", "summary.md", "report.json", "traces/rule.csv"):
        assert (tmp_path / "tiny" / f).exists(), f
    assert out == str(tmp_path / "tiny")
    assert any((tmp_path / "tiny" / "figures").glob("*.png"))


OBS = {
    "t_s": 0.0,
    "demand_kw": 6000.0,
    "wind_kw": 5000.0,
    "solar_kw": 3000.0,
    "battery_kw": 0.0,
    "soc": 0.5,
    "wind_speed_mps": 9.0,
    "wind_dir_deg": 270.0,
    "ghi_w_m2": 800.0,
    "dni_w_m2": 700.0,
    "dhi_w_m2": 100.0,
    "air_temp_c": 25.0,
}


def test_a_supervisor_steps_as_decide_does_and_keeps_its_state(root, hwb_cli, tmp_path):
    path = root / "scenarios" / "tiny.toml"
    sc = hwb.Scenario.load(str(path))
    sup = hwb.Supervisor(sc, "rule")
    first = sup.step(OBS)
    # `hwb decide` on the same observation gives the same decision and state.
    (tmp_path / "obs.json").write_text(json.dumps(OBS))
    p = hwb_cli("decide", path, "-s", "rule", "--observation", tmp_path / "obs.json")
    assert p.returncode == 0, p.stderr
    cli = json.loads(p.stdout)
    assert first == cli
    # The second step in memory equals decide from the first step's saved state.
    obs2 = dict(OBS, t_s=1.0, wind_kw=5200.0)
    second = sup.step(obs2)
    (tmp_path / "st.json").write_text(json.dumps(first["state"]))
    (tmp_path / "obs2.json").write_text(json.dumps(obs2))
    p = hwb_cli(
        "decide", path, "-s", "rule", "--observation", tmp_path / "obs2.json", "--state", tmp_path / "st.json"
    )
    assert p.returncode == 0, p.stderr
    assert second == json.loads(p.stdout)
    # A saved state loads back; the fast path gives the same set points.
    other = hwb.Supervisor(sc, "rule")
    other.load_state(first["state"])
    sp, comp, status = other.step_values(**obs2)
    assert status == "ok"
    assert comp == (second["components"]["wind_kw"], second["components"]["solar_kw"], second["components"]["battery_kw"])
    assert sp[0] == second["decision"]["set_points"]["wind_to_load_kw"]


def test_errors_are_exceptions_naming_file_line_and_field(root, tmp_path):
    with pytest.raises(hwb.HwbError) as e:
        hwb.Scenario.from_toml("name = 3\n", str(tmp_path / "x.toml"))
    assert e.value.line == 1 and e.value.field == "name" and "x.toml:1" in str(e.value)
    with pytest.raises(hwb.HwbError) as e:
        hwb.Scenario.load(str(root / "tests" / "data" / "bad" / "scenarios" / "unknown_key.toml"))
    assert e.value.kind == "UnknownKey" and e.value.line == 27
    sc = hwb.Scenario.load(str(root / "scenarios" / "tiny.toml"))
    with pytest.raises(hwb.HwbError):
        hwb.Supervisor(sc, "nobody")
    sup = hwb.Supervisor(sc, "rule")
    for bad in ({**OBS, "soc": 7.0}, {**OBS, "t_s": "x"}, {**OBS, "wind_kw": float("nan")}, {"t_s": 0.0}, [1, 2]):
        with pytest.raises(hwb.HwbError):
            sup.step(bad)
    with pytest.raises(hwb.HwbError) as e:
        sup.step({k: v for k, v in OBS.items() if k != "wind_kw"})
    assert e.value.field == "wind_kw"
    with pytest.raises(hwb.HwbError):
        sup.load_state({"kind": "fo", "supervisor": "rule", "state": {}})
    with pytest.raises(hwb.HwbError):
        sup.step_values(**{**OBS, "air_temp_c": float("inf")})
    # A bool is refused with the field named, by the wrapper and by the native method alike.
    for step in (sup.step_values, sup._native.step_values):
        with pytest.raises(hwb.HwbError) as e:
            step(**{**OBS, "soc": True})
        assert e.value.field == "soc", e.value


def test_a_supervisor_steps_from_any_thread_forward_in_time_and_errors_pickle(root):
    import pickle
    import threading

    sc = hwb.Scenario.load(str(root / "scenarios" / "tiny.toml"))
    sup = hwb.Supervisor(sc, "rule")
    out = []
    # Hercules may run its loop on another thread than the one that built the controller.
    t = threading.Thread(target=lambda: out.append(sup.step(OBS)))
    t.start()
    t.join()
    assert out and out[0]["decision"]["status"] == "ok"
    with pytest.raises(hwb.HwbError) as e:
        sup.step({**OBS, "t_s": -1.0 + 0.5})
    assert e.value.field == "t_s"
    for bad in ("0.5", True, 10**400):
        with pytest.raises(hwb.HwbError):
            sup.step({**OBS, "t_s": 1.0, "soc": bad})
    err = pickle.loads(pickle.dumps(hwb.HwbError("a message")))
    assert isinstance(err, hwb.HwbError) and str(err) == "a message"
    assert hwb.run(sc, []) == {} and list(hwb.run(sc, "rule", trace=False)) == ["rule"]
    with pytest.raises(hwb.HwbError):
        hwb.run(sc, ["rule", "rule"])


def test_from_toml_has_a_scenario_files_cap():
    with pytest.raises(hwb.HwbError):
        hwb.Scenario.from_toml("#" * (5 << 20))


def test_metric_definitions_name_every_metric_a_run_returns(root):
    # One list of definitions: every metric in a run's dict is defined, with its unit and
    # direction, and the definitions the table shows carry their header.
    defs = {d["name"]: d for d in hwb.metric_definitions()}
    assert defs["rmse_kw"]["unit"] == "kW" and defs["rmse_kw"]["better"] == "lower"
    assert defs["pjm_score"]["better"] == "higher"
    assert defs["rmse_kw"]["table"] == {"always": "RMSE kW"}
    out = hwb.run(hwb.Scenario.load(str(root / "scenarios" / "paper_discharging.toml")), trace=False)
    for sup in out.values():
        names = set(sup["metrics"]) - {"pjm_base"}
        assert names and names <= set(defs), names - set(defs)


def test_a_trace_has_the_columns_of_the_schema_in_order(root):
    # The Rust schema is the one list: the returned trace's fixed columns are its names, in
    # order, numbers as float64 arrays and labels as lists.
    schema = hwb.trace_schema()
    assert schema[0] == {"name": "t_s", "unit": "s", "kind": "num", "nullable": False}
    out = hwb.run(hwb.Scenario.load(str(root / "scenarios" / "tiny.toml")), trace=True)
    trace = next(iter(out.values()))["trace"]
    names = [c["name"] for c in schema]
    assert list(trace)[: len(names)] == names
    for c in schema:
        col = trace[c["name"]]
        assert isinstance(col, list) if c["kind"] == "text" else col.dtype == np.float64, c
    assert hwb.OBSERVATION_KEYS[0] == "t_s" and "interconnect_limit_kw" in hwb.OBSERVATION_KEYS
