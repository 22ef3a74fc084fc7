#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""SIGHUP reload of a running graph (what `systemctl reload strainflow@rig`
sends), from outside:

    reload_test.py STRAINFLOW ROBOT WORKDIR

A 2 kHz sim records every raw scan (record) and writes conditioned strains
(condition -> csv). While it runs:
1. the filter's cutoff changes: accepted; the driver, the recorder and the
   CSV keep running (same files), the filter is a new one;
2. the file is broken (an out-of-range cutoff): refused with its
   file:line:col, the run goes on untouched;
3. the recorder's own parameters change, on the same file: refused (it
   would start the recording afresh);
3b. the CSV's path becomes the graph file itself: refused (an output may
   not be an input), the graph file untouched;
4. the driver's own parameters change: a new driver, its sequence
   continuing after the old one's;
then SIGTERM. Every scan is in the one recording and the one CSV, each
sequence number once, none missing; the summary and --stats-json count 2
reloads and 3 refusals; --summary-every printed its lines.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

exe, robot, work = sys.argv[1:4]
robot = os.path.abspath(robot)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)


def w(n):
    return os.path.join(work, n)


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


def graph(cutoff, amplitude=0.3, sync=1, csv=None):
    open(w("rig.yaml"), "w").write(
        f"robot: {robot}\nnodes:\n"
        f"  acquire: {{plugin: sim, rate_hz: 2000, motion: sine, amplitude: {amplitude}}}\n"
        f"  rec: {{plugin: record, input: acquire, path: {w('all.sfrec')}, sync_s: {sync}}}\n"
        f"  filter: {{plugin: condition, input: acquire, sample_rate_hz: 2000, lowpass_hz: {cutoff}}}\n"
        f"  shape: {{plugin: lagrange, input: filter}}\n"
        f"  csv: {{plugin: csv, input: shape, format: scan, path: {csv or w('strains.csv')}}}\n")


graph(100)
p = subprocess.Popen([exe, "run", w("rig.yaml"), "--stats-json", w("stats.json"), "--summary-every", "0.5"],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
steps = [lambda: graph(50), lambda: graph("5e9"), lambda: graph(50, sync=2), lambda: graph(50, csv=w("rig.yaml")),
         lambda: graph(50, amplitude=0.2)]
for step in steps:
    time.sleep(1.2)
    step()
    p.send_signal(signal.SIGHUP)
time.sleep(1.2)
p.send_signal(signal.SIGTERM)
out, err = p.communicate(timeout=60)
print(err)
if p.returncode != 128 + signal.SIGTERM:
    fail(f"exit {p.returncode} after SIGTERM, expected 143")
if not re.search(r"reload 1: .* accepted; kept running: acquire, rec, shape, csv\n", err):
    fail("reload 1 (a new cutoff): expected the driver, recorder, shape and CSV kept, the filter new")
if not re.search(re.escape(w("rig.yaml")) + r":\d+:\d+: nodes\.filter\.lowpass_hz: .*5e9", err) or \
        "reload refused, the running graph goes on" not in err:
    fail("the broken graph: expected a refusal naming file:line:col and the key")
if not re.search(r"reload refused, the running graph goes on: nodes\.rec\.path: .*would start the file afresh", err):
    fail("a changed recorder on the running recording's file: expected the reload refused")
if not re.search(r"reload refused, the running graph goes on: " + re.escape(w("rig.yaml")) +
                 r":\d+:\d+: nodes\.csv\.path: '" + re.escape(w("rig.yaml")) + "' is the file the graph file reads", err):
    fail("a CSV on the graph file itself: expected the reload refused at its key")
if not re.search(r"reload 2: .* kept running: rec, filter, shape, csv; the driver changed", err):
    fail("reload 2 (the driver's amplitude): expected a new driver and everything else kept")
if len(re.findall(r"^t=.*scans/s", err, re.M)) < 4 and len(re.findall(r"scans", err)) < 4:
    fail("--summary-every 0.5 printed no periodic lines")
stats = json.load(open(w("stats.json")))
if stats["reloads"] != 2 or stats["reloads_refused"] != 3:
    fail(f"--stats-json reloads {stats['reloads']}, refused {stats['reloads_refused']}: expected 2 and 3")
if "reloads: 2 accepted, 3 refused" not in out or out.count("until reload") != 2:
    fail("the summary does not count the reloads:\n" + out)

subprocess.run([exe, "convert", w("all.sfrec"), w("all.csv")], check=True, capture_output=True)
for name in ("all.csv", "strains.csv"):
    seq = np.genfromtxt(w(name), delimiter=",", names=True, usecols=(0,))["seq"].astype(np.int64)
    if len(seq) < 7000 or seq[0] != 0 or not np.all(np.diff(seq) == 1):
        bad = np.nonzero(np.diff(seq) != 1)[0][:5]
        fail(f"{name}: {len(seq)} scans, first {seq[0]}, breaks at {[(int(seq[i]), int(seq[i + 1])) for i in bad]}")
    print(f"{name}: {len(seq)} scans, sequence 0..{seq[-1]}, none missing or repeated across 2 reloads")
