"""Typed stubs of the native module `hwb._hwb` (the Rust workbench)."""

from typing import Any, Dict, List, Optional, Tuple

class HwbError(Exception):
    """An hwb error; the message names file, line and field."""

    kind: str
    path: Optional[str]
    line: Optional[int]
    field: Optional[str]

class Scenario:
    """A scenario: plant, weather, demand and supervisors (an hwb TOML file)."""

    @staticmethod
    def load(path: str) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str, path: Optional[str] = None) -> "Scenario": ...
    @staticmethod
    def builtin_default() -> "Scenario": ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def text(self) -> str: ...
    @property
    def supervisors(self) -> List[str]: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def t0_unix_s(self) -> float: ...

class Supervisor:
    """One supervisor of a scenario stepped from observations, its state kept between steps."""

    def __init__(self, scenario: Scenario, name: str) -> None: ...
    @property
    def name(self) -> str: ...
    def reset(self) -> None: ...
    def step_json(self, observation: str) -> Dict[str, Any]: ...
    def step_values(
        self,
        t_s: float,
        wind_kw: float,
        solar_kw: float,
        battery_kw: float,
        soc: float,
        wind_speed_mps: float,
        wind_dir_deg: float,
        ghi_w_m2: float,
        dni_w_m2: float,
        dhi_w_m2: float,
        air_temp_c: float,
        demand_kw: Optional[float] = None,
        interconnect_limit_kw: Optional[float] = None,
    ) -> Tuple[List[float], Tuple[float, float, float], str]: ...
    def state(self) -> Optional[Dict[str, Any]]: ...
    def load_state_json(self, text: str) -> None: ...

def run(scenario: Scenario, supervisors: Optional[List[str]] = None, trace: bool = True) -> Dict[str, Dict[str, Any]]: ...
def compare(
    scenario: Scenario,
    out: str = "reports",
    no_trace: bool = False,
    no_figures: bool = False,
    command: Optional[str] = None,
) -> str: ...
def version() -> str: ...
