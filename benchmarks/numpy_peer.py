#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""The NumPy batch peer: what a lab's own vectorised script would do with a
recording of the paper's arm, written from docs/model.md alone (not from
strainflow's code): the strain combinations (eqs. 3.1-3.5), the Lagrange
tip weights (4.1-4.3) and tip values (4.4-4.9), the superposition chain
(5.3-5.6) and the turn into G (5.8), over every scan at once. It does less
than the product (no conditioning, no flags, no I/O in its timing).

    /usr/bin/python3 benchmarks/numpy_peer.py [STRAINFLOW] [--scans N] [--check-only]

First it checks itself against the product on the same scans (replay ->
lagrange -> chain (superposition) -> global -> CSV): every EECP position,
deflection and rotation equal to within 1e-12 m (rad); a peer that is not
the product's math exits 1. Then it times itself and
`pipeline_configs/throughput.yaml` (all six stages, threads: auto) in
alternating rounds (the peer's median of 3, then 3 s of the graph), and
prints both in scans/s and the median of the rounds' ratios; then, one
core against one core, bench_estimators' lagrange + chain + global (both
chain variants) against the peer.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np
import yaml  # python3-yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROUNDS = 5
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, HERE)
from bench_support import ROBOT, sim_recording  # noqa: E402


class Link:
    """A flexible link's tip matrix pieces (eq. 4.10), from the robot file."""

    def __init__(self, prefix, spec):
        self.prefix = prefix
        self.length = float(spec["length"])
        x = [float(v) for v in spec["gage_sets"]]
        if len(x) != 3:
            raise SystemExit(f"{prefix}: the Lagrange peer takes 3 gage sets, the robot file has {len(x)}")
        sec = spec["section"]
        self.h, self.b = float(sec["h"]), float(sec["b"])
        self.torsion_depth = float(sec.get("torsion_depth", self.h))
        L = self.length
        self.i1, self.i2 = np.zeros(3), np.zeros(3)
        for k in range(3):
            a, b = [x[m] for m in range(3) if m != k]
            d = (x[k] - a) * (x[k] - b)                                   # eq. 4.1's D_k
            self.i1[k] = (L**3 / 3 - (a + b) * L**2 / 2 + a * b * L) / d  # eq. 4.2
            self.i2[k] = (L**4 / 12 - (a + b) * L**3 / 6 + a * b * L**2 / 2) / d  # eq. 4.3

        # eq. 4.10: [d; r] = T s, s the link's 18 strains in the order of
        # docs/model.md section 2 (set 1's g1..g4, ..., rp_e0..rn_e90).
        T = np.zeros((6, 18))
        for j in range(3):
            T[0, 4 * j:4 * j + 4] = self.i1[j] / 4                       # u: eqs. 3.1, 4.4
            T[1, 4 * j + 2], T[1, 4 * j] = self.i2[j] / self.h, -self.i2[j] / self.h   # v: 3.2, 4.5
            T[2, 4 * j + 3], T[2, 4 * j + 1] = self.i2[j] / self.b, -self.i2[j] / self.b  # w: 3.3, 4.7
            T[4, 4 * j + 3], T[4, 4 * j + 1] = -self.i1[j] / self.b, self.i1[j] / self.b  # ty: 4.8
            T[5, 4 * j + 2], T[5, 4 * j] = self.i1[j] / self.h, -self.i1[j] / self.h   # tz: 4.6
        c = self.length / self.torsion_depth  # tx = 2 L gt / depth, gt = (gam_p - gam_n) / 2: eqs. 3.4, 3.5, 4.9
        T[3, 12:18] = [-c, 2 * c, -c, c, -2 * c, c]
        self.T = T
        self.names = [f"{prefix}_s{j + 1}_g{k + 1}" for j in range(3) for k in range(4)] + \
            [f"{prefix}_{r}_e{e}" for r in ["rp", "rn"] for e in [0, 45, 90]]

    def tips(self, strains):
        """u, v, w, tx, ty, tz at the tip (N x 6) from the link's N x 18 strains."""
        return strains @ self.T.T


