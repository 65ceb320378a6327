#!/usr/bin/env bash
# Regenerate the figures of docs/analysis.md (docs/analysis/*.png) with the release `dss` binary.
# The PNGs are quantised to 128 colours with Pillow (optional; without it they are copied as drawn).
# Run from the repository root:  bash scripts/gen_analysis_figures.sh   (about 30 s on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p dss-cli
DSS=${CARGO_TARGET_DIR:-target}/release/dss
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$DSS" analyze rlocus examples/enokida2016.toml --out "$T/rlocus"
"$DSS" sweep examples/enokida2016.toml --out "$T/sweep" -q
"$DSS" sweep examples/enokida2016.toml --param design.physical.stiffness --range 0.1:10 --n 40 \
    --delays 0.001:0.016:16 --out "$T/sweep-delay" -q
"$DSS" rig identify-test examples/enokida2016.toml --out "$T/id/record.csv"
"$DSS" identify "$T/id/record.csv" --out "$T/fit"
mkdir -p docs/analysis
python3 - "$T" <<'PY'
import os, shutil, sys
src = sys.argv[1]
pairs = [("rlocus/rlocus-ideal.png", "rlocus-ideal.png"), ("rlocus/rlocus-lsc.png", "rlocus-lsc.png"),
         ("sweep/sweep-lsc.png", "sweep-lsc.png"), ("sweep/sweep-nlsc.png", "sweep-nlsc.png"),
         ("sweep-delay/sweep-lsc.png", "sweep-delay-lsc.png"),
         ("fit/bode-transfer.png", "bode-transfer.png"), ("fit/bode-specimen.png", "bode-specimen.png")]
try:
    from PIL import Image
except ImportError:
    Image = None
for a, b in pairs:
    out = os.path.join("docs/analysis", b)
    if Image is None:
        shutil.copy(os.path.join(src, a), out)
    else:
        im = Image.open(os.path.join(src, a)).convert("RGB")
        im.quantize(colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(out, optimize=True)
    print("wrote", out, os.path.getsize(out), "bytes")
PY
