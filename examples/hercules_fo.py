"""hwb's feedback-optimization supervisor inside a Hercules 2.2 closed loop.

Adapt: point HERCULES_INPUT at your Hercules input (its plant, wind_farm, solar_farm and battery
sections become an hwb scenario), and edit SUPERVISOR (any hwb [[supervisor]] entry: fo,
rule_based, dispatch, fo_switching). Run from the folder of your Hercules input:

    python examples/hercules_fo.py [HERCULES_INPUT] [--cross-check] [--timing]

--cross-check  also runs the same plant in hwb's own models under the same supervisor and prints
               the per-step agreement (RMS and max difference, % of each rating);
--timing       also runs hycon 0.8's HybridSupervisoryControllerGeneric on the same loop and
               prints the per-step cost of each controller (FFI and dict conversion included).

Default input: tests/data/hercules/hercules_input.yaml of the hwb repository (3 x NREL 5 MW,
20 MW PV on SRRL irradiance, 10 MW / 20 MWh battery, 15 min at 1 s).
"""

import os
import sys
import time

import numpy as np

import hwb
import hwb.hercules

SUPERVISOR = """
[[supervisor]]
name = "fo"
[supervisor.fo]
mode = "charging"      # surplus charges the battery (use fo_switching to choose the mode)
eta = 0.95
beta = 0.5             # dt * eta * beta = 0.48 <= 1 at Hercules' 1-s step
qr = 0.3               # dt * eta * qr * n_free = 0.57 < 2: no discrete oscillation
qb = 20.0
"""

# FO choosing its battery mode (the hysteresis rule, 5-min minimum dwell): a fixed charging mode
# cannot discharge when the reference rises above what wind and sun give.
FO_SWITCHING = """
[[supervisor]]
name = "fo_switching"
[supervisor.fo_switching]
selector = "hysteresis"
eta = 0.95
beta = 0.5
qr = 0.3
qb_charging = 20.0
qb_discharging = 30.0
"""

RULE = """
[[supervisor]]
name = "rule"
[supervisor.rule_based]
variant = "generic"
"""


def run_hercules(path, controller_factory):
    from hercules.hercules_model import HerculesModel
    from hercules.hercules_output import HerculesOutput

    hmodel = HerculesModel(path)
    ctl = controller_factory(hmodel.h_dict)
    hmodel.assign_controller(ctl)
    t0 = time.perf_counter()
    hmodel.run()
    wall = time.perf_counter() - t0
    df = HerculesOutput(os.path.join(hmodel.h_dict.get("output_dir", "outputs"), "hercules_output.h5")).df
    return ctl, df, wall


class Timed:
    """Times each step of a Hercules controller."""

    def __init__(self, c):
        self.c, self.t = c, []

    def step(self, h):
        t0 = time.perf_counter()
        out = self.c.step(h)
        self.t.append(time.perf_counter() - t0)
        return out


def hycon_generic(h_dict):
    from hycon.controllers import (
        BatteryPassthroughController,
        HybridSupervisoryControllerGeneric,
        SolarPassthroughController,
        WindFarmPowerTrackingController,
    )
    from hycon.interfaces import HerculesInterface

    itf = HerculesInterface(h_dict)
    comps = [
        WindFarmPowerTrackingController(itf, "wind_farm"),
        SolarPassthroughController(itf, "solar_farm"),
        BatteryPassthroughController(itf, "battery"),
    ]
    return Timed(HybridSupervisoryControllerGeneric(itf, controller_parameters={"component_controllers": comps}))


def agreement(df, ctl):
    """hwb's own plant under the same supervisor on the same inputs, step by step."""
    tr = hwb.run(ctl.scenario, [ctl.supervisor.name])[ctl.supervisor.name]["trace"]
    n = min(len(df), len(tr["t_s"]))
    rows = []
    for label, hk, wk, rating in (
        ("plant output", "plant.power", "plant_kw", None),
        ("wind farm", "wind_farm.power", "wind_kw", "wind"),
        ("solar farm", "solar_farm.power", "solar_kw", "solar"),
        ("battery", "battery.power", "battery_kw", "battery"),
        ("SOC", "battery.soc", "soc", "soc"),
    ):
        a = df[hk].to_numpy(dtype=float)[:n]
        x = np.asarray(tr[wk], dtype=float)[:n]
        d = a - x
        rows.append((label, float(np.sqrt(np.mean(d * d))), float(np.max(np.abs(d))), rating))
    return rows


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    here = os.path.dirname(os.path.abspath(__file__))
    if args:
        path = args[0]
    else:
        # The repository's inputs, copied: Hercules writes its outputs/ beside its input.
        import shutil
        import tempfile

        work = os.path.join(tempfile.mkdtemp(prefix="hwb_hercules_fo_"), "hercules")
        shutil.copytree(os.path.join(here, "..", "tests", "data", "hercules"), work)
        path = os.path.join(work, "hercules_input.yaml")
    os.chdir(os.path.dirname(os.path.abspath(path)))
    path = os.path.basename(path)
    ctl = None
    for sup in (SUPERVISOR, FO_SWITCHING):
        c, df, wall = run_hercules(path, lambda h: hwb.hercules.Controller(h, sup))
        ctl = ctl or c
        ref = df["external_signals.plant_power_reference"].to_numpy(dtype=float)
        err = df["plant.power"].to_numpy(dtype=float) - ref
        print(
            f"hwb {c.supervisor.name} in Hercules: {len(df)} steps in {wall:.2f} s; "
            f"tracking RMSE {np.sqrt(np.mean(err * err)):.0f} kW"
        )
    if "--cross-check" in argv:
        for sup, label in ((SUPERVISOR, "fo"), (RULE, "rule (Generic)")):
            c, d, _ = run_hercules(path, lambda h: hwb.hercules.Controller(h, sup))
            print(f"\n{label}: Hercules plant vs hwb's plant, same supervisor and inputs")
            for name, rms, mx, _ in agreement(d, c):
                print(f"  {name:13s} RMS {rms:9.3f}  max {mx:9.3f}")
    if "--timing" in argv:
        t_hwb = np.asarray(ctl.step_times_s)
        h, _, wall_h = run_hercules(path, hycon_generic)
        t_hy = np.asarray(h.t)
        for name, t in (("hwb FO (hwb.hercules.Controller)", t_hwb), ("hycon 0.8 Generic", t_hy)):
            q = np.percentile(t * 1e6, [25, 50, 75])
            print(f"{name:34s} per step: median {q[1]:7.1f} us (IQR {q[0]:.1f}-{q[2]:.1f}), {len(t)} steps")


if __name__ == "__main__":
    main(sys.argv[1:])
