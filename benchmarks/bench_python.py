#!/usr/bin/python3
"""strainflow.run (in process, no threads) against `strainflow run` (replay
of the same recording through the same stages, threads and queues) on the
same 200000 scans: scans/s, medians of 3, and their ratio.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/bench_python.py [build/bin/strainflow]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import strainflow

HERE = os.path.dirname(os.path.abspath(__file__))
exe = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "build", "bin", "strainflow")
robot = os.path.join(HERE, "..", "pipeline_configs", "robots", "unlv_three_link.yaml")
N = 200000

with tempfile.TemporaryDirectory() as d:
    rec = os.path.join(d, "rec.sfrec")
    g = os.path.join(d, "rec.yaml")
    open(g, "w").write(f"robot: {robot}\nnodes:\n  acquire: {{plugin: sim, rate_hz: max, motion: sine}}\n"
                       f"  rec: {{plugin: record, input: acquire, path: {rec}, sync_s: 10}}\n")
    subprocess.run([exe, "run", g, "--scans", str(N), "--quiet"], check=True)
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
    print(f"strainflow run (replay, 5 threads): {c:,.0f} scans/s; strainflow.run (in process): {p:,.0f} scans/s; "
          f"ratio {p / c:.2f} (medians of 3, {N} scans, the CLI's time includes reading the recording)")
