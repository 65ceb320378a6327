#!/bin/sh
# The RTHS benchmark problem (Silva et al. 2020) with dss. Its numbers (the four partitioning
# cases and the three records) are read from $DSS_SHARED_DIR/rths-benchmark/ and are not part of
# this repository; each run of the campaign is an ordinary dss test description, and
# `dss benchmark rths` writes the nominal one of each case and scheme into its output folder
# (OUT/case-N-SCHEME.toml), which `dss simulate` and `dss analyze stability` take as they are.
set -e
: "${DSS_SHARED_DIR:?set DSS_SHARED_DIR to the folder holding rths-benchmark/}"
DSS=${DSS:-target/release/dss}

# The full campaign: 4 cases x 4 inputs x (1 nominal + 20 perturbed) x HS/LSC/NLSC, with the
# benchmark's sensor noise; trials.csv and summary.json (median, 95th percentile, worst) and the
# figures rths-criteria.png, rths-tracking-*.png, rths-floors-*.png (--no-plots: none).
$DSS benchmark rths --out out/rths

# Without sensor noise, with the error-loop parameters chosen for this plant (docs/validation.md).
$DSS benchmark rths --no-noise --beta 600 --b 150 --corner 8000 --schemes lsc --out out/rths-ideal

# One nominal run, then its description on its own: a virtual test with figures, and the
# sampled loop's stability analysis of the same description.
$DSS benchmark rths --cases 1 --inputs elcentro --trials 0 --schemes nlsc --out out/rths-one
$DSS simulate out/rths-one/case-1-nlsc.toml --out out/rths-one/simulate
$DSS analyze stability out/rths-one/case-1-nlsc.toml

# A Monte Carlo of 10,000 perturbed plants of one case and input.
$DSS benchmark rths --cases 2 --inputs elcentro --schemes nlsc --trials 10000 --out out/rths-mc
