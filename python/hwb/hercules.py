"""hwb's supervisors inside Hercules 2.2 (NREL's hybrid-plant co-simulation, ``nlr-hercules``).

``Controller`` has the interface ``HerculesModel.assign_controller`` expects: Hercules calls
``controller.step(h_dict)`` once per step, before its plant steps, and reads the set points
back from the returned dict::

    from hercules.hercules_model import HerculesModel
    import hwb.hercules
    hmodel = HerculesModel("hercules_input.yaml")
    ctl = hwb.hercules.Controller(hmodel.h_dict, SUPERVISOR_TOML)   # an hwb [[supervisor]]
    hmodel.assign_controller(ctl)
    hmodel.run()

The plant (its ``plant``, ``wind_farm``, ``solar_farm`` and ``battery`` sections) becomes an hwb
scenario (:meth:`Controller.scenario_toml` shows it), and each step's measurements an hwb
observation. The mapping, field by field (Hercules 2.2 names; the controller at step k sees
the outputs of step k-1, Hercules' own order):

============================  ==============================================================
hwb observation               Hercules ``h_dict``
============================  ==============================================================
``t_s``                       ``time`` (s after ``starttime_utc``)
``demand_kw``                 ``external_signals["plant_power_reference"]`` (absent: none)
``wind_kw``                   ``wind_farm["power"]``
``solar_kw``                  ``solar_farm["power"]``
``battery_kw``                ``battery["power"]`` (+ = discharging in both)
``soc``                       ``battery["soc"]``
``wind_speed_mps``            ``wind_farm["wind_speed_mean_background"]``
``wind_dir_deg``              ``wind_farm["wind_direction_mean"]``
``dni_w_m2``                  ``solar_farm["dni"]`` (from step 1; the solar input file at 0)
``ghi_w_m2``, ``dhi_w_m2``,   not in ``h_dict``: read from the solar farm's own input file
``air_temp_c``                (``solar_input_filename``, columns found as Hercules finds them)
                              and interpolated at the step's time (the met station's reading)
``interconnect_limit_kw``     ``plant["interconnect_limit"]`` is the scenario's static limit
                              (``-1`` or below: none; ``0``: an order to export nothing)
============================  ==============================================================

Set points written back: ``solar_farm["power_setpoint"]`` = hwb's solar set point;
``battery["power_setpoint"]`` = hwb's battery set point (+ = discharging, Hercules' plant
convention); ``wind_farm["turbine_power_setpoints"]`` = hwb's farm set point shared by the
turbines in proportion to their available power (the power curve at each turbine's waked
speed ``wind_speeds_withwakes``, the background speed before Hercules has one), which is how
hwb's own plant shares it — so an uncurtailed farm set point leaves every turbine uncurtailed.
"""

from __future__ import annotations

import json
import math
import os
import time
from typing import Any, Dict, Mapping, Optional

import numpy as np

from . import HwbError, Scenario, Supervisor

_HERE = os.path.dirname(os.path.abspath(__file__))
#: The NREL 5 MW power table (FLORIS 4.7's, as hwb ships it): the farm model hwb's supervisors
#: use unless ``turbine_table`` names another.
NREL_5MW_TABLE = os.path.join(_HERE, "data", "nrel_5MW.csv")

# Hercules finds the solar input's columns by these substrings (solar_pysam_base.py).
_SOLAR_COLUMNS = {
    "ghi_w_m2": "Global Horizontal Irradiance",
    "dni_w_m2": "Direct Normal Irradiance",
    "dhi_w_m2": "Diffuse Horizontal Irradiance",
    "air_temp_c": "Temperature",
}


def _read_table(path: str):
    import pandas as pd

    ext = os.path.splitext(path)[1].lower()
    if ext in (".ftr", ".feather", ".f"):
        return pd.read_feather(path)
    if ext in (".p", ".pkl"):
        return pd.read_pickle(path)
    if ext == ".parquet":
        return pd.read_parquet(path)
    return pd.read_csv(path)


def _utc_iso(t: Any) -> str:
    import pandas as pd

    ts = pd.Timestamp(t)
    ts = ts.tz_localize("UTC") if ts.tzinfo is None else ts.tz_convert("UTC")
    return ts.strftime("%Y-%m-%dT%H:%M:%SZ")


def _toml_path(p: str) -> str:
    return json.dumps(os.path.abspath(p))


