"""hwb's supervisors inside Hercules 2.2 (hwb.hercules.Controller), and the closed-loop
cross-check of hwb's own plant against Hercules' (FLORIS wakes, PVWatts, BatterySimple)."""

import numpy as np
import pytest

import hwb
import hwb.hercules

hercules_model = pytest.importorskip("hercules.hercules_model")
from hercules.hercules_output import HerculesOutput  # noqa: E402

FO = """
[[supervisor]]
name = "fo"
[supervisor.fo]
mode = "charging"
eta = 0.95
beta = 0.5
qr = 0.3
qb = 20.0
"""

GENERIC = """
[[supervisor]]
name = "rule"
[supervisor.rule_based]
variant = "generic"
"""


def closed_loop(supervisor):
    hm = hercules_model.HerculesModel("hercules_input.yaml")
    ctl = hwb.hercules.Controller(hm.h_dict, supervisor)
    hm.assign_controller(ctl)
    hm.run()
    return ctl, HerculesOutput("outputs/hercules_output.h5").df


def test_the_scenario_is_the_hercules_plant(hercules_dir):
    hm = hercules_model.HerculesModel("hercules_input.yaml")
    ctl = hwb.hercules.Controller(hm.h_dict, FO)
    text = ctl.scenario_toml()
    for line in (
        "n_turbines = 3",
        "rating_kw = 15000.0",
        "capacity_dc_kw = 20000.0",
        'array_type = "single_axis_backtracking"',
        "charge_rate_kw = 10000.0",
        "energy_kwh = 20000.0",
        "allow_grid_charging = false",
        "interconnect_limit_kw = 40000.0",
        "filter_tau_s = 12.0",
        "duration_s = 900.0",
    ):
        assert line in text, line
    assert ctl.scenario.n_steps == 900


@pytest.mark.parametrize("supervisor", [FO, GENERIC], ids=["fo", "generic"])
def test_a_closed_loop_runs_and_hwbs_plant_agrees(hercules_dir, supervisor):
    ctl, df = closed_loop(supervisor)
    assert len(df) == 901 and len(ctl.step_times_s) == 901
    b = df["battery.power"].to_numpy(dtype=float)
    soc = df["battery.soc"].to_numpy(dtype=float)
    assert np.all(np.abs(b) <= 10_000.0 + 1e-3)
    assert np.all((soc >= 0.1 - 1e-6) & (soc <= 0.9 + 1e-6))
    sp = df[[c for c in df.columns if c.startswith("wind_farm.turbine_power_setpoints")]].to_numpy(dtype=float)
    assert sp.shape[1] == 3 and np.all(np.isfinite(sp)) and np.all(sp >= 0.0)
    # The same supervisor on hwb's own plant, same inputs: agreement as measured and explained
    # in the README (wind: the wake's block timing; the battery follows; solar: interpolation),
    # with a margin of about half again.
    tr = hwb.run(ctl.scenario, [ctl.supervisor.name])[ctl.supervisor.name]["trace"]
    n = 900
    rms = lambda a, x: float(np.sqrt(np.mean((a - x) ** 2)))  # noqa: E731
    solar = rms(df["solar_farm.power"].to_numpy(dtype=float)[:n], tr["solar_kw"][:n])
    soc_d = float(np.max(np.abs(soc[:n] - tr["soc"][:n])))
    wind = rms(df["wind_farm.power"].to_numpy(dtype=float)[:n], tr["wind_kw"][:n])
    plant = rms(df["plant.power"].to_numpy(dtype=float)[:n], tr["plant_kw"][:n])
    assert solar < 0.01 * 20_000.0, solar
    assert soc_d < 0.005, soc_d
    assert wind < 0.035 * 15_000.0, wind
    assert plant < 0.015 * 45_000.0, plant
    # The wind farm's means agree within 0.8 % (README); the wake model is FLORIS's own.
    hw, sw = df["wind_farm.power"].to_numpy(dtype=float)[:n].mean(), float(np.mean(tr["wind_kw"][:n]))
    assert abs(hw - sw) < 0.015 * hw, (hw, sw)


DISPATCH = """
[[supervisor]]
name = "dispatch"
[supervisor.dispatch]
period_s = 60.0
interpolate = true
trim_soc_s = 600.0
"""

MILP = """
[[supervisor]]
name = "milp"
[supervisor.fo_switching]
selector = "milp"
eta = 0.95
beta = 0.5
qr = 0.3
qb_charging = 20.0
qb_discharging = 30.0
"""


@pytest.mark.parametrize("supervisor", [DISPATCH, MILP], ids=["dispatch", "fo_switching_milp"])
def test_planners_run_inside_hercules_on_its_own_weather(hercules_dir, supervisor):
    # A planner's forecast is the weather of Hercules' own input files (perfect forecast): it
    # plans, re-plans and keeps the plant within its limits; both track the 15-30 MW reference
    # better than FO held in one mode can (7.2 MW RMSE, README).
    ctl, df = closed_loop(supervisor)
    assert len(ctl.step_times_s) == 901
    soc = df["battery.soc"].to_numpy(dtype=float)
    assert np.all((soc >= 0.1 - 1e-6) & (soc <= 0.9 + 1e-6))
    err = df["plant.power"].to_numpy(dtype=float) - df["external_signals.plant_power_reference"].to_numpy(dtype=float)
    assert float(np.sqrt(np.mean(err * err))) < 3000.0


def test_a_hercules_input_hwb_cannot_read_is_an_hwb_error(hercules_dir):
    import copy

    hm = hercules_model.HerculesModel("hercules_input.yaml")
    cases = [
        lambda h: h["battery"].__setitem__("allow_grid_power_consumption", "False"),
        lambda h: h["plant"].__setitem__("interconnect_limit", float("nan")),
        lambda h: h["solar_farm"].__setitem__("solar_input_filename", "nope.ftr"),
        lambda h: h["wind_farm"].__setitem__("turbine_file_name", "nope.yaml"),
        lambda h: h.pop("dt"),
        lambda h: h["battery"].__setitem__("energy_capacity", "abc"),
    ]
    for change in cases:
        h = copy.deepcopy(hm.h_dict)
        change(h)
        with pytest.raises(hwb.HwbError):
            hwb.hercules.Controller(h, FO)
    # A value cannot open a table of its own in the generated scenario.
    with pytest.raises(hwb.HwbError):
        hwb.hercules.Controller(hm.h_dict, FO, wind={"distribution": 'x"\n[battery]\nenergy_kwh = 1.0\n#'})
    ctl = hwb.hercules.Controller(hm.h_dict, FO)
    h = copy.deepcopy(hm.h_dict)
    del h["battery"]["soc"]
    h["time"], h["step"] = 0.0, 0
    with pytest.raises(hwb.HwbError):
        ctl.step(h)
