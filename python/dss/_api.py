"""The Python API over the native module ``dss._dss`` (see the package's docstring)."""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, Iterable, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _dss
from ._dss import Description, Motion, UnstableTestError

PathLike = Union[str, "os.PathLike[str]"]
Source = Union[PathLike, Mapping[str, Any], Description]
Overrides = Union[None, Sequence[str], Mapping[str, Any]]


# ---------------------------------------------------------------------------------------------
# descriptions


def _toml_value(v: Any) -> str:
    """A Python value as a TOML value (for an override's right-hand side)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"override value {v!r}: expected a number, bool, str, list or dict")


def _overrides(overrides: Overrides) -> List[str]:
    """Overrides as ``--set`` strings: a list of ``"key=value"`` or a dict ``{key: value}``."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in overrides.items()]
    if isinstance(overrides, str):
        return [overrides]
    return [str(o) for o in overrides]


def _looks_like_toml(s: str) -> bool:
    return "\n" in s or "=" in s or s.lstrip().startswith("[")


def load(
    source: Source,
    overrides: Overrides = None,
    *,
    scheme: Optional[str] = None,
    base_dir: Optional[PathLike] = None,
) -> Description:
    """Load a test description.

    Parameters
    ----------
    source
        A path to a TOML file (``str`` or ``pathlib.Path``), a TOML string (any ``str`` with a
        newline or an ``=``), a ``dict`` with the description's tables, or a
        :class:`Description` (to which ``overrides`` are added).
    overrides
        The CLI's ``--set``: a list of ``"key.path=value"`` strings (the value read as TOML), or
        a dict ``{"controller.beta": 80, "rig.delay": 0.004}``. Array elements by index:
        ``"numerical.storeys.0.damping"``.
    scheme
        Shorthand for the override ``controller.scheme`` (``"hs"``, ``"lsc"``, ``"nlsc"``).
    base_dir
        Where relative paths of a string or dict description are resolved (default: the
        current directory; a file's own folder for a path).

    Raises
    ------
    DescriptionError
        With dss's message naming the file (or ``<string>``/``<dict>``), the line and the key
        (attributes ``file``, ``line``, ``key``).

    Examples
    --------
    >>> d = dss.load("examples/enokida2016.toml", {"controller.beta": 80})
    >>> d.scheme
    'nlsc'
    """
    sets = _overrides(overrides)
    if scheme is not None:
        sets.append(f"controller.scheme={_toml_value(scheme)}")
    if isinstance(source, Description):
        return source.with_overrides(sets)
    base = os.fspath(base_dir) if base_dir is not None else os.getcwd()
    if isinstance(source, Mapping):
        text = _dss.json_to_toml(json.dumps(_without_none(source), default=_json_default))
        return Description.from_text(text, "<dict>", base, sets)
    if isinstance(source, str) and _looks_like_toml(source) and not os.path.exists(source):
        return Description.from_text(source, "<string>", base, sets)
    return Description.from_path(os.fspath(source), sets)


def _without_none(v: Any) -> Any:
    """A dict without its ``None`` values (TOML has no null: an absent key takes its default)."""
    if isinstance(v, Mapping):
        return {k: _without_none(x) for k, x in v.items() if x is not None}
    if isinstance(v, (list, tuple)):
        return [_without_none(x) for x in v]
    return v


