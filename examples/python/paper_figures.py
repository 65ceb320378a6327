"""The paper's figures from Python, top to bottom (a notebook as a plain script).

Enokida, Stoten & Kajiwara (2016), J. Phys.: Conf. Ser. 744, 012039: the four virtual tests of
section 2.3 (LSC and NLSC with accurate and ×10 estimates of c_p, k_p: Figs. 5-8), the root
locus that chose β, a robustness map of the estimates, and a small campaign over delays.

    scripts/setup                                    # once: the venv with dss and matplotlib
    target/py-venv/bin/python examples/python/paper_figures.py [OUT_DIR]

With DSS_SHARED_DIR set (the shared folder), the tests run under the paper's record, JMA Kobe
N-S ×0.3; otherwise under dss's built-in seeded motion. Figures go to OUT_DIR (default
out/python-figures) as PNG.
"""

# %% set-up
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dss  # noqa: E402

HERE = Path(__file__).resolve().parent
EXAMPLE = HERE.parent / "enokida2016.toml"
POOR = HERE.parent / "enokida2016-poor.toml"
OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "out/python-figures")
OUT.mkdir(parents=True, exist_ok=True)

shared = os.environ.get("DSS_SHARED_DIR")
kobe = Path(shared) / "ground-motions" / "kobe.txt" if shared else None
if kobe is not None and kobe.exists():
    motion = dss.load_motion(kobe, scale=0.3)
else:
    motion = dss.Motion.builtin()
print(motion)

# %% the design: every transfer function as num/den, and as python-control objects
design = dss.design(EXAMPLE)
for name in ("G0", "G1", "G2", "Gu", "K_dd", "K_e", "K_sigma_dd"):
    tf = design.transfer_functions[name]
    print(f"{name:>10}: num {np.array2string(tf.num, precision=4)}  den {np.array2string(tf.den, precision=4)}")

# %% Figs. 5-8: LSC and NLSC, accurate and poor estimates
tests = {
    "Fig. 5: LSC, accurate estimates": (EXAMPLE, "lsc"),
    "Fig. 6: NLSC, accurate estimates": (EXAMPLE, "nlsc"),
    "Fig. 7: LSC, c_p and k_p estimated x10": (POOR, "lsc"),
    "Fig. 8: NLSC, c_p and k_p estimated x10": (POOR, "nlsc"),
}
results = {}
for title, (path, scheme) in tests.items():
    ts, summary = dss.simulate(path, motion, scheme=scheme)
    results[title] = (ts, summary)
    o = summary["outcome"]
    print(f"{title}: {o['kind']}, max |e| = {1e3 * summary['max_abs_error_m']:.2f} mm, "
          f"J2 = {summary['J2_percent']:.2f} %")

fig, axes = plt.subplots(4, 2, figsize=(13, 12), sharex="col")
for row, (title, (ts, summary)) in zip(axes, results.items()):
    t = ts["t_s"]
    row[0].plot(t, 1e3 * ts["x_n_m"], label="x_n (numerical)")
    row[0].plot(t, 1e3 * ts["x_p_m"], "--", label="x_p (physical)")
    if "x_n_reference_m" in ts:
        row[0].plot(t, 1e3 * ts["x_n_reference_m"], ":", label="monolithic reference")
    row[0].set_ylabel("mm")
    row[0].set_title(title, fontsize=10)
    row[1].plot(t, 1e3 * ts["e_m"], color="C3")
    row[1].set_ylabel("e = x_n - x_p (mm)")
    row[1].set_title(f"{summary['outcome']['kind']}, max |e| = {1e3 * summary['max_abs_error_m']:.2f} mm", fontsize=10)
axes[0][0].legend(fontsize=8)
for a in axes[-1]:
    a.set_xlabel("t (s)")
fig.tight_layout()
fig.savefig(OUT / "figs5-8-time-histories.png", dpi=110)

# %% hysteresis loops of the physical substructure (the measured force against x_p)
fig, axes = plt.subplots(1, 4, figsize=(16, 4), sharey=True)
for a, (title, (ts, _)) in zip(axes, results.items()):
    a.plot(1e3 * ts["x_p_m"], 1e-3 * ts["f_p_N"], lw=0.6)
    a.set_title(title.split(":")[0], fontsize=10)
    a.set_xlabel("x_p (mm)")
axes[0].set_ylabel("f_p (kN)")
fig.tight_layout()
fig.savefig(OUT / "hysteresis.png", dpi=110)

# %% the root locus that chose beta (section 2.3)
loci = dss.rlocus(EXAMPLE, n=120)
fig, ax = plt.subplots(figsize=(7, 6))
for locus in loci["loci"]:
    # poles[i]: the closed-loop poles at beta_per_s[i], as (re, im) rows.
    pts = np.concatenate([np.asarray(p, dtype=float).reshape(-1, 2) for p in locus["poles"]])
    ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.5, label=locus["name"])
ax.axvline(0, color="k", lw=0.5)
ax.set_xlabel("Re s (1/s)")
ax.set_ylabel("Im s (rad/s)")
ax.set_title("Root loci over beta")
ax.legend(fontsize=8)
fig.savefig(OUT / "rlocus.png", dpi=110)

# %% robustness: how far off may the estimates be? (a coarse dss sweep)
sweep = dss.sweep(EXAMPLE, n=12, schemes=["lsc", "nlsc"], linear=False)
fig, axes = plt.subplots(1, 2, figsize=(12, 5))
for a, scheme in zip(axes, ["lsc", "nlsc"]):
    c = sweep.cells[sweep.cells["scheme"] == scheme]
    grid = c.pivot(index="iy", columns="ix", values="max_abs_error_m").to_numpy()
    im = a.imshow(np.log10(1e3 * np.maximum(grid, 1e-9)), origin="lower", cmap="viridis",
                  extent=[-1, 1, -1, 1], aspect="auto")
    a.set_title(f"{scheme.upper()}: log10 max |e| (mm)")
    a.set_xlabel("log10 (c_p estimate multiplier)")
    a.set_ylabel("log10 (k_p estimate multiplier)")
    fig.colorbar(im, ax=a)
fig.tight_layout()
fig.savefig(OUT / "sweep.png", dpi=110)

# %% a campaign: both schemes over delays and perturbed specimens, 4 x 5 x 5 x 2 = 200 tests
result = dss.campaign(
    EXAMPLE,
    records=[motion],
    delays=[0.004, 0.006, 0.008, 0.010],
    plants={"rig.specimen.stiffness": [0.8, 0.9, 1.0, 1.1, 1.2], "rig.specimen.damping": [0.8, 0.9, 1.0, 1.1, 1.2]},
    schemes=["lsc", "nlsc"],
    seed=2016,
)
f = result.frame
fig, ax = plt.subplots(figsize=(7, 5))
for scheme, g in f.groupby("scheme"):
    ax.semilogy(1e3 * g["delay_s"], 1e3 * g["max_abs_error_m"], "o", alpha=0.5, label=scheme.upper())
ax.set_xlabel("rig delay tau (ms)")
ax.set_ylabel("max |e| (mm)")
ax.set_title("Campaign: specimen stiffness and damping +-20 %")
ax.legend()
fig.savefig(OUT / "campaign.png", dpi=110)
print(result.summary)
print(f"figures in {OUT}")
