#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""convert's speed: a recording (.sfrec, 200000 scans of the sim's 56
channels) to .sfrec again, .mcap (zstd), .mcap (lz4), .h5 and a Scan CSV,
against `cp` of the same file and convert to .sfrec in the same run.
Medians of 3; MB/s of the input and scans/s.

    /usr/bin/python3 benchmarks/bench_convert.py [build/bin/strainflow]
"""
import os
import statistics
import subprocess
import tempfile
import time

from bench_support import sim_recording, strainflow_exe

exe = strainflow_exe()
SCANS = 200000

with tempfile.TemporaryDirectory() as d:
    src = sim_recording(exe, d, SCANS, ", noise: 1e-6")
    mb = os.path.getsize(src) / 1e6

    def timed(args):
        t = []
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run(args, check=True, capture_output=True)
            t.append(time.perf_counter() - t0)
        return statistics.median(t)

    base = timed(["cp", src, os.path.join(d, "copy.sfrec")])
    print(f"input {mb:.1f} MB, {SCANS} scans; cp {mb / base:,.0f} MB/s")
    sfrec = None
    for name, out, extra in [("sfrec", "o.sfrec", []), ("mcap zstd", "o.mcap", []),
                             ("mcap lz4", "o4.mcap", ["--compression", "lz4"]), ("h5", "o.h5", []),
                             ("csv", "o.csv", [])]:
        t = timed([exe, "convert", *extra, src, os.path.join(d, out)])
        sfrec = sfrec or t
        size = os.path.getsize(os.path.join(d, out)) / 1e6
        print(f"-> {name:9s} {mb / t:7.1f} MB/s {SCANS / t:12,.0f} scans/s  ({size:.1f} MB out)  "
              f"ratio to cp {base / t:.4f}, to .sfrec {sfrec / t:.2f}")
