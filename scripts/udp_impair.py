#!/usr/bin/env python3
"""A UDP impairment relay between a controller and a rig, for tests over a real network path
(network namespaces joined by veth pairs, where the kernel has no netem qdisc).

    python3 scripts/udp_impair.py --listen 10.77.1.2:9000 --forward 10.77.2.1:9000 \
        [--bind 10.77.2.2:0] [--delay 0.0002] [--jitter 0.0001] [--loss 0.01] \
        [--duplicate 0.01] [--reorder 0.01] [--after 1.0] [--seed 7] [--stats stats.json]

Datagrams from the controller (to --listen) go to the rig (--forward) from --bind; the rig's
answers go back to the controller's address. Each datagram, in either direction, is dropped with
probability --loss, otherwise delayed by --delay plus a uniform jitter in [0, --jitter], sent
twice with probability --duplicate, and held back behind the next one with probability --reorder.
Ends on SIGTERM/SIGINT, writing what it did to --stats (JSON). Not dss's code: an independent
peer on the path, as netem would be.
"""
import argparse
import heapq
import json
import random
import select
import signal
import socket
import sys
import time


def addr(s):
    host, port = s.rsplit(":", 1)
    return host, int(port)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--listen", type=addr, required=True)
    p.add_argument("--forward", type=addr, required=True)
    p.add_argument("--bind", type=addr, default=("0.0.0.0", 0))
    p.add_argument("--delay", type=float, default=0.0)
    p.add_argument("--jitter", type=float, default=0.0)
    p.add_argument("--loss", type=float, default=0.0)
    p.add_argument("--duplicate", type=float, default=0.0)
    p.add_argument("--reorder", type=float, default=0.0)
    p.add_argument("--after", type=float, default=0.0,
                   help="s after the first datagram from which loss, duplication and reordering act (delay and jitter always)")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--stats", default=None)
    a = p.parse_args()
    rng = random.Random(a.seed)
    front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    front.bind(a.listen)
    back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    back.bind(a.bind)
    controller = None
    queue = []  # (due, seq, sock, data, dest)
    held = {}  # direction -> (sock, data, dest) held back behind the next datagram
    seq = 0
    stats = {"forwarded": 0, "returned": 0, "dropped": 0, "duplicated": 0, "reordered": 0}
    running = [True]

    def stop(*_):
        running[0] = False

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)

    first = [None]

    def schedule(sock, data, dest, direction):
        nonlocal seq
        now = time.monotonic()
        if first[0] is None:
            first[0] = now
        faults = now - first[0] >= a.after
        r_loss, r_dup, r_reorder = rng.random(), rng.random(), rng.random()
        if not faults:
            r_loss = r_dup = r_reorder = 1.0
        if r_loss < a.loss:
            stats["dropped"] += 1
            return
        copies = 2 if r_dup < a.duplicate else 1
        if copies == 2:
            stats["duplicated"] += 1
        if direction not in held and r_reorder < a.reorder:
            stats["reordered"] += 1
            held[direction] = (sock, data, dest, copies)
            return
        due = time.monotonic() + a.delay + rng.uniform(0.0, a.jitter)
        for _ in range(copies):
            seq += 1
            heapq.heappush(queue, (due, seq, sock, data, dest))
        if direction in held:
            hs, hd, hdest, hc = held.pop(direction)
            for _ in range(hc):
                seq += 1
                heapq.heappush(queue, (due + 1e-6, seq, hs, hd, hdest))

    while running[0]:
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, _, sock, data, dest = heapq.heappop(queue)
            try:
                sock.sendto(data, dest)
            except OSError:
                pass
        timeout = max(0.0, queue[0][0] - now) if queue else 0.05
        try:
            ready, _, _ = select.select([front, back], [], [], min(timeout, 0.05))
        except InterruptedError:
            continue
        for s in ready:
            data, src = s.recvfrom(65536)
            if s is front:
                controller = src
                stats["forwarded"] += 1
                schedule(back, data, a.forward, "out")
            elif controller is not None and src == a.forward:
                stats["returned"] += 1
                schedule(front, data, controller, "back")
    if a.stats:
        json.dump(stats, open(a.stats, "w"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
