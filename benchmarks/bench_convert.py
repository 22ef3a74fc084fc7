#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""convert's speed: a recording (.sfrec, 200000 scans of the sim's 56
channels) to .sfrec again, .mcap (zstd), .mcap (lz4), .h5 and a Scan CSV,
against `cp` of the same file and convert to .sfrec in the same run.
Medians of 5 interleaved rounds; MB/s of the input, scans/s and
CPU time (user + system) a scan; the ratio to .sfrec is the median of
each round's.

    /usr/bin/python3 benchmarks/bench_convert.py [build/bin/strainflow]
"""
import os
import resource
import statistics
import subprocess
import tempfile
import time

from bench_support import sim_recording, strainflow_exe

exe = strainflow_exe()
SCANS = 200000

FORMATS = [("sfrec", "o.sfrec", []), ("mcap zstd", "o.mcap", []),
           ("mcap lz4", "o4.mcap", ["--compression", "lz4"]), ("h5", "o.h5", []), ("csv", "o.csv", [])]
ROUNDS = 5


def timed(args):
    """Wall seconds and the child's CPU seconds (user + system) of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


with tempfile.TemporaryDirectory() as d:
    src = sim_recording(exe, d, SCANS, ", noise: 1e-6")
    mb = os.path.getsize(src) / 1e6
    # Rounds interleave cp and every format, so each ratio is between runs
    # minutes apart at most: on a shared machine the speed of the whole
    # moves between minutes, the ratios much less.
    wall = {name: [] for name, _, _ in FORMATS}
    cpu = {name: [] for name, _, _ in FORMATS}
    to_sfrec = {name: [] for name, _, _ in FORMATS}
    cp = []
    for _ in range(ROUNDS):
        cp.append(timed(["cp", src, os.path.join(d, "copy.sfrec")])[0])
        for name, out, extra in FORMATS:
            w, c = timed([exe, "convert", *extra, src, os.path.join(d, out)])
            wall[name].append(w)
            cpu[name].append(c)
            to_sfrec[name].append(wall["sfrec"][-1] / w)
    base = statistics.median(cp)
    print(f"input {mb:.1f} MB, {SCANS} scans; cp {mb / base:,.0f} MB/s; medians of {ROUNDS} interleaved rounds")
    for name, out, _ in FORMATS:
        t = statistics.median(wall[name])
        c = statistics.median(cpu[name])
        size = os.path.getsize(os.path.join(d, out)) / 1e6
        print(f"-> {name:9s} {mb / t:7.1f} MB/s {SCANS / t:12,.0f} scans/s  ({size:.1f} MB out)  "
              f"CPU {1e9 * c / SCANS:6.0f} ns a scan  ratio to cp {base / t:.4f}, "
              f"to .sfrec {statistics.median(to_sfrec[name]):.2f}")