def _json_default(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    raise TypeError(f"{v!r} cannot be part of a description")


def _description(d: Source, overrides: Overrides = None, scheme: Optional[str] = None) -> Description:
    if isinstance(d, Description) and not overrides and scheme is None:
        return d
    return load(d, overrides, scheme=scheme)


# ---------------------------------------------------------------------------------------------
# ground motions


def load_motion(
    path: PathLike,
    *,
    column: int = 1,
    time_column: Optional[int] = None,
    units: Optional[str] = None,
    scale: Optional[float] = None,
    dt: Optional[float] = None,
    force_dt: bool = False,
    force_units: bool = False,
) -> Motion:
    """Read a ground-motion record as the CLI's ``--ground-motion FILE`` does.

    PEER NGA ``.AT2`` files, or plain text with one or more columns (``%``/``#`` comments; the
    time step from the header, a time column, or ``dt``). ``units``: ``"g"``, ``"m/s2"``,
    ``"cm/s2"`` (default: the file's header). A ``dt`` or ``units`` that contradicts the file is
    refused unless ``force_dt``/``force_units``.

    Raises
    ------
    RecordError
        An unreadable or malformed record (the message names the file and line).
    """
    return Motion.load(os.fspath(path), column, time_column, units, scale, dt, force_dt, force_units)


def motion(acc: Any, dt: float, *, name: str = "memory", units: Optional[str] = None) -> Motion:
    """A ground motion from an array of accelerations (m/s², or ``units``) at time step ``dt`` (s).

    Raises
    ------
    RecordError
        A non-positive ``dt`` or a non-finite sample.
    """
    return Motion(np.ascontiguousarray(acc, dtype=np.float64), float(dt), name, units)


# ---------------------------------------------------------------------------------------------
# design


class TransferFunction(NamedTuple):
    """A transfer function: coefficients in descending powers of s (as python-control and scipy)."""

    num: np.ndarray
    den: np.ndarray

    def to_control(self) -> Any:
        """This transfer function as a ``control.TransferFunction`` (needs python-control)."""
        import control  # noqa: PLC0415

        return control.TransferFunction(self.num, self.den)


class Design(NamedTuple):
    """The design of a description (:func:`design`)."""

    #: Every transfer function of ``dss design --json`` by name (``G0``, ``G1``, ``G2``, ``Gu``,
    #: ``Gd``, ``K_dd``, ``K_e``, ``K_sigma_dd``, ``K_sigma``, ``K_r``, …).
    transfer_functions: Dict[str, TransferFunction]
    #: The same as ``control.TransferFunction`` objects (empty without python-control).
    control: Dict[str, Any]
    #: The runtime filters at the sample time (scipy-layout second-order sections as arrays).
    discrete: Dict[str, Any]
    #: ``dss design --json`` as parsed.
    raw: Dict[str, Any]


def _arrays(v: Any) -> Any:
    """Lists of numbers in a parsed JSON value as numpy arrays (recursively)."""
    if isinstance(v, dict):
        return {k: _arrays(x) for k, x in v.items()}
    if isinstance(v, list):
        if v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            return np.asarray(v, dtype=np.float64)
        if v and all(isinstance(x, list) for x in v) and all(
            all(isinstance(y, (int, float)) and not isinstance(y, bool) for y in x) for x in v
        ) and len({len(x) for x in v}) == 1:
            return np.asarray(v, dtype=np.float64)
        return [_arrays(x) for x in v]
    return v


def design(description: Source, overrides: Overrides = None) -> Design:
    """Design LSC/NLSC from the description's estimated linear models (``dss design --json``).

    Returns a :class:`Design`: ``transfer_functions[name]`` is a :class:`TransferFunction`
    ``(num, den)`` (descending powers, ``den[0] == 1``); ``control[name]`` the same as
    ``control.TransferFunction`` when python-control is installed; ``discrete`` the runtime
    filters as second-order sections.

    Raises
    ------
    DescriptionError, DesignError
    """
    d = _description(description, overrides)
    raw = json.loads(_dss.design(d))
    tfs: Dict[str, TransferFunction] = {}
    for k, v in raw.items():
        if isinstance(v, dict) and "num" in v and "den" in v:
            tfs[k] = TransferFunction(np.asarray(v["num"], float), np.asarray(v["den"], float))
    ctl: Dict[str, Any] = {}
    try:
        import control  # noqa: F401, PLC0415

        ctl = {k: tf.to_control() for k, tf in tfs.items()}
    except ImportError:
        pass
    discrete = _arrays(raw.get("discrete", {}))
    return Design(tfs, ctl, discrete, raw)


# ---------------------------------------------------------------------------------------------
# virtual tests


class _SimulationFields(NamedTuple):
    timeseries: Any
    summary: Dict[str, Any]


class Simulation(_SimulationFields):
    """A virtual test (:func:`simulate`): unpack as ``timeseries, summary = dss.simulate(d)``.

    ``timeseries``: every channel of ``timeseries.csv``, a pandas DataFrame (a dict of numpy
    arrays without pandas, or with ``frame=False``), the columns over the engine's own buffers
    (no copy). ``summary``: ``summary.json`` as a dict (outcome, linear verdict, remarks,
    max |e|, J1–J3, peaks, …). ``files``: what was written into ``out`` (empty without it).
    """

    files: List[str] = []

    @property
    def outcome(self) -> Dict[str, Any]:
        """``summary["outcome"]``: ``kind``, ``cause``, ``at_s``, ``reason``."""
        return self.summary["outcome"]

    @property
    def completed(self) -> bool:
        """The test ran to its end."""
        return self.summary["outcome"]["kind"] == "completed"


def _frame(names: List[str], columns: List[np.ndarray], frame: Optional[bool]) -> Any:
    data = dict(zip(names, columns))
    if frame is False:
        return data
    try:
        import pandas as pd  # noqa: PLC0415
    except ImportError:
        if frame:
            raise
        return data
    return pd.DataFrame(data, copy=False)


def simulate(
    description: Source,
    motion: Optional[Union[Motion, Tuple[Any, float]]] = None,
    *,
    overrides: Overrides = None,
    scheme: Optional[str] = None,
    linear: bool = True,
    check: bool = False,
    frame: Optional[bool] = None,
    out: Optional[PathLike] = None,
    plots: bool = True,
    html: bool = False,
    format: str = "csv",
    force: bool = False,
) -> Simulation:
    """Run a virtual test against the virtual rig (``dss simulate``), faster than real time.

    Parameters
    ----------
    description
        A :class:`Description` or anything :func:`load` takes.
    motion
        The ground motion: a :class:`Motion` (:func:`load_motion`, :func:`motion`) or a pair
        ``(acc, dt)``; default the description's. Resampled to the controller rate and fitted
        to the description's ``duration`` as the CLI does.
    overrides, scheme
        As :func:`load`.
    linear
        Qualify the outcome by the linear verdict of the loop (``summary["linear"]``,
        ``remarks``), as ``dss simulate`` does.
    check
        Raise :class:`UnstableTestError` when the test did not complete (diverged, lost
        tracking, rig limit, sensor fault); without it the outcome is in the summary.
    frame
        ``True``: a pandas DataFrame (pandas required); ``False``: a dict of numpy arrays;
        default: a DataFrame when pandas is installed.
    out
        A folder: also write the test's files there exactly as ``dss simulate --out`` does
        (the same library function): ``timeseries.csv`` (``format="npy"``:
        ``timeseries.npy``), ``summary.json``, the figures (``plots``: ``time-history.png/svg``,
        ``hysteresis.png/svg``) and with ``html=True`` the interactive ``report.html``. The
        folder is claimed as the CLI claims it: files of an earlier dss run there are replaced,
        other files refuse it (:class:`Error` naming them) unless ``force=True``. The summary
        then always carries the linear verdict, as the CLI's does.

    Returns
    -------
    Simulation
        ``(timeseries, summary)``: the columns and values of ``timeseries.csv`` and the dict of
        ``summary.json``; ``files`` lists what was written into ``out``.

    The GIL is released while the test runs; Ctrl-C stops it (``KeyboardInterrupt``).

    Raises
    ------
    DescriptionError, RecordError, DesignError, UnstableTestError
    """
    d = _description(description, overrides, scheme)
    if motion is not None and not isinstance(motion, Motion):
        acc, dt = motion
        motion = globals()["motion"](acc, dt)
    names, columns, summary_text, warns, files = _dss.simulate(
        d, motion, linear, None if out is None else os.fspath(out), plots, html, format, force
    )
    summary = json.loads(summary_text)
    if warns:
        import warnings  # noqa: PLC0415

        for w in warns:
            warnings.warn(w, RuntimeWarning, stacklevel=2)
    sim = Simulation(_frame(names, columns, frame), summary)
    sim.files = list(files)
    if check and not sim.completed:
        o = summary["outcome"]
        err = UnstableTestError(f"the virtual test ended {o['kind']} at {o['at_s']} s: {o['reason']}")
        err.outcome = o
        err.summary = summary
        err.file, err.line, err.key = d.origin, None, None
        raise err
    return sim


# ---------------------------------------------------------------------------------------------
# analyses


def analyze_stability(
    description: Source,
    overrides: Overrides = None,
    *,
    pade_order: int = 8,
    numerical_stiffness: float = 1.0,
    specimen_stiffness: float = 1.0,
    sampled: bool = True,
) -> Dict[str, Any]:
    """Closed-loop stability, critical delays and margins of every scheme (``dss analyze
    stability --json``), as a dict; lists of numbers become numpy arrays.

    ``numerical_stiffness``/``specimen_stiffness`` scale the true substructures' tangent
    stiffness of the linearisation (e.g. 0.5: a trilinear storey's second branch);
    ``sampled=False`` leaves out the sampled loop.

    Raises
    ------
    DescriptionError, DesignError, AnalysisError
    """
    d = _description(description, overrides)
    return _arrays(json.loads(_dss.analyze_stability(d, pade_order, numerical_stiffness, specimen_stiffness, sampled)))


def rlocus(
    description: Source,
    overrides: Overrides = None,
    *,
    beta_max: float = 300.0,
    n: int = 150,
    pade_order: int = 8,
) -> Dict[str, Any]:
    """Root loci of the loops over the controller gain β from 0 to ``beta_max`` (``dss analyze
    rlocus``'s ``rlocus.json``), as a dict; lists of numbers become numpy arrays.

    Raises
    ------
    DescriptionError, DesignError, AnalysisError
    """
    d = _description(description, overrides)
    return _arrays(json.loads(_dss.rlocus(d, beta_max, n, pade_order)))


class SweepResult(NamedTuple):
    """A robustness sweep (:func:`sweep`)."""

    #: One row per cell (the columns of ``sweep.csv``): a DataFrame, or a list of dicts
    #: without pandas.
    cells: Any
    #: ``sweep.json`` as a dict (axes, delays, schemes, wall time, …).
    result: Dict[str, Any]


def sweep(
    description: Source,
    overrides: Overrides = None,
    *,
    params: Sequence[str] = ("design.physical.damping", "design.physical.stiffness"),
    range: Tuple[float, float] = (0.1, 10.0),
    range_y: Optional[Tuple[float, float]] = None,
    n: int = 40,
    delays: Iterable[float] = (),
    schemes: Sequence[str] = ("lsc", "nlsc"),
    virtual_tests: bool = True,
    linear: bool = True,
    pade_order: int = 8,
    numerical_stiffness: float = 1.0,
    specimen_stiffness: float = 1.0,
) -> SweepResult:
    """Robustness map over multipliers of one or two values of the description and the rig's
    delay (``dss sweep``): for every cell and scheme the linear verdict and the full nonlinear
    virtual test. Cells run in parallel; the GIL is released and Ctrl-C stops the sweep.

    Raises
    ------
    DescriptionError, AnalysisError
    """
    d = _description(description, overrides)
    text = _dss.sweep(
        d,
        list(params),
        tuple(range),
        None if range_y is None else tuple(range_y),
        n,
        [float(x) for x in delays],
        list(schemes),
        virtual_tests,
        linear,
        pade_order,
        numerical_stiffness,
        specimen_stiffness,
    )
    result = json.loads(text)
    cells = result.pop("cells")
    try:
        import pandas as pd  # noqa: PLC0415

        frame: Any = pd.DataFrame(cells)
    except ImportError:
        frame = cells
    return SweepResult(frame, result)


def identify(
    path: Optional[PathLike] = None,
    *,
    u: Any = None,
    x_p: Any = None,
    f_p: Any = None,
    sample_time: Optional[float] = None,
    segment: Optional[int] = None,
    servo_valve: bool = False,
    interpolation: Optional[str] = None,
) -> Dict[str, Any]:
    """Identify the actuator (a, τ) and the specimen (m_p, c_p, k_p) from white-noise data
    (``dss identify``): from a record file (``path``, the CSV of ``dss rig identify-test``) or
    from arrays ``u``, ``x_p``, ``f_p`` sampled at ``sample_time``.

    Returns ``identification.json`` as a dict, with ``"fragment"``: the config fragment (TOML)
    to paste into a description.

    Raises
    ------
    RecordError
        A malformed record (file and line).
    AnalysisError
        Results that are not physical or not supported by coherent data.
    """
    arr = lambda x: None if x is None else np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
    text, fragment = _dss.identify(
        None if path is None else os.fspath(path),
        arr(u),
        arr(x_p),
        arr(f_p),
        sample_time,
        segment,
        servo_valve,
        interpolation,
    )
    out = json.loads(text)
    out["fragment"] = fragment
    return out
