"""hwb from Python: hybrid-plant scenarios and runs, supervisors stepped from Python, and a
Hercules 2.2 controller (:mod:`hwb.hercules`).

The work is done by the Rust workbench (``hwb._hwb``); this module adds dict observations and
``to_pandas``. Every error is an :class:`HwbError` whose message names file, line and field.
"""

from __future__ import annotations

import json
import math
import numbers
from typing import Any, Dict, Iterable, Mapping, Optional

from ._hwb import HwbError, Scenario, compare, metric_definitions, observation_keys, trace_schema, version
from ._hwb import run as _run
from ._hwb import Supervisor as _NativeSupervisor

__all__ = [
    "HwbError",
    "Scenario",
    "Supervisor",
    "run",
    "compare",
    "metric_definitions",
    "observation_keys",
    "trace_schema",
    "version",
    "to_pandas",
]

# Errors raised on the Python side carry the attributes too (None: no file, line or field).
for _a in ("kind", "path", "line", "field"):
    setattr(HwbError, _a, None)
__version__ = version()

#: The keys of an observation (``hwb decide``'s): ``demand_kw`` and ``interconnect_limit_kw``
#: may be left out (no reference; the scenario's own limit).
OBSERVATION_KEYS = tuple(observation_keys())


def run(scenario: Scenario, supervisors: Optional[Iterable[str]] = None, trace: bool = True) -> Dict[str, Dict[str, Any]]:
    """Runs ``supervisors`` of ``scenario`` (all when None) on the same inputs, as ``hwb run``.

    Returns, per supervisor, ``{"metrics": dict, "trace": dict | None, "steps", "decisions",
    "wall_s", "warnings"}``; the trace maps the CSV trace's column names to NumPy float64
    arrays (labels as lists of str). :func:`to_pandas` turns a trace into a DataFrame.
    """
    if supervisors is None:
        return _run(scenario, None, trace)
    if isinstance(supervisors, str):
        supervisors = [supervisors]
    names = []
    for s in supervisors:
        if not isinstance(s, str):
            raise HwbError(f"supervisors: {s!r} is not a supervisor's name")
        if s in names:
            raise HwbError(f"supervisors: `{s}` is named twice")
        names.append(s)
    if not names:
        return {}
    return _run(scenario, names, trace)


def to_pandas(trace: Mapping[str, Any]):
    """A run's trace (``run(...)[name]["trace"]``) as a pandas DataFrame indexed by ``t_s``."""
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas needs pandas: pip install pandas") from e
    df = pd.DataFrame(dict(trace))
    return df.set_index("t_s", drop=False)


def _number(key: str, value: Any) -> Optional[float]:
    """An observation's value as a float: numbers (NumPy's included) only, not text or bools."""
    if value is None:
        return None
    shown = repr(value)
    # A hostile value is quoted by its start only.
    shown = shown if len(shown) <= 40 else shown[:40] + f"… ({len(shown)} characters)"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _field_error(key, "WrongType", f"{shown} is not a number")
    try:
        x = float(value)
    except (OverflowError, ValueError):
        raise _field_error(key, "NonFinite", f"{shown} is not a finite number") from None
    if not math.isfinite(x):
        raise _field_error(key, "NonFinite", f"{shown} is not a finite number")
    return x


def _field_error(key: str, kind: str, what: str) -> HwbError:
    """An error about observation field ``key``, with the attributes Rust's errors carry."""
    e = HwbError(f"observation field `{key}`: {what}")
    e.kind, e.field = kind, key
    return e


class Supervisor:
    """One supervisor of a scenario, stepped from observations with its state kept between
    steps (``hwb decide``'s semantics in memory).

    >>> sc = Scenario.load("scenarios/tiny.toml")
    >>> sup = Supervisor(sc, "rule")
    >>> out = sup.step({"t_s": 0.0, "demand_kw": 6000.0, "wind_kw": 5000.0, ...})
    """

    def __init__(self, scenario: Scenario, name: str):
        self._native = _NativeSupervisor(scenario, name)
        self.scenario = scenario

    @property
    def name(self) -> str:
        """The supervisor's name."""
        return self._native.name

    def reset(self) -> None:
        """Back to the start of the run (planners solve their horizon again)."""
        self._native.reset()

    def step(self, observation: Mapping[str, Any]) -> Dict[str, Any]:
        """One supervisory step. ``observation`` has the keys of :data:`OBSERVATION_KEYS`
        (``demand_kw`` and ``interconnect_limit_kw`` optional, None = absent). Returns
        ``{"decision": {"set_points", "status", "diagnostics"}, "components": {"wind_kw",
        "solar_kw", "battery_kw"}, "state": dict | None}`` (battery + discharging)."""
        if not isinstance(observation, Mapping):
            raise HwbError(f"an observation is a mapping of field to number, not {type(observation).__name__}")
        obs = {}
        for k, v in observation.items():
            x = _number(str(k), v)
            if x is not None:
                obs[str(k)] = x
        return self._native.step_json(json.dumps(obs))

    def step_values(self, **fields: Optional[float]):
        """The fast path of :meth:`step`: the observation as keyword arguments; returns
        ``(set_points[5], (wind_kw, solar_kw, battery_kw), status)``."""
        clean = {}
        for k, v in fields.items():
            x = _number(k, v)
            if x is not None:
                clean[k] = x
        return self._native.step_values(**clean)

    def state(self) -> Optional[Dict[str, Any]]:
        """The supervisor's state in ``hwb decide``'s tagged form (None when stateless)."""
        return self._native.state()

    def load_state(self, state: Any) -> None:
        """Loads a state from :meth:`state` (a dict) or ``hwb decide`` (its JSON text). The
        feedback supervisors' states (FO, the rules) load back; a planner's is for inspection
        (its plan is re-solved, not restored) and is refused."""
        text = state if isinstance(state, str) else json.dumps(state)
        self._native.load_state_json(text)

    def __repr__(self) -> str:
        return repr(self._native)
