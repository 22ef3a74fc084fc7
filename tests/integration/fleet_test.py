#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""A fleet on one DDS domain of this test's own, on loopback: four
simulated arms in one process (fleet_acquire.yaml --robots 1-4), two
estimator processes for arms 1-2 and 3-4 (fleet_estimate.yaml, each arm
from its own partition), every arm's state at one `strainflow echo`:
each robot's sequence numbers once and in order, no other robot's state
from an estimator, and `strainflow monitor` listing every pipeline. Then
what --robots refuses.

    fleet_test.py STRAINFLOW CONFIGS_DIR WORKDIR DOMAIN
"""
import os
import shutil
import subprocess
import sys

exe, configs, work, domain = sys.argv[1:5]
configs = os.path.abspath(configs)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
env = dict(os.environ, CYCLONEDDS_URI=f"file://{configs}/cyclonedds-loopback.xml")
SCANS, ARMS = 2000, 4
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


dom = lambda nodes: sum((["--set", f"nodes.{n}.domain={domain}"] for n in nodes), [])
acq_g, est_g = os.path.join(configs, "fleet_acquire.yaml"), os.path.join(configs, "fleet_estimate.yaml")
echo = subprocess.Popen([exe, "echo", "state", "--csv", "--count", str(ARMS * SCANS), "--timeout", "10", "--domain",
                         domain], env=env, stdout=open(f"{work}/echo.csv", "w"), stderr=subprocess.PIPE, text=True)
# The estimators' state writers wait for echo's reader before the first
# state: the state topic is volatile, so a state written before discovery
# has matched them (slow on a loaded host) is never echo's to see.
ests = [subprocess.Popen([exe, "run", est_g, "--robots", r, "--quiet", "--scans", str(SCANS), "--stats-dds", "fleet",
                          "--stats-domain", domain, *dom(["acquire", "publish"]), "--set", "nodes.publish.wait_readers=1",
                          "--set", "nodes.publish.wait_ms=20000"], env=env, stderr=subprocess.PIPE,
                         text=True) for r in ("1-2", "3-4")]
mon = subprocess.Popen([exe, "monitor", "--domain", domain, "--timeout", "4"], env=env, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
acq = subprocess.run([exe, "run", acq_g, "--robots", f"1-{ARMS}", "--scans", str(SCANS), "--set",
                      "nodes.acquire.rate_hz=2000", *dom(["publish"])], env=env, capture_output=True, text=True,
                     timeout=120)
check(acq.returncode == 0, f"acquisition exited {acq.returncode}: {acq.stderr[-1500:]}")
check(all(f"robot {k}:" in acq.stdout for k in range(1, ARMS + 1)), "the acquisition's summary names every robot")
for p in ests:
    try:
        _, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
    check(p.returncode == 0, f"an estimator exited {p.returncode}: {err[-1500:]}")
_, echo_err = echo.communicate(timeout=60)
mon_out, _ = mon.communicate(timeout=30)
per = {}
for line in open(f"{work}/echo.csv").read().splitlines()[1:]:
    f = line.split(",")
    per.setdefault(int(f[0]), []).append(int(f[1]))
check(sorted(per) == list(range(1, ARMS + 1)), f"echo saw robots {sorted(per)}, expected 1..{ARMS}")
for r, seqs in sorted(per.items()):
    check(seqs == list(range(SCANS)), f"robot {r}: {len(seqs)} scans, not 0..{SCANS - 1} once each in order")
check("from 2 publishers" not in echo_err, f"a robot's state came from two estimators: {echo_err[-500:]}")
for k in range(1, ARMS + 1):
    check(f"fleet/{k} " in mon_out, f"strainflow monitor does not list pipeline fleet/{k}")
if not failures:
    print(f"fleet: {ARMS} arms x {SCANS} scans through 2 estimators, each robot's sequence complete and in order; "
          f"monitor lists {sum(f'fleet/{k} ' in mon_out for k in range(1, ARMS + 1))} pipelines")

# Refusals, before anything runs (exit 2, naming what is wrong).
demo = os.path.join(configs, "demo.yaml")
bad_path = os.path.join(work, "fixed_path.yaml")
open(bad_path, "w").write(open(est_g).read().replace("robots/", f"{configs}/robots/").replace(
    "  publish:   {plugin: dds", f"  csv:       {{plugin: csv, input: rbme, path: {work}/est.csv}}\n  publish:   {{plugin: dds"))
cases = [
    (["validate", est_g, "--robots", "3-1"], "'3-1'"),
    (["validate", est_g, "--robots", "1-65"], "more than 64"),
    (["validate", est_g, "--robots", "1,2,1"], "robot 1 twice"),
    (["validate", est_g, "--robots", "x"], "'x'"),
    (["validate", demo, "--robots", "1-2"], "no node has a robot_id"),
    (["validate", bad_path, "--robots", "1-2"], "nodes.csv.path"),
    (["run", est_g, "--robots", "1-2", "--view", "0"], "--view and --robots"),
]
for args, want in cases:
    r = subprocess.run([exe, *args], env=env, capture_output=True, text=True)
    check(r.returncode == 2 and want in r.stderr, f"{' '.join(args[2:])}: exit {r.returncode}, {r.stderr.strip()[-300:]}")
r = subprocess.run([exe, "validate", est_g, "--robots", "1-3"], env=env, capture_output=True, text=True)
check(r.returncode == 0 and "3 pipelines" in r.stdout, f"validate --robots 1-3: {r.returncode} {r.stdout} {r.stderr}")

if failures:
    sys.exit(1)
print("ok")
