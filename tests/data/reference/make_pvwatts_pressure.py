"""Reference for the PVWatts chain's use of a weather file's pressure (hwb issue 13).

Runs NREL-PySAM Pvwattsv8 (SSC) on weather with a pressure column, to check that the Rust
chain reads a per-row pressure and uses it as SSC's irradiance processor does (only above
800 mbar; otherwise 1013.25). Written for this repository; run it with PySAM installed:

    python3 -m venv /tmp/pysam && /tmp/pysam/bin/pip install nrel-pysam==7.1.1.post1
    /tmp/pysam/bin/python tests/data/reference/make_pvwatts_pressure.py

Cases (all 1-axis tracking without backtracking, array_type 2, the paper plant's 100 MW):
- srrl_p818:  the SRRL 1-min day (clock read as MST, tz -7) with a pressure rising linearly
              from 812 to 824 mbar over the day (a plausible station pressure at 1829 m; the
              BMS export carries none, so this column is synthetic and documented as such);
- srrl_p790:  the same weather with 790 mbar everywhere (below 800: SSC ignores it);
- srrl_nopres: the same weather without pressure (SSC's default, 1013.25 mbar);
- psm3_2017-06-21: NSRDB PSM3 2017-06-21 (48 records, 30 min, tz -7) with the file's own
              pressure column (~780 mbar at 2168 m: SSC ignores it).
"""

import csv
import json
import math
import sys
import time
from pathlib import Path

import PySAM
import PySAM.Pvwattsv8 as pv

ROOT = Path(__file__).resolve().parents[3]
SRRL = ROOT / "scenarios/data/solar/Flatirons_solar_data_sunset_1min.csv"
PSM3 = ROOT / "scenarios/data/solar/test_read_psm3.csv"
OUT = ROOT / "tests/data/reference/pvwatts_pressure.csv"

SYSTEM = dict(system_capacity=100000.0, dc_ac_ratio=1.0, inv_eff=96.0, losses=14.0757,
              module_type=0, tilt=0.0, azimuth=180.0, gcr=0.4, array_type=2,
              bifaciality=0.0, en_snowloss=0, enable_wind_stow=0)


def srrl_rows():
    rows = []
    with open(SRRL, newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            # The clock fields as stamped, read as MST (tz -7): see reference/README.md.
            stamp = r["Timestamp"]
            y, mo, d = (int(x) for x in stamp[:10].split("-"))
            h, mi = int(stamp[11:13]), int(stamp[14:16])
            rows.append(dict(
                year=y, month=mo, day=d, hour=h, minute=mi,
                time_utc=r["time_utc_if_clock_is_mst"],
                gh=float(r["SRRL BMS Global Horizontal Irradiance (W/m²_irr)"]),
                dn=float(r["SRRL BMS Direct Normal Irradiance (W/m²_irr)"]),
                df=float(r["SRRL BMS Diffuse Horizontal Irradiance (W/m²_irr)"]),
                tdry=float(r["SRRL BMS Dry Bulb Temperature (°C)"]),
                wspd=float(r["SRRL BMS Wind Speed at 19' (m/s)"])))
    return rows


def psm3_rows(day=(2017, 6, 21)):
    rows = []
    with open(PSM3, newline="", encoding="utf-8") as f:
        lines = f.read().splitlines()[2:]
    for r in csv.DictReader(lines):
        y, mo, d = int(r["Year"]), int(r["Month"]), int(r["Day"])
        if (y, mo, d) != day:
            continue
        h, mi = int(r["Hour"]), int(r["Minute"])
        t = time.gmtime(time.mktime((y, mo, d, h, mi, 0, 0, 0, 0)) - time.timezone + 7 * 3600)
        rows.append(dict(
            year=y, month=mo, day=d, hour=h, minute=mi,
            time_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", t),
            gh=float(r["GHI"]), dn=float(r["DNI"]), df=float(r["DHI"]),
            tdry=float(r["Temperature"]), wspd=float(r["Wind Speed"]),
            pres=float(r["Pressure"])))
    return rows


def run(rows, lat, lon, elev, tz, pres):
    m = pv.default("PVWattsNone")
    for k, v in SYSTEM.items():
        m.SystemDesign.__setattr__(k, v)
    m.Lifetime.system_use_lifetime_output = 0
    res = dict(lat=lat, lon=lon, elev=elev, tz=tz)
    for k in ("year", "month", "day", "hour", "minute", "gh", "dn", "df", "tdry", "wspd"):
        res[k] = [r[k] for r in rows]
    if pres is not None:
        res["pres"] = pres
    m.SolarResource.solar_resource_data = res
    t0 = time.perf_counter()
    m.execute()
    dt = time.perf_counter() - t0
    o = m.Outputs
    return dict(ac=[x / 1000 for x in o.ac], dc=[x / 1000 for x in o.dc], poa=list(o.poa),
                tpoa=list(o.tpoa), tcell=list(o.tcell), aoi=list(o.aoi),
                sunup=list(o.sunup)), dt


def main():
    srrl = srrl_rows()
    n = len(srrl)
    ramp = [812.0 + 12.0 * i / (n - 1) for i in range(n)]
    psm3 = psm3_rows()
    cases = [
        ("srrl_p818", srrl, (39.7442, -105.1778, 1829.0, -7.0), ramp),
        ("srrl_p790", srrl, (39.7442, -105.1778, 1829.0, -7.0), [790.0] * n),
        ("srrl_nopres", srrl, (39.7442, -105.1778, 1829.0, -7.0), None),
        ("psm3_2017-06-21", psm3, (40.53, -108.54, 2168.0, -7.0), [r["pres"] for r in psm3]),
    ]
    cols = ["case", "time_utc", "ghi_w_m2", "dni_w_m2", "dhi_w_m2", "tdry_c", "wspd_mps",
            "pressure_mbar", "lat", "lon", "elev", "poa_w_m2", "tpoa_w_m2", "tcell_c", "dc_kw",
            "ac_kw", "aoi_deg", "sunup"]
    meta = dict(tool="NREL-PySAM Pvwattsv8 (SSC)", pysam_version=PySAM.__version__,
                python=sys.version.split()[0], system=SYSTEM, start_from="PVWattsNone",
                cases={}, generator="tests/data/reference/make_pvwatts_pressure.py")
    with open(OUT, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for name, rows, (lat, lon, elev, tz), pres in cases:
            out, secs = run(rows, lat, lon, elev, tz, pres)
            meta["cases"][name] = dict(lat=lat, lon=lon, elev=elev, tz=tz, records=len(rows),
                                       pressure_given=pres is not None, execute_s=secs)
            for i, r in enumerate(rows):
                p = "" if pres is None else f"{pres[i]:.4f}"
                w.writerow([name, r["time_utc"], r["gh"], r["dn"], r["df"], r["tdry"], r["wspd"],
                            p, lat, lon, elev] +
                           [f"{out[k][i]:.6f}" for k in ("poa", "tpoa", "tcell", "dc", "ac", "aoi")] +
                           [int(out["sunup"][i])])
    OUT.with_suffix(".json").write_text(json.dumps(meta, indent=1) + "\n")
    print("wrote", OUT)


if __name__ == "__main__":
    main()
