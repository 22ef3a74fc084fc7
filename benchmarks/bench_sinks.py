#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""What recording costs a live run: the sim at 10 kHz (56 channels, in real
time), with a record sink and mcap sinks side by side on one run, each on
a thread of its own; per sink the share of a core it is busy
(busy_fraction of --stats-json: the time inside its process() calls) and
the microseconds that makes per scan, against the record sink's in the
same run. Medians of 3 runs.

    /usr/bin/python3 benchmarks/bench_sinks.py [build/bin/strainflow] [seconds]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

from bench_support import ROBOT, strainflow_exe

exe = strainflow_exe()
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 8
RATE = 10000
est = ("  f: {plugin: condition, input: acquire}\n  s: {plugin: lagrange, input: f}\n"
       "  c: {plugin: chain, input: s}\n  e: {plugin: global, input: c}\n")
SINKS = [("record .sfrec", "rec", "{plugin: record, input: acquire, path: %s/a.sfrec}"),
         ("mcap lz4", "m4", "{plugin: mcap, input: acquire, path: %s/a4.mcap, compression: lz4}"),
         ("mcap zstd", "mz", "{plugin: mcap, input: acquire, path: %s/az.mcap}"),
         ("mcap zstd + arm topics 100/s", "ma", "{plugin: mcap, input: e, path: %s/ae.mcap}"),
         ("mcap zstd + arm topics every scan", "mx", "{plugin: mcap, input: e, path: %s/ax.mcap, state_rate_hz: 0}")]

busy = {k: [] for _, k, _ in SINKS}
with tempfile.TemporaryDirectory() as d:
    g = os.path.join(d, "g.yaml")
    with open(g, "w") as f:
        f.write(f"robot: {ROBOT}\nnodes:\n  acquire: {{plugin: sim, rate_hz: {RATE}, motion: sine, noise: 1e-6}}\n"
                + est + "".join(f"  {k}: {spec % d}\n" for _, k, spec in SINKS))
    for _ in range(3):
        st = os.path.join(d, "stats.json")
        subprocess.run([exe, "run", g, "--duration", str(seconds), "--quiet", "--stats-json", st], check=True,
                       capture_output=True)
        s = json.load(open(st))
        for n in s["nodes"]:
            if n["name"] in busy:
                if n["dropped_scans"] or n["gap_scans"]:
                    sys.exit(f"{n['name']} lost scans: the machine cannot keep up; figures would mislead")
                busy[n["name"]].append((n["busy_fraction"], n["scans_in"], s["elapsed_s"]))
print(f"sim at {RATE} scans/s x 56 channels, {seconds:g} s, medians of 3")
base = None
for name, k, _ in SINKS:
    frac = statistics.median(b for b, _, _ in busy[k])
    us = statistics.median(b * e / n * 1e6 for b, n, e in busy[k])
    base = base or us
    print(f"{name:34s} {100 * frac:6.2f}% of a core  {us:6.2f} us/scan  {us / base:5.2f}x the record sink's")
