#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""strainflow.run (in process, no threads) against `strainflow run` (replay
of the same recording through the same stages, threads and queues) on the
same 200000 scans: scans/s, medians of 3, and their ratio.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/bench_python.py [build/bin/strainflow]
"""
import os
import statistics
import subprocess
import tempfile
import time

import strainflow

from bench_support import ROBOT as robot, sim_recording, strainflow_exe

exe = strainflow_exe()
N = 200000

with tempfile.TemporaryDirectory() as d:
    rec = sim_recording(exe, d, N)
    est = os.path.join(d, "est.yaml")
    open(est, "w").write(f"robot: {robot}\nblock_size: 1024\nnodes:\n  src: {{plugin: replay, path: {rec}, progress: false}}\n"
                         "  filter: {plugin: condition, input: src}\n  shape: {plugin: lagrange, input: filter}\n"
                         "  rbme: {plugin: chain, input: shape}\n  transform: {plugin: global, input: rbme}\n"
                         "  out: {plugin: null, input: transform}\n")
    scans = strainflow.read(rec)
    cli, py = [], []
    for _ in range(3):
        stats = os.path.join(d, "s.json")
        t0 = time.perf_counter()
        subprocess.run([exe, "run", est, "--quiet", "--stats-json", stats], check=True)
        cli.append(N / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        strainflow.run(est, scans)
        py.append(N / (time.perf_counter() - t0))
    c, p = statistics.median(cli), statistics.median(py)
    print(f"strainflow run (replay, threads: auto): {c:,.0f} scans/s; strainflow.run (in process): {p:,.0f} scans/s; "
          f"ratio {p / c:.2f} (medians of 3, {N} scans, the CLI's time includes reading the recording)")
