"""Benchmark of dss.campaign (issue 11 §2; figures in docs/benchmarks.md).

    target/py-venv/bin/python scripts/bench-campaign.py [--cells 10000] [--what all|local|scaling|dask|dask-paired] [--repeat 10]

* `local`: N virtual tests of the paper's 40 s test (examples/enokida2016.toml, NLSC and LSC,
  a grid over the estimates of c_p, k_p and the rig's delay) on threads of this process, one per
  core: the wall time (goal: 10,000 tests in ≤ 2 min on 2 cores).
* `scaling`: the same cells on 1 and on 2 workers (threads): efficiency = T1 / (2·T2)
  (goal ≥ 90 %).
* `dask`: the same cells on a LocalCluster of 1 worker process (1 thread) against the local run
  on 1 thread: the Dask path's overhead per cell over the cell's own time (goal ≤ 5 %), and on
  2 worker processes.
* `dask-paired`: the same comparison as `dask`, repeated `--repeat` times with the local and the
  Dask run interleaved (local, Dask, local, Dask, ...) on one LocalCluster kept up, so that a drift
  of the machine's speed falls on both; prints every pair and the medians of the local times, the
  Dask times and the pairs' overheads. This VM's single-core speed moves by up to 25 % within
  minutes, which one pair of runs cannot separate from a 5 % overhead.

Prints one line per measurement and `uptime` (the machine's load) first and last.
"""

import argparse
import os
import subprocess
import time
from pathlib import Path

import numpy as np

import dss

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "enokida2016.toml"


def grid(n):
    # n cells: 2 schemes × 5 delays × k × k estimate multipliers (k² ≈ n/10), cut to n.
    k = max(1, int(np.ceil(np.sqrt(n / 10))))
    return dict(
        estimates={
            "design.physical.damping": list(np.geomspace(0.5, 2.0, k)),
            "design.physical.stiffness": list(np.geomspace(0.5, 2.0, k)),
        },
        delays=[0.004, 0.005, 0.006, 0.007, 0.008],
        schemes=["lsc", "nlsc"],
    ), 2 * 5 * k * k


def run(n, **kw):
    axes, total = grid(n)
    t = time.perf_counter()
    r = dss.campaign(EXAMPLE, progress=False, **axes, **kw)
    wall = time.perf_counter() - t
    assert len(r.frame) == total
    return wall, total, r


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, default=10000)
    ap.add_argument("--what", default="all")
    ap.add_argument("--repeat", type=int, default=10, help="pairs of runs for --what dask-paired")
    a = ap.parse_args()
    print("uptime:", uptime())
    print("cores:", os.cpu_count())
    if a.what in ("all", "local"):
        wall, n, r = run(a.cells)
        print(f"local, {os.cpu_count()} threads: {n} tests of 40 s in {wall:.1f} s "
              f"({1e3 * wall / n:.2f} ms a test; outcomes {r.summary['outcomes']})")
    if a.what in ("all", "scaling"):
        m = max(200, a.cells // 10)
        t1, n, _ = run(m, workers=1)
        t2, _, _ = run(m, workers=2)
        print(f"scaling, {n} tests: 1 thread {t1:.2f} s, 2 threads {t2:.2f} s, efficiency {100 * t1 / (2 * t2):.1f} %")
    if a.what in ("all", "dask"):
        from dask.distributed import Client, LocalCluster

        m = max(200, a.cells // 10)
        t_local, n, _ = run(m, workers=1)
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                              dashboard_address=None) as c, Client(c) as client:
                run(20, client=client)  # warm the workers (import, description)
                t_dask, _, _ = run(m, client=client)
            if workers == 1:
                over = (t_dask - t_local) / n
                print(f"dask, 1 worker process: {n} tests in {t_dask:.2f} s against {t_local:.2f} s on 1 local thread: "
                      f"overhead {1e3 * over:.3f} ms a cell = {100 * over / (t_local / n):.1f} % of a cell ({1e3 * t_local / n:.2f} ms)")
            else:
                print(f"dask, 2 worker processes: {n} tests in {t_dask:.2f} s; efficiency against 1 local thread "
                      f"{100 * t_local / (2 * t_dask):.1f} %")
    if a.what == "dask-paired":
        dask_paired(max(200, a.cells // 10), a.repeat)
    print("uptime:", uptime())


def dask_paired(m, repeat):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as c, Client(c) as client:
        run(20, client=client)  # warm the worker (import, description)
        run(20, workers=1)
        local, remote, over = [], [], []
        for i in range(repeat):
            t_local, n, _ = run(m, workers=1)
            t_dask, _, _ = run(m, client=client)
            local.append(t_local)
            remote.append(t_dask)
            over.append((t_dask - t_local) / t_local)
            print(f"pair {i + 1}/{repeat}: {n} tests, 1 local thread {t_local:.2f} s, 1 Dask worker {t_dask:.2f} s, "
                  f"overhead {100 * over[-1]:+.1f} %", flush=True)
    med = np.median
    print(f"dask-paired, {repeat} pairs of {n} tests: median local {med(local):.2f} s "
          f"({1e3 * med(local) / n:.2f} ms a cell), median Dask {med(remote):.2f} s; "
          f"overhead per pair: median {100 * med(over):+.1f} %, min {100 * min(over):+.1f} %, "
          f"max {100 * max(over):+.1f} %; median Dask over median local {100 * (med(remote) / med(local) - 1):+.1f} %")


if __name__ == "__main__":
    main()
