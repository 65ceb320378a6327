"""dss — real-time dynamic substructuring tests from Python.

The dss crates (Rust) behind a Python API, for the people who script their tests with numpy,
pandas, python-control and Jupyter:

* :func:`load` — a test description from a TOML file, a TOML string or a dict, with overrides
  (the CLI's ``--set``);
* :func:`design` — the LSC/NLSC design: every transfer function as num/den arrays
  (``control.TransferFunction`` objects too when python-control is installed) and the runtime
  filters as second-order sections;
* :func:`simulate` — a virtual test: the time series as a pandas DataFrame (numpy arrays without
  pandas) and the summary as a dict, exactly the CLI's ``timeseries.csv`` and ``summary.json``
  (and with ``out=`` the CLI's whole output folder: files, figures, ``report.html``);
* :func:`analyze_stability`, :func:`rlocus`, :func:`sweep`, :func:`identify` — the analyses;
* :func:`load_motion`, :func:`motion` — ground motions from files or arrays;
* :func:`benchmark_rths` — the RTHS benchmark problem (Silva et al. 2020), as ``dss benchmark
  rths``: the per-trial J1–J9 and their percentiles;
* :func:`campaign` — thousands of virtual tests over records, scale factors, estimates, delays
  and perturbed plants, in parallel locally or on a ``dask.distributed`` cluster, written to
  Parquet as they finish and resumable.

Long calls release the GIL and stop on Ctrl-C (``KeyboardInterrupt``). Errors are exceptions of
one class per kind (:class:`DescriptionError`, :class:`RecordError`, :class:`DesignError`,
:class:`AnalysisError`, :class:`UnstableTestError`, all :class:`Error`) with dss's own message
and the ``file``, ``line`` and ``key`` where dss knows them.

Units are SI throughout; column and key names carry their unit as a suffix (``x_n_m``,
``f_p_N``). See ``docs/python.md``.
"""

from ._dss import (
    AnalysisError,
    DescriptionError,
    DesignError,
    Description,
    Error,
    Motion,
    RecordError,
    UnstableTestError,
    __version__,
)
from ._api import (
    Design,
    Simulation,
    SweepResult,
    TransferFunction,
    analyze_stability,
    design,
    identify,
    load,
    load_motion,
    motion,
    rlocus,
    simulate,
    sweep,
)
from .benchmark import BenchmarkResult, benchmark_rths
from .campaign import CampaignResult, campaign, cell_seed

__all__ = [
    "AnalysisError",
    "BenchmarkResult",
    "CampaignResult",
    "Description",
    "DescriptionError",
    "Design",
    "DesignError",
    "Error",
    "Motion",
    "RecordError",
    "Simulation",
    "SweepResult",
    "TransferFunction",
    "UnstableTestError",
    "__version__",
    "analyze_stability",
    "benchmark_rths",
    "campaign",
    "cell_seed",
    "design",
    "identify",
    "load",
    "load_motion",
    "motion",
    "rlocus",
    "simulate",
    "sweep",
]
