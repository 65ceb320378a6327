"""The RTHS benchmark problem (Silva et al. 2020) from Python: :func:`benchmark_rths`, the
library function that ``dss benchmark rths`` calls (``dss_analysis::rths::campaign``)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Union

import numpy as np

from . import _dss

__all__ = ["BenchmarkResult", "benchmark_rths"]

INPUTS = ("elcentro", "kobe", "morgan-hill", "chirp")
SCHEMES = ("hs", "lsc", "nlsc")


class BenchmarkResult(NamedTuple):
    """The RTHS benchmark's runs (:func:`benchmark_rths`)."""

    #: One row per run, the columns of ``trials.csv``: ``case``, ``input``, ``trial`` (0
    #: nominal), ``scheme``, ``outcome``, ``void``, ``J1_ms``, ``J2_pct`` … ``J9_pct``,
    #: ``J2_noise_floor_pct``, ``command_roughness_ratio``, ``peak_command_m``, ``peak_force_N`` and the drawn parameters
    #: (``rig.specimen.stiffness``, ``rig.transfer.a3``, …). A DataFrame (a dict of numpy
    #: arrays without pandas).
    trials: Any
    #: The percentiles of ``summary.json``: one row per case, input, scheme and ``statistic``
    #: (``median``, ``p95``, ``worst``, over the trials that are not void) with ``trials``,
    #: ``void`` and the figures' columns. A DataFrame (a list of dicts without pandas).
    summary: Any
    #: The files written when ``out`` was given (``trials.csv``, ``summary.json``, the figures),
    #: else empty.
    files: List[str]


def _shared(shared_dir: Optional[Union[str, "os.PathLike[str]"]]) -> str:
    d = shared_dir if shared_dir is not None else os.environ.get("DSS_SHARED_DIR")
    if not d:
        raise ValueError(
            "benchmark_rths: the benchmark's numbers are needed: give shared_dir (the folder holding "
            "rths-benchmark/) or set DSS_SHARED_DIR"
        )
    return os.fspath(d)


def _num(v: Any) -> float:
    return math.nan if v is None else float(v)


def benchmark_rths(
    shared_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
    *,
    cases: Sequence[int] = (1, 2, 3, 4),
    inputs: Sequence[str] = INPUTS,
    trials: int = 20,
    schemes: Sequence[str] = SCHEMES,
    noise: bool = True,
    seed: int = 123,
    beta: Union[float, str] = "auto",
    b: Optional[float] = None,
    corner: Optional[float] = None,
    hs_order: int = 0,
    hs_horizon: float = 0.0,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    plots: bool = True,
    force: bool = False,
) -> BenchmarkResult:
    """Run the RTHS benchmark problem (Silva, Gomez, Maghareh, Dyke & Spencer 2020) as
    ``dss benchmark rths`` does, through the same library function: a 3-storey frame whose
    first-storey column is tested on the benchmark's servo-hydraulic actuator (control–structure
    interaction), the rest simulated at 4096 Hz; ``cases`` × ``inputs`` × (1 nominal +
    ``trials`` perturbed plants) × ``schemes``, designed from the nominal models, evaluated by
    J1–J9 against the reference structure, with the 8,900 N capacity check.

    Parameters
    ----------
    shared_dir
        The shared data folder holding ``rths-benchmark/`` (default ``$DSS_SHARED_DIR``).
    cases
        Partitioning cases, 1 to 4.
    inputs
        ``"elcentro"``, ``"kobe"``, ``"morgan-hill"`` (the records at 0.4 of their amplitude),
        ``"chirp"`` (0 → 10 Hz).
    trials
        Perturbed trials after the nominal one (the plant's a3, β1, β2 and k_e drawn from the
        benchmark's distributions with ``seed``).
    schemes
        ``"hs"``, ``"lsc"``, ``"nlsc"``.
    noise
        The benchmark's sensor noise (``False``: ideal sensors, the 18-bit converters kept).
    seed
        Seed of the perturbations and of the sensor noise.
    beta, b, corner
        The LSC/NLSC error loop's β (1/s), b (1/s) and the properness low-pass' corner (rad/s).
        ``beta="auto"`` (the default, as the CLI's ``--beta auto``): dss chooses all three per
        case and scheme from the sampled loop's margins over the campaign's perturbed plants
        (``dss tune``); with a numeric ``beta``, ``b`` defaults to β/4 and ``corner`` to 10β.
    hs_order, hs_horizon
        HS: the polynomial extrapolation's order (0: none) and horizon (s).
    out
        A folder: also write there what the CLI's ``--out`` gets, by the same function:
        ``trials.csv``, ``summary.json``, the figures (``rths-*.png``), the chirp's samples, the
        nominal descriptions (``case-N-SCHEME.toml``) and the folder's manifest
        (``.dss-run.json``). A folder holding files dss did not write is refused (:class:`dss.Error`
        naming them) unless ``force``.
    plots
        With ``out``: write the figures (the CLI's ``--no-plots`` is ``plots=False``).
    force
        With ``out``: write into a folder that holds other files (the CLI's ``--force``).

    Returns
    -------
    BenchmarkResult
        ``(trials, summary, files)``.

    The runs go in parallel on all cores with the GIL released; Ctrl-C stops the campaign
    before its next run and raises ``KeyboardInterrupt``.

    Raises
    ------
    RecordError
        The benchmark's files are missing or malformed (the file and line).
    AnalysisError
        An unknown input; ``ValueError``: a case out of 1–4, an unknown scheme.
    """
    shared = _shared(shared_dir)
    args = (
        [int(c) for c in cases],
        [str(i) for i in inputs],
        int(trials),
        [str(s) for s in schemes],
        bool(noise),
        int(seed),
        None if beta == "auto" else float(beta),
        None if b is None else float(b),
        None if corner is None else float(corner),
        int(hs_order),
        float(hs_horizon),
    )
    if out is not None:
        work = os.fspath(out)
        (names, cols, text), groups, files = _dss.benchmark_rths(shared, work, *args, True, bool(plots), bool(force))
    else:
        with tempfile.TemporaryDirectory(prefix="dss-rths-") as work:
            (names, cols, text), groups, files = _dss.benchmark_rths(shared, work, *args, False)
    data: Dict[str, Any] = {n: np.asarray(c, dtype=np.float64) for n, c in zip(names, cols)}
    for n, v in text:
        data[n] = np.asarray(v, dtype=object)
    data["case"] = data["case"].astype(np.int64)
    data["trial"] = data["trial"].astype(np.int64)
    data["void"] = data["void"].astype(bool)
    order = ["case", "input", "trial", "scheme", "outcome", "void"] + [n for n in names if n not in ("case", "trial", "void")]
    data = {n: data[n] for n in order}
    rows = []
    for g in json.loads(groups):
        for stat in ("median", "p95", "worst"):
            row: Dict[str, Any] = {
                "case": g["case"],
                "input": g["input"],
                "scheme": g["scheme"],
                "statistic": stat,
                "trials": g["trials"],
                "void": g["void"],
            }
            row.update({n: _num(v) for n, v in zip(g["names"], g[stat])})
            rows.append(row)
    try:
        import pandas as pd  # noqa: PLC0415
    except ImportError:
        return BenchmarkResult(data, rows, list(files))
    return BenchmarkResult(pd.DataFrame(data), pd.DataFrame(rows), list(files))
