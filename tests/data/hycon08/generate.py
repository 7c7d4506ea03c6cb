"""Golden single-step records of hycon 0.8's HybridSupervisoryControllerGeneric.

Drives hycon's own Hercules interface (`HerculesInterface`) and the Generic supervisor over a
WindFarmPowerTrackingController, a SolarPassthroughController and a BatteryPassthroughController
on a 3-turbine wind farm, a 20 MW solar farm and a 10 MW / 20 MWh battery, for random plant
states: measured turbine, solar and battery powers, SOC (a quarter of them within 0.012 of the
maximum), a plant power reference (absent in a fifth, below zero in a seventh), an
interconnect limit (absent in half),
grid charging on or off, and two curtailment orders. Each record holds the inputs and hycon's
set points (per turbine and summed). hwb's test (`tests/it/hycon_generic.rs`) feeds the same
states to `hwb decide` and compares after hwb's documented rating clip.

Run: python -m venv v && v/bin/pip install hycon==0.8 && v/bin/python generate.py > records.json
"""

import json
import sys

import numpy as np
from importlib.metadata import version

from hycon.controllers import (
    BatteryPassthroughController,
    HybridSupervisoryControllerGeneric,
    SolarPassthroughController,
    WindFarmPowerTrackingController,
)
from hycon.interfaces import HerculesInterface

N_RECORDS = 40
SEED = 20261218
N_TURBINES = 3
WIND_CAPACITY_KW = 15000.0
SOLAR_CAPACITY_KW = 20000.0
BATTERY_RATE_KW = 10000.0
BATTERY_ENERGY_KWH = 20000.0
SOC_MAX = 0.9
SOC_MIN = 0.1
COMPONENTS = ["wind_farm", "solar_farm", "battery"]
ORDERS = {"default": None, "wind_first": [0, 1, 2]}


def h_dict_for(limit, grid, reference, turbines, solar, battery, soc):
    plant = {} if limit is None else {"interconnect_limit": limit}
    h = {
        "dt": 1.0,
        "time": 0.0,
        "plant": plant,
        "component_names": COMPONENTS,
        "wind_farm": {
            "component_type": "WindFarm",
            "capacity": WIND_CAPACITY_KW,
            "n_turbines": N_TURBINES,
            "power": float(sum(turbines)),
            "turbine_powers": [float(t) for t in turbines],
            "wind_direction_mean": 270.0,
        },
        "solar_farm": {
            "component_type": "SolarPySAMPVWatts",
            "capacity": SOLAR_CAPACITY_KW,
            "power": float(solar),
        },
        "battery": {
            "component_type": "BatterySimple",
            "size": BATTERY_RATE_KW,
            "energy_capacity": BATTERY_ENERGY_KWH,
            "charge_rate": BATTERY_RATE_KW,
            "discharge_rate": BATTERY_RATE_KW,
            "allow_grid_power_consumption": grid,
            "max_SOC": SOC_MAX,
            "min_SOC": SOC_MIN,
            "power": float(battery),
            "soc": float(soc),
        },
        "external_signals": {} if reference is None else {"plant_power_reference": reference},
    }
    return h


def step(h, order):
    interface = HerculesInterface(h)
    controllers = [
        WindFarmPowerTrackingController(interface, "wind_farm"),
        SolarPassthroughController(interface, "solar_farm"),
        BatteryPassthroughController(interface, "battery"),
    ]
    params = {"component_controllers": controllers}
    if order is not None:
        params["curtailment_order"] = order
    sup = HybridSupervisoryControllerGeneric(interface, controller_parameters=params)
    out = sup.step(h)
    return out


def finite_or_none(x):
    """hycon sends +inf set points when nothing bounds the reference; JSON has no infinity."""
    x = float(x)
    return None if np.isinf(x) else x


def main():
    rng = np.random.default_rng(SEED)
    records = []
    for i in range(N_RECORDS):
        turbines = rng.uniform(0.0, 5000.0, N_TURBINES)
        solar = rng.uniform(0.0, SOLAR_CAPACITY_KW)
        battery = rng.uniform(-BATTERY_RATE_KW, BATTERY_RATE_KW)
        soc = SOC_MAX - rng.uniform(0.0, 0.012) if rng.uniform() < 0.25 else rng.uniform(0.1, 0.9)
        reference = None if rng.uniform() < 0.2 else float(rng.uniform(0.0, 40000.0))
        limit = None if rng.uniform() < 0.5 else float(rng.uniform(10000.0, 40000.0))
        # Every seventh a reference below zero (import): grid charging makes the difference.
        if i % 7 == 6:
            reference = -float(rng.uniform(0.0, 10000.0))
        # Every fourth record with both: the limit binds.
        if i % 4 == 3:
            limit = float(rng.uniform(5000.0, 20000.0))
            reference = limit + float(rng.uniform(1000.0, 20000.0))
        grid = bool(rng.uniform() < 0.5)
        order_name = "wind_first" if i % 5 == 4 else "default"
        h = h_dict_for(limit, grid, reference, turbines, solar, battery, soc)
        out = step(h, ORDERS[order_name])
        sp_turbines = [finite_or_none(x) for x in out["wind_farm"]["turbine_power_setpoints"]]
        records.append(
            {
                "interconnect_limit_kw": limit,
                "allow_grid_charging": grid,
                "curtailment_order": order_name,
                "demand_kw": reference,
                "turbine_powers_kw": [float(t) for t in turbines],
                "wind_kw": float(sum(turbines)),
                "solar_kw": float(solar),
                "battery_kw": float(battery),
                "soc": float(soc),
                "hycon": {
                    "turbine_setpoints_kw": sp_turbines,
                    "wind_setpoint_kw": finite_or_none(
                        sum(out["wind_farm"]["turbine_power_setpoints"])
                    ),
                    "solar_setpoint_kw": finite_or_none(out["solar_farm"]["power_setpoint"]),
                    "battery_setpoint_kw": finite_or_none(out["battery"]["power_setpoint"]),
                },
            }
        )
    doc = {
        "provenance": {
            "generator": "tests/data/hycon08/generate.py",
            "hycon": version("hycon"),
            "numpy": version("numpy"),
            "python": sys.version.split()[0],
            "seed": SEED,
            "plant": {
                "n_turbines": N_TURBINES,
                "wind_capacity_kw": WIND_CAPACITY_KW,
                "solar_capacity_kw": SOLAR_CAPACITY_KW,
                "battery_rate_kw": BATTERY_RATE_KW,
                "battery_energy_kwh": BATTERY_ENERGY_KWH,
                "soc_max": SOC_MAX,
                "soc_min": SOC_MIN,
            },
            "sign": "battery + discharging (Hercules' plant level, as hwb)",
            "none_means": "demand_kw null: no plant_power_reference; interconnect_limit_kw null: "
            "no limit; a null set point: hycon sent +inf (nothing bounds the reference)",
        },
        "records": records,
    }
    print(json.dumps(doc, indent=1, allow_nan=False))


if __name__ == "__main__":
    main()
