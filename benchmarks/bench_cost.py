#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Cost against work: the whole pipeline's throughput against the block size
(the per-block overhead) and against the number of channels (the
per-channel cost), each row a median of 3 runs, in one process's run.

- block size: pipeline_configs/throughput.yaml (the paper's arm, 56
  channels, sim -> condition -> lagrange -> chain -> global -> null) at
  block_size 16 ... 4096;
- channels: a planar chain of N flexible links (generated here as a URDF
  and its sidecar, each link 18 strains) at N = 3, 6, 24 (58, 115 and 457
  channels with the joints and t), sim_arm -> lagrange -> chain (exact)
  -> null at block_size 1024.

    /usr/bin/python3 benchmarks/bench_cost.py [build/bin/strainflow] [seconds]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
exe = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "build", "bin", "strainflow")
seconds = sys.argv[2] if len(sys.argv) > 2 else "3"


def rate(graph, *sets):
    """Scans/s into the null sink, and the stages' own time a scan (the sum
    of their busy time over the scans: what the work costs, whatever the
    source's speed), medians of 3 runs."""
    rates, costs = [], []
    with tempfile.TemporaryDirectory() as d:
        st = os.path.join(d, "s.json")
        for _ in range(3):
            args = [exe, "run", graph, "--duration", seconds, "--quiet", "--stats-json", st]
            for s in sets:
                args += ["--set", s]
            subprocess.run(args, check=True, capture_output=True)
            s = json.load(open(st))
            done = max(n["scans_in"] for n in s["nodes"] if n["plugin"] == "null")
            busy = sum(n["busy_fraction"] for n in s["nodes"] if n["kind"] == "stage") * s["elapsed_s"]
            rates.append(done / s["elapsed_s"])
            costs.append(busy / done * 1e9)
    return statistics.median(rates), statistics.median(costs)


def chain_arm(folder, n):
    """A planar arm of n flexible 0.4 m links: its robot file."""
    urdf = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '  <link name="base"/>']
    urdf += [f'  <link name="l{k}"/>' for k in range(1, n + 1)] + ['  <link name="tool"/>']
    for k in range(1, n + 1):
        z = "0 0 0.1" if k == 1 else "0.4 0 0"
        urdf += [f'  <joint name="j{k}" type="revolute"><parent link="{"base" if k == 1 else f"l{k - 1}"}"/>'
                 f'<child link="l{k}"/><origin xyz="{z}" rpy="0 0 0"/><axis xyz="0 0 1"/>'
                 '<limit lower="-3" upper="3" effort="50" velocity="2"/></joint>']
    urdf += [f'  <joint name="mount" type="fixed"><parent link="l{n}"/><child link="tool"/>'
             '<origin xyz="0.4 0 0" rpy="0 0 0"/></joint>', "</robot>"]
    open(os.path.join(folder, f"chain{n}.urdf"), "w").write("\n".join(urdf) + "\n")
    side = [f"name: chain{n}", f"urdf: chain{n}.urdf", "eecp: {link: tool, offset: [0.05, 0.0, 0.0]}", "flexible:"]
    for k in range(1, n + 1):
        side += [f"  l{k}:", "    gage_sets: [0.04, 0.16, 0.28]", "    rosette_x: 0.2",
                 "    section: {h: 0.030, b: 0.012}", "    next_joint: rigid"]
    side += ["material: {E: 69.0e9, G: 26.0e9, poisson: 0.33, density: 2700}"]
    path = os.path.join(folder, f"chain{n}.yaml")
    open(path, "w").write("\n".join(side) + "\n")
    return path


throughput = os.path.join(HERE, "..", "pipeline_configs", "throughput.yaml")
print(f"strainflow, {seconds} s a run, medians of 3; 'stages' is the stages' own busy time a scan")
print("block size (throughput.yaml, 56 channels)   M scans/s   stages ns a scan   against 1024")
base = rate(throughput, "block_size=1024")
for b in [16, 64, 256, 1024, 4096]:
    r, c = base if b == 1024 else rate(throughput, f"block_size={b}")
    print(f"{b:>10}{'':34}{r / 1e6:8.3f}   {c:16.1f}   {c / base[1]:8.2f}")
print("flexible links (board channels), sim_arm -> lagrange -> chain exact -> null, block 1024")
with tempfile.TemporaryDirectory() as d:
    for n in [3, 6, 24]:
        robot = chain_arm(d, n)
        g = os.path.join(d, f"g{n}.yaml")
        open(g, "w").write(f"robot: {robot}\nblock_size: 1024\nnodes:\n"
                           "  acquire: {plugin: sim_arm, rate_hz: max, motion: sine, amplitude: 0.3}\n"
                           "  shape: {plugin: lagrange, input: acquire}\n"
                           "  rbme: {plugin: chain, input: shape, variant: exact}\n"
                           "  sink: {plugin: null, input: rbme}\n")
        channels = 18 * n + n + 1
        r, c = rate(g)
        print(f"{n:>10} ({channels:3} board channels){'':12}{r / 1e6:8.3f}   {c:16.1f}   "
              f"{c / channels:6.2f} ns a channel (the sim's own time not counted)")
