"""Type stubs of the native module ``dss._dss`` (the PyO3 extension)."""

import os
from typing import Any, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception):
    file: Optional[str]
    line: Optional[int]
    key: Optional[str]

class DescriptionError(Error): ...
class RecordError(Error): ...
class DesignError(Error): ...
class AnalysisError(Error): ...

class UnstableTestError(Error):
    outcome: dict
    summary: dict

_Path = Union[str, "os.PathLike[str]"]

class Description:
    @staticmethod
    def from_path(path: _Path, overrides: List[str] = ...) -> "Description": ...
    @staticmethod
    def from_text(text: str, origin: str = ..., base_dir: _Path = ..., overrides: List[str] = ...) -> "Description": ...
    def with_overrides(self, overrides: List[str]) -> "Description": ...
    def to_toml(self) -> str: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> dict: ...
    @property
    def text(self) -> str: ...
    @property
    def overrides(self) -> List[str]: ...
    @property
    def origin(self) -> str: ...
    @property
    def base_dir(self) -> str: ...
    @property
    def sample_time(self) -> float: ...
    @property
    def duration(self) -> Optional[float]: ...
    @property
    def scheme(self) -> str: ...
    @property
    def delay(self) -> float: ...
    @property
    def title(self) -> Optional[str]: ...

class Motion:
    def __init__(self, acc: npt.NDArray[np.float64], dt: float, name: str = ..., units: Optional[str] = ...) -> None: ...
    @staticmethod
    def load(
        path: _Path,
        column: int = ...,
        time_column: Optional[int] = ...,
        units: Optional[str] = ...,
        scale: Optional[float] = ...,
        dt: Optional[float] = ...,
        force_dt: bool = ...,
        force_units: bool = ...,
    ) -> "Motion": ...
    @staticmethod
    def builtin(name: str = ..., seed: Optional[int] = ...) -> "Motion": ...
    def scaled(self, factor: float) -> "Motion": ...
    @property
    def acc(self) -> npt.NDArray[np.float64]: ...
    @property
    def t(self) -> npt.NDArray[np.float64]: ...
    @property
    def dt(self) -> float: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def pga(self) -> float: ...
    @property
    def duration(self) -> float: ...
    def __len__(self) -> int: ...

def json_to_toml(text: str) -> str: ...
def simulate(
    description: Description,
    motion: Optional[Motion] = ...,
    linear: bool = ...,
    out: Optional[_Path] = ...,
    figures: bool = ...,
    html: bool = ...,
    format: str = ...,
    force: bool = ...,
) -> Tuple[List[str], List[npt.NDArray[np.float64]], str, List[str], List[str]]: ...
def design(description: Description) -> str: ...
def analyze_stability(
    description: Description,
    pade_order: int = ...,
    numerical_stiffness: float = ...,
    specimen_stiffness: float = ...,
    sampled: bool = ...,
) -> str: ...
def rlocus(description: Description, beta_max: float = ..., n: int = ..., pade_order: int = ...) -> str: ...
def sweep(
    description: Description,
    params: List[str],
    range: Tuple[float, float],
    range_y: Optional[Tuple[float, float]],
    n: int,
    delays: List[float],
    schemes: List[str],
    virtual_tests: bool,
    linear: bool,
    pade_order: int,
    numerical_stiffness: float,
    specimen_stiffness: float,
) -> str: ...
def identify(
    path: Optional[_Path] = ...,
    u: Optional[npt.NDArray[np.float64]] = ...,
    x_p: Optional[npt.NDArray[np.float64]] = ...,
    f_p: Optional[npt.NDArray[np.float64]] = ...,
    sample_time: Optional[float] = ...,
    segment: Optional[int] = ...,
    servo_valve: bool = ...,
    interpolation: Optional[str] = ...,
) -> Tuple[str, str]: ...
def run_cell(
    description: Description,
    overrides: List[str],
    motion: Optional[Motion] = ...,
    scale: float = ...,
    j1: bool = ...,
    linear: bool = ...,
    pade_order: int = ...,
) -> str: ...
def run_cells(
    description: Description,
    overrides: List[List[str]],
    records: List[int],
    scales: List[float],
    motions: List[Optional[Motion]],
    j1: bool = ...,
    linear: bool = ...,
    pade_order: int = ...,
) -> str: ...
def benchmark_rths(
    shared: _Path,
    work_dir: _Path,
    cases: List[int],
    inputs: List[str],
    trials: int,
    schemes: List[str],
    noise: bool,
    seed: int,
    beta: Optional[float],
    b: Optional[float],
    corner: Optional[float],
    hs_order: int,
    hs_horizon: float,
    write: bool,
) -> Tuple[Tuple[List[str], List[List[float]], List[Tuple[str, List[str]]]], str, List[str]]: ...