class Controller:
    """An hwb supervisor as a Hercules 2.2 controller.

    ``h_dict``: Hercules' dict (``HerculesModel(...).h_dict``). ``supervisor``: the TOML of one
    hwb ``[[supervisor]]`` entry (FO, rule-based, dispatch, FO with mode selection; see hwb's
    README), or of several with ``name`` choosing one. ``extra_toml``: further scenario tables
    (e.g. ``[inputs.*]`` weather for a planner's forecast; ``[demand.*]``: by default the
    external data file when it is a CSV with ``time_utc, plant_power_reference``, else a
    constant). ``wind`` / ``solar`` / ``battery``: overrides of the generated tables' keys
    (e.g. ``wind={"rotor_diameter_m": 126.0}``). ``base_dir``: where relative Hercules file
    names are resolved (default the current folder, as Hercules does).
    """

    def __init__(
        self,
        h_dict: Mapping[str, Any],
        supervisor: str,
        name: Optional[str] = None,
        extra_toml: str = "",
        turbine_table: str = NREL_5MW_TABLE,
        wind: Optional[Mapping[str, Any]] = None,
        solar: Optional[Mapping[str, Any]] = None,
        battery: Optional[Mapping[str, Any]] = None,
        base_dir: Optional[str] = None,
    ):
        try:
            self._build(h_dict, supervisor, name, extra_toml, turbine_table, wind, solar, battery, base_dir)
        except HwbError:
            raise
        except Exception as e:
            # A Hercules input hwb cannot read (a missing key, a wrong type, a file that is not
            # there): one error type, saying what and where.
            raise HwbError(f"the Hercules input: {type(e).__name__}: {e}") from e

    def _build(self, h_dict, supervisor, name, extra_toml, turbine_table, wind, solar, battery, base_dir):
        if not isinstance(supervisor, str):
            raise HwbError("supervisor: the TOML text of an hwb [[supervisor]] entry")
        self._base = os.path.abspath(base_dir or os.getcwd())
        self._h0 = h_dict
        for c in ("wind_farm", "solar_farm", "battery"):
            if c not in h_dict:
                raise HwbError(f"the Hercules input has no `{c}` section (hwb's plant is wind + solar + battery)")
        curve = np.loadtxt(turbine_table, delimiter=",", skiprows=1, usecols=(0, 1), ndmin=2)
        self._curve_ws, self._curve_kw = curve[:, 0], curve[:, 1]
        self._limit0 = False
        text = self._scenario_text(h_dict, supervisor, extra_toml, turbine_table, wind or {}, solar or {}, battery or {})
        self.scenario = Scenario.from_toml(text, os.path.join(self._base, "hercules_controller.toml"))
        names = self.scenario.supervisors
        if name is None:
            if len(names) != 1:
                raise HwbError(f"the supervisor TOML has {len(names)} entries ({names}): give `name`")
            name = names[0]
        self.supervisor = Supervisor(self.scenario, name)
        self._solar_met = self._read_solar_met(h_dict)
        #: Wall time of each ``step`` call, s (the FFI and the dict conversions included).
        self.step_times_s: list = []

    # -- the scenario -------------------------------------------------------------------------

    def _file(self, p: str) -> str:
        return p if os.path.isabs(p) else os.path.join(self._base, p)

    def _scenario_text(self, h, supervisor, extra, turbine_table, wind_o, solar_o, batt_o) -> str:
        dt = float(h["dt"])
        start = h["starttime_utc"]
        duration = float(h["endtime"]) - float(h.get("starttime", 0.0)) - dt
        if not (duration > 0 and math.isfinite(duration)):
            raise HwbError(f"the Hercules run lasts {duration} s: nothing to control")
        lines = [
            'name = "hercules_controller"',
            "[time]",
            f'start_utc = "{_utc_iso(start)}"',
            f"duration_s = {duration!r}",
            f"dt_s = {dt!r}",
            f"supervisory_period_s = {dt!r}",
            "",
        ]
        limit = float(h.get("plant", {}).get("interconnect_limit", -1))
        if not math.isfinite(limit) or (limit < 0 and limit != -1):
            raise HwbError(f"plant.interconnect_limit: {limit!r} (a limit in kW, 0, or -1 for none)")
        if limit > 0:
            lines += ["[plant]", f"interconnect_limit_kw = {limit!r}", ""]
        elif limit == 0:
            # An order to export nothing: hwb's static limit is positive, so it goes with
            # every observation instead.
            self._limit0 = True
        wf = h["wind_farm"]
        n = int(wf.get("n_turbines", 0)) or len(self._floris_layout(wf)[0])
        w = {
            "n_turbines": n,
            "turbine_table": turbine_table,
            "rotor_diameter_m": 125.88,
            "hub_height_m": 90.0,
        }
        if "capacity" in wf:
            w["rating_kw"] = float(wf["capacity"])
        xs, ys = self._floris_layout(wf)
        if len(xs) == n and n > 0:
            w["layout_x_m"] = [float(x) for x in xs]
            w["layout_y_m"] = [float(y) for y in ys]
        tau = self._filter_tau(wf)
        if tau is not None:
            w["filter_tau_s"] = tau
        wake = self._wake(wf)
        w.update(wind_o)
        wake.update(w.pop("wake", {}) or {})
        lines += ["[wind]"] + [f"{k} = {self._toml(v)}" for k, v in w.items()] + [""]
        if wake:
            lines += ["[wind.wake]"] + [f"{k} = {self._toml(v)}" for k, v in wake.items()] + [""]
        sf = h["solar_farm"]
        design = (sf.get("pysam_options") or {}).get("SystemDesign", {})
        s = {
            "capacity_dc_kw": float(sf["system_capacity"]),
            "dc_ac_ratio": float(design.get("dc_ac_ratio", 1.0)),
            "latitude_deg": float(sf["lat"]),
            "longitude_deg": float(sf["lon"]),
            "elevation_m": float(sf["elev"]),
            # Hercules' PVWatts default: single-axis backtracking (array_type 3); a two-axis
            # tracker (4) has no hwb model and is refused by the scenario's check.
            "array_type": {
                0: "fixed_open_rack",
                1: "fixed_roof_mount",
                2: "single_axis",
                3: "single_axis_backtracking",
            }.get(int(design.get("array_type", 3)), "two_axis"),
            "tilt_deg": float(sf.get("tilt", 0.0)),
            "losses_pct": float(sf.get("losses", 0.0)),
        }
        s.update(solar_o)
        lines += ["[solar]"] + [f"{k} = {self._toml(v)}" for k, v in s.items()] + [""]
        b = h["battery"]
        ic = b.get("initial_conditions", {})
        bt = {
            "charge_rate_kw": float(b["charge_rate"]),
            "discharge_rate_kw": float(b["discharge_rate"]),
            "energy_kwh": float(b["energy_capacity"]),
            "soc_min": float(b.get("min_SOC", 0.0)),
            "soc_max": float(b.get("max_SOC", 1.0)),
            "soc_initial": float(ic.get("SOC", 0.5)),
            "roundtrip_efficiency": float(b.get("roundtrip_efficiency", 1.0)),
            # Hercules' default is False (hycon assumes True).
            "allow_grid_charging": self._flag(b, "allow_grid_power_consumption"),
        }
        bt.update(batt_o)
        lines += ["[battery]"] + [f"{k} = {self._toml(v)}" for k, v in bt.items()] + [""]
        if "[inputs" not in extra:
            lines += self._inputs_from_hercules(h)
        if "[demand" not in extra:
            ext = (h.get("external_data") or {}).get("external_data_file")
            if ext and ext.lower().endswith(".csv") and os.path.exists(self._file(ext)):
                lines += ["[demand.file]", f"path = {_toml_path(self._file(ext))}", ""]
            else:
                lines += ["[demand.constant]", "power_kw = 0.0", ""]
        lines += [extra, "", supervisor]
        return "\n".join(lines)

    @staticmethod
    def _flag(section: Mapping[str, Any], key: str) -> bool:
        v = section.get(key, False)
        if not isinstance(v, bool):
            raise HwbError(f"battery.{key}: {v!r} is not true or false")
        return v

    @staticmethod
    def _toml(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            if not math.isfinite(v):
                raise HwbError(f"cannot write {v!r} into the scenario (not finite)")
            return repr(v)
        if isinstance(v, str):
            # A JSON string is a TOML basic string: quotes, backslashes and line breaks escaped,
            # so a value cannot open a table of its own.
            return _toml_path(v) if os.path.sep in v else json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(Controller._toml(x) for x in v) + "]"
        raise HwbError(f"cannot write {v!r} into the scenario")

    def _inputs_from_hercules(self, h) -> list:
        """``[inputs]`` tables from Hercules' own input files, written as CSVs hwb reads (a
        planner's forecasts, and hwb's own plant in the cross-check, see the same weather):
        the wind file's time, ``wd_mean`` and the mean of its ``ws_###`` (or ``ws_mean``) as the
        free stream, and the solar file's GHI, DNI, DHI, temperature and wind speed."""
        import tempfile

        self._tmp = tempfile.TemporaryDirectory(prefix="hwb_hercules_")
        wf, sf = h["wind_farm"], h["solar_farm"]
        w = _read_table(self._file(wf["wind_input_filename"]))
        speeds = [c for c in w.columns if str(c).startswith("ws_") and str(c)[3:].isdigit()]
        ws = w[speeds].mean(axis=1) if speeds else w["ws_mean"]
        wind_csv = os.path.join(self._tmp.name, "wind.csv")
        with open(wind_csv, "w") as f:
            f.write("time_utc,wd_mean,ws_mean\n")
            for t, d, v in zip(w["time_utc"], w["wd_mean"], ws):
                f.write(f"{_utc_iso(t)},{float(d) % 360.0!r},{float(v)!r}\n")
        sdf = _read_table(self._file(sf["solar_input_filename"]))
        cols = {}
        for key, sub in list(_SOLAR_COLUMNS.items()) + [("wind_mps", "Wind Speed")]:
            found = [c for c in sdf.columns if sub in str(c)]
            if found:
                cols[key] = found[0]
        solar_csv = os.path.join(self._tmp.name, "solar.csv")
        names = [k for k in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "air_temp_c", "wind_mps") if k in cols]
        with open(solar_csv, "w") as f:
            f.write("time_utc," + ",".join(names) + "\n")
            rows = zip(sdf["time_utc"], *[sdf[cols[k]] for k in names])
            for t, *vals in rows:
                f.write(_utc_iso(t) + "," + ",".join(repr(float(v)) for v in vals) + "\n")
        out = [
            "[inputs.wind.hycon_csv]",
            f"path = {_toml_path(wind_csv)}",
            "",
            "[inputs.solar.weather_csv]",
            f"path = {_toml_path(solar_csv)}",
            'time_column = "time_utc"',
            'ghi_column = "ghi_w_m2"',
            'dni_column = "dni_w_m2"',
            'dhi_column = "dhi_w_m2"',
            'air_temp_column = "air_temp_c"',
        ]
        if "wind_mps" in cols:
            out.append('wind_speed_column = "wind_mps"')
        return out + [""]

    def _yaml(self, wf, key):
        """The YAML file a wind-farm key names (None when the key is absent; an error when the
        file is missing or unreadable, rather than a silent default)."""
        if key not in wf:
            return None
        import yaml

        path = self._file(wf[key])
        try:
            with open(path) as f:
                return yaml.safe_load(f) or {}
        except Exception as e:
            raise HwbError(f"wind_farm.{key}: {path}: {type(e).__name__}: {e}") from e

    def _floris_layout(self, wf):
        farm = (self._yaml(wf, "floris_input_file") or {}).get("farm", {})
        return list(farm.get("layout_x", [])), list(farm.get("layout_y", []))

    def _wake(self, wf) -> Dict[str, Any]:
        """hwb's wake settings matched to Hercules' where hwb has the same knob: no wakes for
        `no_added_wakes`; otherwise the ambient turbulence intensity Hercules gives FLORIS.
        The cadence stays hwb's (every step): Hercules' `precomputed` deficits hold over each
        `floris_update_time_s` block from that block's own mean wind (later wind included),
        which hwb's `window` (the past window's mean) is not; on the cross-check's ramping
        wind every-step evaluation is the closer of the two (README)."""
        method = wf.get("wake_method", "dynamic")
        if method == "no_added_wakes":
            return {"model": "none"}
        out: Dict[str, Any] = {}
        # Hercules passes FLORIS the wind file's turbine-mean `ti_###`, or 0.08 when the file
        # has none (wind_farm.py), whatever the FLORIS input says.
        try:
            w = _read_table(self._file(wf["wind_input_filename"]))
            tis = [c for c in w.columns if str(c).startswith("ti_")]
            out["turbulence_intensity"] = float(w[tis].to_numpy(dtype=float).mean()) if tis else 0.08
        except Exception:
            out["turbulence_intensity"] = 0.08
        return out

    def _filter_tau(self, wf) -> Optional[float]:
        t = self._yaml(wf, "turbine_file_name") or {}
        if t.get("turbine_model_type") == "filter_model":
            return float(t["filter_model"]["time_constant"])
        return None

    def _read_solar_met(self, h):
        sf = h["solar_farm"]
        df = _read_table(self._file(sf["solar_input_filename"]))
        import pandas as pd

        t = pd.to_datetime(df["time_utc"], utc=True)
        t0 = pd.Timestamp(h["starttime_utc"])
        t0 = t0.tz_localize("UTC") if t0.tzinfo is None else t0.tz_convert("UTC")
        ts = ((t - t0).dt.total_seconds()).to_numpy(dtype=float)
        met = {"t_s": ts}
        for key, sub in _SOLAR_COLUMNS.items():
            cols = [c for c in df.columns if sub in str(c)]
            if not cols:
                raise HwbError(f"the solar input {sf['solar_input_filename']} has no column containing {sub!r}")
            met[key] = df[cols[0]].to_numpy(dtype=float)
        return met

    def scenario_toml(self) -> str:
        """The hwb scenario the Hercules plant became."""
        return self.scenario.text

    # -- the loop -----------------------------------------------------------------------------

    def _available_kw(self, speeds) -> np.ndarray:
        return np.interp(np.asarray(speeds, dtype=float), self._curve_ws, self._curve_kw, left=0.0, right=0.0)

    def observation(self, h: Mapping[str, Any]) -> Dict[str, Optional[float]]:
        """The hwb observation of Hercules' ``h_dict`` at a step (the mapping above)."""
        t = float(h["time"])
        wf, sf, b = h["wind_farm"], h["solar_farm"], h["battery"]
        met = self._solar_met
        at = {k: float(np.interp(t, met["t_s"], met[k])) for k in _SOLAR_COLUMNS}
        ref = (h.get("external_signals") or {}).get("plant_power_reference")
        step = int(h.get("step", 0))
        return {
            "t_s": t,
            "demand_kw": None if ref is None else float(ref),
            "wind_kw": float(wf["power"]),
            "solar_kw": float(sf["power"]),
            "battery_kw": float(b["power"]),
            "soc": float(b["soc"]),
            "wind_speed_mps": float(wf["wind_speed_mean_background"]),
            "wind_dir_deg": float(wf["wind_direction_mean"]) % 360.0,
            "ghi_w_m2": max(at["ghi_w_m2"], 0.0),
            # At step 0 Hercules holds its initial conditions, not a measurement.
            "dni_w_m2": max(float(sf["dni"]) if step > 0 else at["dni_w_m2"], 0.0),
            "dhi_w_m2": max(at["dhi_w_m2"], 0.0),
            "air_temp_c": at["air_temp_c"],
            "interconnect_limit_kw": 0.0 if self._limit0 else None,
        }

    def step(self, h_dict: Dict[str, Any]) -> Dict[str, Any]:
        """One Hercules step: measurements in, set points out (into ``h_dict``, returned)."""
        try:
            return self._step(h_dict)
        except HwbError:
            raise
        except Exception as e:
            raise HwbError(f"Hercules' h_dict at step {h_dict.get('step')!r}: {type(e).__name__}: {e}") from e

    def _step(self, h_dict: Dict[str, Any]) -> Dict[str, Any]:
        t0 = time.perf_counter()
        o = self.observation(h_dict)
        # hwb's time grid ends at the run's duration; Hercules' last step is at it.
        _, (wind_kw, solar_kw, battery_kw), _ = self.supervisor.step_values(**o)
        wf = h_dict["wind_farm"]
        n = int(wf.get("n_turbines", 1))
        if n < 1:
            raise HwbError(f"wind_farm.n_turbines: {n} (at least one)")
        speeds = wf.get("wind_speeds_withwakes")
        if speeds is None or len(speeds) != n:
            speeds = [float(wf["wind_speed_mean_background"])] * n
        avail = self._available_kw(speeds)
        total = float(avail.sum())
        share = avail / total if total > 0 else np.full(n, 1.0 / n)
        wf["turbine_power_setpoints"] = (wind_kw * share).tolist()
        h_dict["solar_farm"]["power_setpoint"] = float(solar_kw)
        h_dict["battery"]["power_setpoint"] = float(battery_kw)
        self.step_times_s.append(time.perf_counter() - t0)
        return h_dict
