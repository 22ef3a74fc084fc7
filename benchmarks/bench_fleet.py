#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Fleet benchmark: N simulated arms at 1 kHz each (one acquisition process,
fleet_acquire.yaml --robots 1-N), estimated by E processes
(fleet_estimate.yaml, N/E arms each), every arm's state received by one
`strainflow echo state` on the same host; against 1 arm through 1
estimator as the baseline, in the same session, alternating.

Reports per layout: the scans/s echo received, the scans missing (sequence
gaps echo counted, plus what never arrived), the pipelines' drops, and the
latency from acquisition to echo (echo's p50/p99/max, after a warm-up);
then fleet/baseline ratios.

    /usr/bin/python3 benchmarks/bench_fleet.py [build/bin/strainflow] [--arms 16] [--estimators 2]
                                               [--seconds 10] [--rounds 2]
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIGS = os.path.join(HERE, "..", "pipeline_configs")


def ids(lo, hi):
    return f"{lo}-{hi}" if hi > lo else str(lo)


def layout(exe, arms, estimators, seconds, work, domain):
    env = dict(os.environ, CYCLONEDDS_URI=f"file://{CONFIGS}/cyclonedds-loopback.xml")
    dom = ["--set", f"nodes.acquire.domain={domain}", "--set", f"nodes.publish.domain={domain}"]
    scans = int(seconds * 1000)
    echo = subprocess.Popen([exe, "echo", "state", "--quiet", "--count", str(arms * scans), "--timeout", "5",
                             "--domain", str(domain), "--warmup", "2"], env=env, stderr=subprocess.PIPE, text=True)
    per = arms // estimators
    ests = []
    for e in range(estimators):
        lo, hi = 1 + e * per, (e + 1) * per if e + 1 < estimators else arms
        stats = os.path.join(work, f"est{e}.json")
        ests.append((stats, subprocess.Popen(
            [exe, "run", os.path.join(CONFIGS, "fleet_estimate.yaml"), "--robots", ids(lo, hi), "--quiet",
             "--scans", str(scans), "--stats-json", stats, *dom], env=env, stderr=subprocess.PIPE, text=True)))
    time.sleep(1.5)  # discovery
    acq_stats = os.path.join(work, "acq.json")
    acq = subprocess.run([exe, "run", os.path.join(CONFIGS, "fleet_acquire.yaml"), "--robots", ids(1, arms), "--quiet",
                          "--scans", str(scans), "--stats-json", acq_stats, *dom[2:]], env=env, capture_output=True,
                         text=True, timeout=seconds + 60)
    drops = 0
    for stats, p in ests:
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.send_signal(2)
            p.wait(timeout=20)
        if os.path.exists(stats):
            for r in json.load(open(stats))["robots"]:
                drops += sum(n["dropped_scans"] for n in r["run"]["nodes"])
    _, err = echo.communicate(timeout=60)
    if acq.returncode != 0:
        raise SystemExit(f"acquisition exited {acq.returncode}: {acq.stderr[-800:]}")
    m = re.search(r"(\d+) samples \((\d+) scans\) over ([\d.]+) s", err)
    got, span = int(m.group(2)), float(m.group(3))
    missing = sum(int(x) for x in re.findall(r"\((\d+) scans missing\)", err)) + (arms * scans - got)
    lat = re.search(r"p50 (\d+) us p99 (\d+) us max (\d+) us", err)
    return {"arms": arms, "received": got, "rate": got / span if span else 0, "missing": missing, "drops": drops,
            "p50_us": int(lat.group(1)), "p99_us": int(lat.group(2)), "max_us": int(lat.group(3))}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("exe", nargs="?", default=os.path.join(HERE, "..", "build", "bin", "strainflow"))
    ap.add_argument("--arms", type=int, default=16)
    ap.add_argument("--estimators", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=10)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    domain = 100 + os.getpid() % 100
    runs = {"baseline": [], "fleet": []}
    with tempfile.TemporaryDirectory() as work:
        for r in range(a.rounds):
            runs["baseline"].append(layout(a.exe, 1, 1, a.seconds, work, domain))
            runs["fleet"].append(layout(a.exe, a.arms, a.estimators, a.seconds, work, domain))
    med = {k: {f: statistics.median(x[f] for x in v) for f in v[0]} for k, v in runs.items()}
    print(f"{'layout':<10} {'arms':>5} {'scans/s':>10} {'per arm':>9} {'missing':>8} {'dropped':>8} "
          f"{'p50 us':>8} {'p99 us':>8} {'max us':>8}   (medians of {a.rounds} rounds, {a.seconds:g} s each)")
    for k in ("baseline", "fleet"):
        m = med[k]
        print(f"{k:<10} {m['arms']:>5.0f} {m['rate']:>10.0f} {m['rate'] / m['arms']:>9.0f} {m['missing']:>8.0f} "
              f"{m['drops']:>8.0f} {m['p50_us']:>8.0f} {m['p99_us']:>8.0f} {m['max_us']:>8.0f}")
    b, f = med["baseline"], med["fleet"]
    print(f"fleet/baseline: per-arm rate {f['rate'] / f['arms'] / (b['rate'] / b['arms']):.3f}, "
          f"latency p50 {f['p50_us'] / b['p50_us']:.2f}x, p99 {f['p99_us'] / b['p99_us']:.2f}x")


if __name__ == "__main__":
    main()