class Peer:
    def __init__(self, robot_file):
        r = yaml.safe_load(open(robot_file))
        self.pb = np.array(r["base"]["position"], dtype=float)
        self.l2, self.l3 = Link("l2", r["links"]["l2"]), Link("l3", r["links"]["l3"])
        self.l4 = float(r["end_effector"]["length"])
        self.wrist = float(r["end_effector"].get("angle", 0.0))
        self.m = np.array([1.0, 1.0, 1.0 if r.get("joint2", "pinned") == "rigid" else 0.0])  # eq. 5.1

    def run(self, joints, s2, s3):
        """x y z, dx dy dz, rx ry rz in G for every scan: N x 9, from the
        joints (yaw, shoulder, elbow columns) and each link's N x 18 strains.
        Written by components (the arm plane's z of every nominal point is
        0), as a careful NumPy user would, to keep temporaries few."""
        yaw, phi1 = joints[0], joints[1]
        phi2 = phi1 + joints[2]                # eq. 1.2
        phi3 = phi2 + self.wrist
        t2, t3 = self.l2.tips(s2), self.l3.tips(s3)
        c1, s1, c2, s2_, c3, s3_ = np.cos(phi1), np.sin(phi1), np.cos(phi2), np.sin(phi2), np.cos(phi3), np.sin(phi3)
        m = self.m
        # eq. 5.3: D = R(phi) d, rho = R(phi) (m o r), by components.
        D2x, D2y = c1 * t2[:, 0] - s1 * t2[:, 1], s1 * t2[:, 0] + c1 * t2[:, 1]
        D3x, D3y = c2 * t3[:, 0] - s2_ * t3[:, 1], s2_ * t3[:, 0] + c2 * t3[:, 1]
        r2x, r2y, r2z = m[0] * t2[:, 3], m[1] * t2[:, 4], m[2] * t2[:, 5]
        R2x, R2y = c1 * r2x - s1 * r2y, s1 * r2x + c1 * r2y
        R3x, R3y = c2 * t3[:, 3] - s2_ * t3[:, 4], s2_ * t3[:, 3] + c2 * t3[:, 4]
        R3z = t3[:, 5]
        # eq. 1.3 and the arms of eq. 5.6: a = p4 - p2, b = p4 - p3 (z = 0).
        bx, by = self.l4 * c3, self.l4 * s3_
        ax, ay = self.l3.length * c2 + bx, self.l3.length * s2_ + by
        p4x, p4y = self.pb[0] + self.l2.length * c1 + ax, self.pb[1] + self.l2.length * s1 + ay
        # eq. 5.6: rho x a with a_z = 0 is (-rho_z a_y, rho_z a_x, rho_x a_y - rho_y a_x).
        dx = D2x + D3x - r2z * ay - R3z * by
        dy = D2y + D3y + r2z * ax + R3z * bx
        dz = t2[:, 2] + t3[:, 2] + (R2x * ay - R2y * ax) + (R3x * by - R3y * bx)
        ox, oy, oz = R2x + R3x, R2y + R3y, r2z + R3z
        c, s = np.cos(yaw), np.sin(yaw)
        px, py, pz = p4x + dx, p4y + dy, self.pb[2] + dz
        out = np.empty((len(yaw), 9))
        for k, (x, y, z) in enumerate([(px, py, pz), (dx, dy, dz), (ox, oy, oz)]):  # eq. 5.8: Ry(yaw)
            out[:, 3 * k] = c * x + s * z
            out[:, 3 * k + 1] = y
            out[:, 3 * k + 2] = -s * x + c * z
        return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("exe", nargs="?", default=os.path.join(HERE, "..", "build", "bin", "strainflow"))
    ap.add_argument("--scans", type=int, default=1_000_000)
    ap.add_argument("--check-only", action="store_true", help="the check against the product, no timing")
    a = ap.parse_args()
    peer = Peer(ROBOT)
    with tempfile.TemporaryDirectory() as d:
        n = min(a.scans, 20000) if a.check_only else a.scans
        rec = sim_recording(a.exe, d, n, ", noise: 1e-6, shoulder: 0.4, elbow: -0.7, payload: 5")
        h5 = os.path.join(d, "rec.h5")
        subprocess.run([a.exe, "convert", rec, h5], check=True, capture_output=True)
        with h5py.File(h5, "r") as f:  # the scans through h5py, not strainflow's reader
            jn = [str(c) for c in f["joints"].attrs["channels"]]
            joints = np.ascontiguousarray(f["joints"][:, [jn.index(c) for c in ["yaw", "shoulder", "elbow"]]].T)
            sn = [str(c) for c in f["strains"].attrs["channels"]]
            strains = f["strains"][:]
            s2 = np.ascontiguousarray(strains[:, [sn.index(c) for c in peer.l2.names]])
            s3 = np.ascontiguousarray(strains[:, [sn.index(c) for c in peer.l3.names]])

        # The check, on the first 20000 scans (or all of a smaller run).
        m = min(n, 20000)
        g = os.path.join(d, "check.yaml")
        out = os.path.join(d, "est.csv")
        with open(g, "w") as f:
            f.write(f"robot: {ROBOT}\nnodes:\n  src: {{plugin: replay, path: {rec}}}\n"
                    "  s: {plugin: lagrange, input: src}\n  c: {plugin: chain, input: s, variant: superposition}\n"
                    f"  e: {{plugin: global, input: c}}\n  out: {{plugin: csv, input: e, path: {out}}}\n")
        subprocess.run([a.exe, "run", g, "--scans", str(m), "--quiet"], check=True, capture_output=True)
        lines = open(out).read().splitlines()
        head = lines[0].split(",")
        want = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
        names = ["x", "y", "z", "dx", "dy", "dz", "rx", "ry", "rz"]
        prod = want[:, [head.index(c) for c in names]]
        got = peer.run(joints[:, :m], s2[:m], s3[:m])
        if prod.shape != got.shape:
            sys.exit(f"FAIL: the product gave {prod.shape[0]} scans, the peer {got.shape[0]}")
        worst = float(np.max(np.abs(prod - got)))
        if not worst < 1e-12:
            k = int(np.argmax(np.max(np.abs(prod - got), axis=1)))
            sys.exit(f"FAIL: the peer differs from the product by {worst:.3g} (scan {k}: {got[k]} vs {prod[k]})")
        print(f"peer check: {m} scans, EECP position, deflection and rotation in G equal the product's to "
              f"{worst:.2e} (lagrange, superposition, global)")
        if a.check_only:
            return
        peer.run(joints, s2, s3)  # warm: NumPy's allocations page in once
        # Rounds alternate the peer (median of 3) and throughput.yaml (3 s),
        # so each round's ratio is between neighbouring seconds: on a shared
        # machine both move by 2x from one minute to the next.
        peer_rates, rates, ratios = [], [], []
        for _ in range(ROUNDS):
            times = []
            for _ in range(3):
                t0 = time.perf_counter()
                peer.run(joints, s2, s3)
                times.append(time.perf_counter() - t0)
            peer_rates.append(n / statistics.median(times))
            st = os.path.join(d, "stats.json")
            subprocess.run([a.exe, "run", os.path.join(HERE, "..", "pipeline_configs", "throughput.yaml"),
                            "--duration", "3", "--quiet", "--stats-json", st], check=True, capture_output=True)
            s = json.load(open(st))
            rates.append(max(x["scans_in"] for x in s["nodes"] if x["name"] == "sink") / s["elapsed_s"])
            ratios.append(rates[-1] / peer_rates[-1])
        peer_rate = statistics.median(peer_rates)
        print(f"NumPy peer ({n} scans in memory, medians of {ROUNDS} rounds of 3 after one warm run): "
              f"{peer_rate / 1e6:.3f} M scans/s (rounds {min(peer_rates) / 1e6:.2f}-{max(peer_rates) / 1e6:.2f})")
        print(f"throughput.yaml (sim -> condition -> lagrange -> chain -> global -> null, threads: auto, 3 s a round): "
              f"{statistics.median(rates) / 1e6:.3f} M scans/s (rounds {min(rates) / 1e6:.2f}-{max(rates) / 1e6:.2f})")
        print(f"ratio, strainflow to the NumPy peer, median of the rounds' ratios: {statistics.median(ratios):.2f}x "
              f"(rounds {min(ratios):.2f}-{max(ratios):.2f})")
        # One core against one core: the estimators alone (bench_estimators,
        # blocks of 1024, medians of 5), the exact chain doing more than the peer.
        bench = os.path.join(os.path.dirname(os.path.abspath(a.exe)), "bench_estimators")
        if os.path.exists(bench):
            out = os.path.join(d, "be.json")
            subprocess.run([bench, "--benchmark_filter=staged/", f"--benchmark_out={out}",
                            "--benchmark_out_format=json"], check=True, capture_output=True)
            for b in json.load(open(out))["benchmarks"]:
                if b.get("aggregate_name") == "median":
                    variant = b["name"].split("/")[1]
                    r = b["items_per_second"]
                    print(f"lagrange + chain ({variant}) + global, one core: {r / 1e6:.3f} M scans/s, "
                          f"{r / peer_rate:.2f}x the NumPy peer")


if __name__ == "__main__":
    main()
