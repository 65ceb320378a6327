#!/usr/bin/env bash
# Lateness of `dss run` with the live console off and on, one session, alternating (issue 13 §1).
# Usage: [PRIO=N] scripts/console_lateness.sh [DSS_BINARY] [SECONDS] [PAIRS]
# PRIO: the SCHED_FIFO priority of the loop and of the rig server's tick (realtime.priority,
# --priority; default 0 = normal scheduling, as the first measurements). With PRIO > 0 each run's
# line says whether it was granted ("SCHED_FIFO" in the loop line, or the warning).
# With the console on, a client reads the event stream all along (curl -N /events), as a browser
# would. Prints the loop line of each run; the figures go into docs/benchmarks.md by hand.
set -euo pipefail
cd "$(dirname "$0")/.."
DSS="${1:-target/release/dss}"
SECS="${2:-20}"
PAIRS="${3:-2}"
PRIO="${PRIO:-0}"
R="--set realtime.priority=$PRIO --set safety.max_lateness=10 --set safety.link_loss=1000000 --set safety.spike_force=1e9 --set safety.spike_displacement=1 --set safety.velocity=100 --set safety.tracking_error=1 --set realtime.watchdog=1.0 --set realtime.max_rtt=1.0 --set realtime.latency_probe=0.2 --set realtime.max_wake_lateness=1.0 --set ground_motion.scale=0.3"
OUT="$(mktemp -d)"
one() { # $1 = off|on, $2 = index
    local port=$((9300 + $2)) cport=$((8300 + $2))
    "$DSS" rig serve examples/realtime-loopback.toml --once --priority "$PRIO" --listen 127.0.0.1:$port \
        --set realtime.watchdog=1.0 --set realtime.session_timeout=5.0 >/dev/null 2>&1 &
    local rig=$!
    sleep 0.5
    local extra=()
    if [ "$1" = on ]; then
        extra=(--console 127.0.0.1:$cport --console-linger 0 --console-wait 10)
        ( sleep 1; curl -sN --max-time "$((SECS + 10))" http://127.0.0.1:$cport/events >/dev/null 2>&1 || true ) &
    fi
    # shellcheck disable=SC2086
    "$DSS" run examples/realtime-loopback.toml --rig udp://127.0.0.1:$port --set duration="$SECS" \
        --no-plots -q --force --out "$OUT/$1-$2" "${extra[@]}" $R 2>&1 | grep -E "^loop:|priority|SCHED" \
        | sed "s/^/console $1: /" || true
    wait "$rig" 2>/dev/null || true
}
uptime
for i in $(seq 1 "$PAIRS"); do
    one off "$i"
    one on "$i"
done
uptime
rm -rf "$OUT"
