#!/usr/bin/env bash
# The live console's cost to the real-time loop, measured in ONE run (issue 13 §1): one loopback
# `dss run` with the console up and a client reading its event stream all along (curl -N
# /events, as a browser would), the console's streaming switched on and off in alternating
# blocks of BLOCK seconds of test time (the diagnostic `--console-blocks BLOCK`, hidden from
# --help; dss_rt::console::blocks). dss prints the totals per state and the paired differences
# (on − off) of missed deadlines, lateness p99 and the loop thread's own CPU time per step, and
# writes every block's figures to DIR/console_blocks.json (kept: the script prints where).
# Usage: [PRIO=N] scripts/console_lateness.sh [DSS_BINARY] [SECONDS] [BLOCK]
# PRIO: the SCHED_FIFO priority of the loop and of the rig server's tick (realtime.priority,
# --priority; default 0 = normal scheduling). The loop line says whether it was granted.
set -euo pipefail
cd "$(dirname "$0")/.."
DSS="${1:-target/release/dss}"
SECS="${2:-60}"
BLOCK="${3:-1.5}"
PRIO="${PRIO:-0}"
R="--set realtime.priority=$PRIO --set safety.max_lateness=10 --set safety.link_loss=1000000 --set safety.spike_force=1e9 --set safety.spike_displacement=1 --set safety.velocity=100 --set safety.tracking_error=1 --set realtime.watchdog=1.0 --set realtime.max_rtt=1.0 --set realtime.latency_probe=0.2 --set realtime.max_wake_lateness=1.0 --set ground_motion.scale=0.3"
OUT="$(mktemp -d)"
port=9391
cport=8391
uptime
"$DSS" rig serve examples/realtime-loopback.toml --once --priority "$PRIO" --listen 127.0.0.1:$port \
    --set realtime.watchdog=1.0 --set realtime.session_timeout=5.0 >/dev/null 2>&1 &
rig=$!
sleep 0.5
( sleep 1; curl -sN --max-time "$((SECS + 20))" http://127.0.0.1:$cport/events >/dev/null 2>&1 || true ) &
reader=$!
# shellcheck disable=SC2086
/usr/bin/time -f "dss run: %U s user, %S s system, %e s wall" \
    "$DSS" run examples/realtime-loopback.toml --rig udp://127.0.0.1:$port --set duration="$SECS" \
    --no-plots -q --force --out "$OUT/run" --console 127.0.0.1:$cport --console-linger 0 \
    --console-wait 10 --console-blocks "$BLOCK" $R 2>&1 | grep -E "^loop:|^console blocks|^  on|^  off|priority|SCHED|dss run:" || true
wait "$rig" 2>/dev/null || true
kill "$reader" 2>/dev/null || true
uptime
echo "blocks: $OUT/run/console_blocks.json"
