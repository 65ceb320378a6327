"""Campaigns: many virtual tests over records, scale factors, estimate multipliers, delays and
perturbed plants, run in parallel locally or on a ``dask.distributed`` cluster.

Every cell is one virtual test, run by the same code as ``dss sweep``'s cells
(``dss_analysis::cell``): the description with the cell's overrides, against the virtual rig,
streamed into the evaluation criteria. A cell is a pure function of the description and its
overrides, the sensor-noise seed among them (``rig.seed``, from the campaign's seed and the
cell's index: :func:`cell_seed`), so a campaign gives bit-identical rows wherever its cells run.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import os
import sys
import threading
import time
from typing import Any, Dict, Iterable, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _dss
from ._api import Source, _description, _toml_value

__all__ = ["CampaignResult", "campaign", "cell_seed"]

_MASK63 = (1 << 63) - 1
_MASK64 = (1 << 64) - 1


def cell_seed(seed: int, index: int) -> int:
    """The sensor-noise seed of cell ``index`` of a campaign with seed ``seed``: SplitMix64 of
    ``seed·φ + index`` (φ = 0x9E3779B97F4A7C15), cut to 63 bits (a TOML integer)."""
    z = (int(seed) * 0x9E3779B97F4A7C15 + int(index) + 1) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return (z ^ (z >> 31)) & _MASK63


# ---------------------------------------------------------------------------------------------
# what a worker needs (picklable), and its caches


class _Spec(NamedTuple):
    """The campaign as a worker sees it: the description's text and overrides, the records."""

    token: str
    text: str
    origin: str
    base_dir: str
    overrides: Tuple[str, ...]
    records: Tuple[Any, ...]  # None | ("file", path, opts) | ("array", acc, dt, name)
    j1: bool
    linear: bool


_cache_lock = threading.Lock()
_descriptions: Dict[str, Any] = {}
_motions: Dict[Tuple[str, int], Any] = {}


def _worker_description(spec: _Spec) -> Any:
    with _cache_lock:
        d = _descriptions.get(spec.token)
        if d is None:
            d = _dss.Description.from_text(spec.text, spec.origin, spec.base_dir, list(spec.overrides))
            _descriptions[spec.token] = d
        return d


def _worker_motion(spec: _Spec, i: int) -> Any:
    rec = spec.records[i]
    if rec is None:
        return None
    with _cache_lock:
        m = _motions.get((spec.token, i))
        if m is None:
            if rec[0] == "file":
                _, path, opts = rec
                m = _dss.Motion.load(
                    path,
                    opts.get("column", 1),
                    opts.get("time_column"),
                    opts.get("units"),
                    opts.get("scale"),
                    opts.get("dt"),
                    opts.get("force_dt", False),
                    opts.get("force_units", False),
                )
            else:
                _, acc, dt, name = rec
                m = _dss.Motion(np.asarray(acc, dtype=np.float64), float(dt), name, None)
            _motions[(spec.token, i)] = m
        return m


_OUTCOME_COLUMNS = ("outcome", "cause", "stopped_at_s", "reason")


def _row(cell: Dict[str, Any], result: Dict[str, Any]) -> Dict[str, Any]:
    row = {k: v for k, v in cell.items() if k != "overrides"}
    if "error" in result:
        row.update(outcome="error", cause=None, stopped_at_s=math.nan, reason=None, error=result["error"])
        return row
    o = result.pop("outcome")
    row.update(outcome=o["kind"], cause=o.get("cause"), stopped_at_s=o["at_s"], reason=o["reason"], error=None)
    drifts = result.pop("peak_drift_m")
    row.update(result)
    for j, v in enumerate(drifts):
        row[f"peak_drift_{j}_m"] = v
    return row


class _Work(NamedTuple):
    """A batch as a worker receives it: per cell only its overrides, record and scale (the
    campaign itself reaches the worker once: :class:`_Spec`)."""

    first: int
    overrides: Tuple[Tuple[str, ...], ...]
    records: Tuple[int, ...]
    scales: Tuple[float, ...]


