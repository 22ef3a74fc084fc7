#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""SIGHUP after the robot changed: the estimate follows the new geometry.

    reload_robot_test.py STRAINFLOW ROBOTS_DIR WORKDIR

The planar arm (its URDF and sidecar copied into WORKDIR), held straight
by sim_arm, estimated by lagrange and the chain into a.csv. Then:
1. the URDF's elbow moves from 0.60 to 0.90 m and the graph's CSV gets a
   new path, b.csv: SIGHUP is accepted, every node made anew (none kept:
   each was created with the robot), and b.csv's EECP is 0.3 m further out
   (x = 0.60 + 0.45 + 0.05 = 1.10 m before, 1.40 after, the sag aside),
   its sequence numbers continuing a.csv's;
2. the URDF changes again with the CSV's path as it is: refused (the CSV
   would start afresh), saying the robot changed.
Before, the SIGHUP of step 1 said "accepted; kept running" and every node
went on with the old geometry.
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

exe, robots, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
w = lambda n: os.path.join(work, n)
shutil.copy(os.path.join(robots, "planar_two_link.urdf"), w("arm.urdf"))
open(w("arm.yaml"), "w").write(open(os.path.join(robots, "planar_two_link.yaml")).read()
                               .replace("urdf: planar_two_link.urdf", "urdf: arm.urdf"))


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


def graph(csv):
    open(w("g.yaml"), "w").write(
        f"robot: arm.yaml\nnodes:\n  acquire: {{plugin: sim_arm, rate_hz: 1000, motion: hold}}\n"
        f"  s: {{plugin: lagrange, input: acquire}}\n  c: {{plugin: chain, input: s, variant: exact}}\n"
        f"  csv: {{plugin: csv, input: c, path: {w(csv)}}}\n")


def elbow(x):
    u = open(w("arm.urdf")).read()
    u = re.sub(r'(<joint name="elbow".*?<origin xyz=")[0-9.]+', lambda m: m.group(1) + x, u, flags=re.S)
    open(w("arm.urdf"), "w").write(u)


graph("a.csv")
p = subprocess.Popen([exe, "run", w("g.yaml")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
time.sleep(1.5)
elbow("0.90")
graph("b.csv")
p.send_signal(signal.SIGHUP)
time.sleep(1.5)
elbow("0.75")
p.send_signal(signal.SIGHUP)
time.sleep(1.0)
p.send_signal(signal.SIGTERM)
out, err = p.communicate(timeout=60)
print(err)
if p.returncode != 128 + signal.SIGTERM:
    fail(f"exit {p.returncode} after SIGTERM, expected 143")
if not re.search(r"reload 1: .*accepted; kept running: nothing; the driver changed", err):
    fail("reload 1 (a new elbow, a new CSV): expected it accepted with no node kept")
if not re.search(r"reload refused, the running graph goes on: nodes\.csv\.path: .*the robot file or its URDF changed",
                 err):
    fail("reload 2 (a new elbow, the same CSV): expected it refused, naming the robot's change")
a = np.genfromtxt(w("a.csv"), delimiter=",", names=True)
b = np.genfromtxt(w("b.csv"), delimiter=",", names=True)
if len(a) < 500 or len(b) < 500:
    fail(f"{len(a)} and {len(b)} rows: expected a second and more of each")
# The arm sags a few mm under its weight: x is its reach to 1 cm.
if np.max(np.abs(a["x"] - 1.10)) > 0.01 or np.max(np.abs(b["x"] - 1.40)) > 0.01:
    fail(f"EECP x {a['x'].min():.4f}..{a['x'].max():.4f} before, {b['x'].min():.4f}..{b['x'].max():.4f} after: "
         "expected 1.10 and 1.40 m")
if b["seq"][0] <= a["seq"][-1]:
    fail(f"b.csv starts at seq {b['seq'][0]}, a.csv ended at {a['seq'][-1]}")
print(f"a.csv {len(a)} rows at x {a['x'].mean():.4f} m; b.csv {len(b)} rows at x {b['x'].mean():.4f} m, "
      f"seq {int(b['seq'][0])} after {int(a['seq'][-1])}; the second change refused")