def _work(cells: List[Dict[str, Any]]) -> _Work:
    return _Work(
        cells[0]["index"],
        tuple(c["overrides"] for c in cells),
        tuple(c["record_index"] for c in cells),
        tuple(c["scale"] for c in cells),
    )


def _compute(spec: _Spec, work: _Work) -> str:
    """Run a batch's cells (on a worker, one native call without the GIL): their results as one
    JSON array, in order. The rows are assembled where the campaign runs (:func:`_rows`), so
    that only this compact text travels back."""
    d = _worker_description(spec)
    used = sorted(set(work.records))
    motions = [_worker_motion(spec, i) for i in used]
    at = {r: j for j, r in enumerate(used)}
    return _dss.run_cells(d, [list(o) for o in work.overrides], [at[r] for r in work.records], list(work.scales), motions, spec.j1, spec.linear, 8)


def _rows(cells: List[Dict[str, Any]], text: str) -> List[Dict[str, Any]]:
    results = json.loads(text)
    if len(results) != len(cells):
        raise RuntimeError(f"campaign: a batch of {len(cells)} cells came back with {len(results)} rows (a bug: please report it)")
    return [_row(c, r) for c, r in zip(cells, results)]


def _run_batch(spec: _Spec, cells: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """Run cells: one row per cell, in order."""
    return _rows(cells, _compute(spec, _work(cells)))


#: The campaigns a Dask worker process knows (token → spec), installed once per worker by
#: :class:`dss._dask.SpecPlugin`.
_worker_specs: Dict[str, _Spec] = {}


def _compute_on_worker(token: str, work: _Work) -> str:
    """A Dask task: :func:`_compute` with the campaign that the worker plugin installed."""
    spec = _worker_specs.get(token)
    if spec is None:
        raise RuntimeError(f"campaign {token}: this worker has no description (its plugin was not installed)")
    return _compute(spec, work)


# ---------------------------------------------------------------------------------------------
# the cells


Axis = Union[Sequence[Any], Tuple[float, float]]


def _record_spec(r: Any) -> Tuple[Any, str]:
    """A record as a worker loads it, and its label."""
    if r is None:
        return None, "description"
    if isinstance(r, _dss.Motion):
        return ("array", np.asarray(r.acc), r.dt, r.name), r.name
    if isinstance(r, tuple) and len(r) == 2 and not isinstance(r[0], (str, os.PathLike)):
        acc, dt = r
        return ("array", np.asarray(acc, dtype=np.float64), float(dt), "memory"), "memory"
    if isinstance(r, Mapping):
        opts = dict(r)
        path = os.path.abspath(os.fspath(opts.pop("path")))
        return ("file", path, opts), os.path.basename(path)
    path = os.path.abspath(os.fspath(r))
    return ("file", path, {}), os.path.basename(path)


def _value_at(table: Mapping[str, Any], key: str) -> float:
    cur: Any = table
    for part in key.split("."):
        if isinstance(cur, list):
            cur = cur[int(part)]
        elif isinstance(cur, Mapping) and part in cur:
            cur = cur[part]
        else:
            raise KeyError(key)
    if isinstance(cur, bool) or not isinstance(cur, (int, float)):
        raise KeyError(key)
    return float(cur)


def _is_range(a: Any) -> bool:
    return isinstance(a, tuple) and len(a) == 2 and all(isinstance(x, (int, float)) for x in a)


def _draw(rng: np.random.Generator, axis: Any, log: bool) -> Any:
    if _is_range(axis):
        lo, hi = float(axis[0]), float(axis[1])
        if log:
            return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        return float(rng.uniform(lo, hi))
    seq = list(axis)
    return seq[int(rng.integers(len(seq)))]


def _grid_values(axis: Any, name: str) -> List[Any]:
    if _is_range(axis):
        raise ValueError(f"campaign: {name}: a range (lo, hi) needs sample=N (a random sample); give a list for a grid")
    return list(axis)


def _cells(
    table: Mapping[str, Any],
    n_records: int,
    labels: List[str],
    scales: Axis,
    estimates: Mapping[str, Axis],
    delays: Optional[Axis],
    plants: Mapping[str, Axis],
    schemes: Optional[Sequence[str]],
    sample: Optional[int],
    seed: int,
) -> List[Dict[str, Any]]:
    keys = list(estimates) + list(plants)
    bases = {}
    for k in keys:
        try:
            bases[k] = _value_at(table, k)
        except (KeyError, IndexError, ValueError):
            raise ValueError(f"campaign: `{k}` is not a number in the description (give a dotted key to a numeric value)") from None
    axes_mult = {**estimates, **plants}
    combos: Iterable[Tuple[Any, ...]]
    if sample is None:
        combos = itertools.product(
            range(n_records),
            _grid_values(scales, "scales"),
            *[_grid_values(axes_mult[k], k) for k in keys],
            [None] if delays is None else _grid_values(delays, "delays"),
            [None] if not schemes else list(schemes),
        )
    else:
        if sample < 1:
            raise ValueError(f"campaign: sample must be a positive number of cells, got {sample}")

        def draws() -> Iterable[Tuple[Any, ...]]:
            for i in range(sample):
                rng = np.random.default_rng([int(seed), i])
                yield (
                    int(rng.integers(n_records)),
                    _draw(rng, scales, False),
                    *[_draw(rng, axes_mult[k], True) for k in keys],
                    None if delays is None else _draw(rng, delays, False),
                    None if not schemes else _draw(rng, list(schemes), False),
                )

        combos = draws()
    cells = []
    for i, (r, scale, *rest) in enumerate(combos):
        mults, delay, scheme = rest[: len(keys)], rest[len(keys)], rest[len(keys) + 1]
        s = cell_seed(seed, i)
        overrides = [f"{k}={_toml_value(bases[k] * float(m))}" for k, m in zip(keys, mults)]
        cell: Dict[str, Any] = {"index": i, "record_index": r, "record": labels[r], "scale": float(scale)}
        for k, m in zip(keys, mults):
            cell[f"{k}_multiplier"] = float(m)
        if delay is not None:
            overrides.append(f"rig.delay={_toml_value(float(delay))}")
            cell["delay_s"] = float(delay)
        if scheme is not None:
            overrides.append(f"controller.scheme={_toml_value(scheme)}")
            cell["scheme"] = scheme
        overrides.append(f"rig.seed={s}")
        cell["seed"] = s
        cell["overrides"] = tuple(overrides)
        cells.append(cell)
    return cells


# ---------------------------------------------------------------------------------------------
# Parquet parts


def _token(spec_parts: Any) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(spec_parts, sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


class _Store:
    """A campaign's Parquet folder: ``campaign.json`` (what the campaign is) and one
    ``part-NNNNNNNNN.parquet`` per finished batch, each written whole (temporary file, renamed)."""

    def __init__(self, path: str, token: str, n: int, resume: bool):
        import pyarrow  # noqa: F401, PLC0415

        self.path = os.fspath(path)
        os.makedirs(self.path, exist_ok=True)
        meta = os.path.join(self.path, "campaign.json")
        parts = self.parts()
        if os.path.exists(meta):
            with open(meta) as f:
                m = json.load(f)
            if m.get("token") != token:
                raise ValueError(
                    f"campaign: {self.path} holds another campaign (token {m.get('token')}, this one {token}); "
                    "give another folder or remove it"
                )
            if not resume and parts:
                raise ValueError(f"campaign: {self.path} holds {len(parts)} parts of this campaign; pass resume=True to go on, or remove them")
        elif parts:
            raise ValueError(f"campaign: {self.path} holds Parquet parts without campaign.json; give another folder")
        tmp = meta + ".tmp"
        with open(tmp, "w") as f:
            json.dump({"token": token, "cells": n, "format": 1}, f)
        os.replace(tmp, meta)

    def parts(self) -> List[str]:
        return sorted(
            os.path.join(self.path, p) for p in os.listdir(self.path) if p.startswith("part-") and p.endswith(".parquet")
        )

    def read(self) -> Any:
        import pandas as pd  # noqa: PLC0415

        parts = self.parts()
        if not parts:
            return None
        return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)

    def write(self, rows: List[Dict[str, Any]]) -> None:
        import pandas as pd  # noqa: PLC0415

        first = rows[0]["index"]
        name = os.path.join(self.path, f"part-{first:09d}.parquet")
        tmp = os.path.join(self.path, f".part-{first:09d}.{os.getpid()}.tmp")
        pd.DataFrame(rows).to_parquet(tmp, index=False)
        os.replace(tmp, name)


# ---------------------------------------------------------------------------------------------
# progress


class _Progress:
    def __init__(self, total: int, initial: int, show: bool):
        self.bar = None
        self.total, self.done, self.show = total, initial, show
        if show:
            try:
                from tqdm.auto import tqdm  # noqa: PLC0415

                self.bar = tqdm(total=total, initial=initial, unit="test", desc="dss campaign")
            except ImportError:
                self.bar = None

    def update(self, n: int) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.show:
            print(f"\rdss campaign: {self.done}/{self.total}", end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.show:
            print(file=sys.stderr)


# ---------------------------------------------------------------------------------------------
# the campaign


class CampaignResult(NamedTuple):
    """A finished campaign (:func:`campaign`)."""

    #: One row per cell, sorted by ``index``: the cell's inputs (``record``, ``scale``, the
    #: ``<key>_multiplier`` columns, ``delay_s``, ``scheme``, ``seed``), its verdict
    #: (``outcome``, ``cause``, ``stopped_at_s``, ``reason``, ``error``), ``max_abs_error_m``,
    #: ``J1_ms``, ``J2_percent``, ``J3_percent``, the peaks and ``steps``.
    frame: Any
    #: Counts per outcome, cells run now and resumed, wall time, cells per second.
    summary: Dict[str, Any]


def _default_batch(n: int, workers: int) -> int:
    """Cells per task: about 8 tasks per worker (each task costs the Dask path a few
    milliseconds whatever its size), at most 128 cells (what a killed worker's running task
    loses, what Ctrl-C waits for)."""
    return max(1, min(128, math.ceil(n / (8 * max(1, workers)))))


def _batches(cells: List[Dict[str, Any]], size: int) -> List[List[Dict[str, Any]]]:
    return [cells[i : i + size] for i in range(0, len(cells), size)]


def campaign(
    description: Source,
    *,
    records: Optional[Sequence[Any]] = None,
    scales: Axis = (1.0,),
    estimates: Optional[Mapping[str, Axis]] = None,
    delays: Optional[Axis] = None,
    plants: Optional[Mapping[str, Axis]] = None,
    schemes: Optional[Sequence[str]] = None,
    sample: Optional[int] = None,
    seed: int = 0,
    overrides: Any = None,
    client: Any = None,
    workers: Optional[int] = None,
    batch: Optional[int] = None,
    parquet: Optional[Union[str, "os.PathLike[str]"]] = None,
    resume: bool = True,
    j1: bool = True,
    linear: bool = False,
    progress: bool = True,
) -> CampaignResult:
    """Run a campaign of virtual tests: a grid (default) or a random sample (``sample=N``) over
    records, scale factors, estimate multipliers, delays, perturbed plants and schemes.

    Parameters
    ----------
    description
        The base test (:func:`dss.load` takes it), e.g. ``"examples/enokida2016.toml"``.
    records
        Ground motions: paths (read as ``dss.load_motion`` reads them; a dict ``{"path": ...,
        "units": ..., "scale": ...}`` passes options), :class:`dss.Motion` objects, ``(acc,
        dt)`` pairs, or ``None`` for the description's own. Default: the description's.
    scales
        Factors on the record.
    estimates
        ``{key: multipliers}`` over the description's estimated models, e.g.
        ``{"design.physical.stiffness": [0.5, 1, 2]}``.
    delays
        Rig delays τ (s).
    plants
        ``{key: multipliers}`` over the true plant (the virtual rig and the numerical
        substructure), e.g. ``{"rig.specimen.stiffness": [0.9, 1.1]}``.
    schemes
        ``"hs"``, ``"lsc"``, ``"nlsc"`` (default: the description's).
    sample
        Draw ``sample`` cells at random instead of the grid: each value from its list, or from
        a range ``(lo, hi)`` (log-uniform for multipliers, uniform for scales and delays); cell
        ``i`` is drawn from ``numpy.random.default_rng([seed, i])``.
    seed
        The campaign's seed: the cells' sensor-noise seeds (:func:`cell_seed`) and the sample.
    client
        A ``dask.distributed.Client``: run the cells on its cluster (its workers need this
        package and the record files at the same paths). The description and the records go
        to each worker once (a worker plugin, removed at the end); a task carries only its
        cells' overrides and brings back one compact text. Default: threads of this process
        (``workers``, default the number of cores; the cells release the GIL).
    batch
        Cells per task (default: about 8 tasks per worker, at most 128 cells a task).
    parquet
        A folder: every finished batch is written there as a Parquet part at once, so that an
        interrupted campaign loses at most its running batches; run it again with the same
        arguments and it resumes where it stopped (``resume=True``).
    j1
        Compute J1 (a cross-correlation of 200 lags; about a fifth of a cell's time).
    linear
        Add the linear verdict of each cell's loop (``linear_stable``, ``sampled_spectral_radius``, …).
    progress
        Show a progress bar (tqdm if installed) and print the summary at the end.

    Returns
    -------
    CampaignResult
        ``(frame, summary)``: one row per cell (a pandas DataFrame; a list of dicts without
        pandas) and the summary.

    Ctrl-C stops a local campaign after the running batches (their rows are written to
    ``parquet`` first); a Dask campaign's futures are cancelled.
    """
    started = time.perf_counter()
    d = _description(description, overrides)
    table = d.to_dict()
    recs = [None] if records is None else list(records)
    if not recs:
        raise ValueError("campaign: records is empty")
    specs_labels = [_record_spec(r) for r in recs]
    rec_specs = tuple(s for s, _ in specs_labels)
    labels = [l for _, l in specs_labels]
    cells = _cells(table, len(recs), labels, scales, estimates or {}, delays, plants or {}, schemes, sample, seed)
    if not cells:
        raise ValueError("campaign: no cells (an axis is empty)")
    # Refuse a bad key or value before any cell runs: the first cell's description must load.
    d.with_overrides(list(cells[0]["overrides"]))
    rec_ids = [
        None if r is None else (r[0], r[1], r[2]) if r[0] == "file" else ("array", hashlib.sha256(np.ascontiguousarray(r[1]).tobytes()).hexdigest(), r[2])
        for r in rec_specs
    ]
    token = _token([d.text, d.origin, list(d.overrides), rec_ids, [c["overrides"] for c in cells], [c["scale"] for c in cells], [c["record_index"] for c in cells], j1, linear])
    spec = _Spec(token, d.text, d.origin, os.fspath(d.base_dir), tuple(d.overrides), rec_specs, j1, linear)

    store = _Store(os.fspath(parquet), token, len(cells), resume) if parquet is not None else None
    previous = store.read() if store is not None else None
    done = set() if previous is None else set(int(i) for i in previous["index"])
    todo = [c for c in cells if c["index"] not in done]

    n_workers = workers or (len(client.scheduler_info()["workers"]) if client is not None else os.cpu_count() or 1)
    if batch is None:
        batch = _default_batch(len(todo), n_workers)
    batches = _batches(todo, batch)
    bar = _Progress(len(cells), len(done), progress)
    rows: List[Dict[str, Any]] = []
    seen: set = set()

    def take(batch_rows: List[Dict[str, Any]]) -> None:
        for r in batch_rows:
            if r["index"] in seen:  # a re-run batch whose first result did arrive: keep one
                return
        seen.update(r["index"] for r in batch_rows)
        if store is not None:
            store.write(batch_rows)
        rows.extend(batch_rows)
        bar.update(len(batch_rows))

    try:
        if client is not None:
            _run_dask(client, spec, batches, take)
        else:
            _run_local(spec, batches, n_workers, take)
    finally:
        bar.close()

    frame = _assemble(previous, rows, len(cells))
    wall = time.perf_counter() - started
    summary = _summary(frame, len(rows), len(done), wall, n_workers, "dask" if client is not None else "local")
    if progress:
        print(_summary_text(summary), file=sys.stderr)
    return CampaignResult(frame, summary)


def _run_local(spec: _Spec, batches: List[List[Dict[str, Any]]], n_workers: int, take: Any) -> None:
    with cf.ThreadPoolExecutor(max_workers=n_workers) as pool:
        futures = [pool.submit(_run_batch, spec, b) for b in batches]
        try:
            for f in cf.as_completed(futures):
                take(f.result())
        except BaseException:
            for f in futures:
                f.cancel()
            # The batches that are running finish and are kept (written to Parquet).
            for f in futures:
                if not f.cancelled():
                    try:
                        take(f.result())
                    except BaseException:  # noqa: BLE001, S110
                        pass
            raise


def _run_dask(client: Any, spec: _Spec, batches: List[List[Dict[str, Any]]], take: Any) -> None:
    from dask.distributed import as_completed  # noqa: PLC0415

    from ._dask import install, uninstall  # noqa: PLC0415

    # The description and the records go to each worker once (a worker plugin: workers that
    # join later, e.g. the replacement of a killed one, get it too); a task carries only its
    # cells' overrides, records and scales, and brings back one JSON text.
    name = install(client, spec)
    try:
        futures = {
            client.submit(_compute_on_worker, spec.token, _work(b), key=f"dss-cells-{spec.token}-{b[0]['index']}",
                          pure=False, retries=2): b
            for b in batches
        }
        try:
            for f in as_completed(list(futures)):
                take(_rows(futures[f], f.result()))
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        uninstall(client, name)


def _assemble(previous: Any, rows: List[Dict[str, Any]], n: int) -> Any:
    try:
        import pandas as pd  # noqa: PLC0415
    except ImportError:
        out = sorted(rows, key=lambda r: r["index"])
        return out
    new = pd.DataFrame(rows)
    frame = new if previous is None else pd.concat([previous, new], ignore_index=True) if len(new) else previous
    frame = frame.sort_values("index", kind="stable").reset_index(drop=True)
    if frame["index"].duplicated().any():
        raise RuntimeError("campaign: a cell appears twice (a bug: please report it)")
    return frame


def _summary(frame: Any, ran: int, resumed: int, wall: float, workers: int, where: str) -> Dict[str, Any]:
    if isinstance(frame, list):
        outcomes: Dict[str, int] = {}
        for r in frame:
            outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
        n = len(frame)
    else:
        outcomes = {str(k): int(v) for k, v in frame["outcome"].value_counts().sort_index().items()}
        n = len(frame)
    return {
        "cells": n,
        "ran": ran,
        "resumed": resumed,
        "outcomes": outcomes,
        "wall_time_s": wall,
        "cells_per_s": ran / wall if wall > 0 else math.nan,
        "workers": workers,
        "where": where,
    }


def _summary_text(s: Dict[str, Any]) -> str:
    outs = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items())
    return (
        f"dss campaign: {s['cells']} cells ({s['ran']} run now, {s['resumed']} resumed) on {s['workers']} "
        f"{s['where']} workers in {s['wall_time_s']:.1f} s ({s['cells_per_s']:.1f} cells/s); {outs}"
    )
