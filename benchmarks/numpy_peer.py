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
the product's math exits 1. Then it times itself (median of 3) and
`pipeline_configs/throughput.yaml` (all six stages, threads: auto) in the
same run, and prints both in scans/s and their ratio.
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

    def tips(self, col):
        """(u, v, w) and (tx, ty, tz) at the tip, N x 3 each, from the strain columns."""
        g = np.stack([np.stack([col(f"{self.prefix}_s{j + 1}_g{k + 1}") for k in range(4)]) for j in range(3)])
        ea = g.sum(axis=1) / 4                 # eq. 3.1, sets x N
        ev = (g[:, 2] - g[:, 0]) / 2           # eq. 3.2
        ew = (g[:, 3] - g[:, 1]) / 2           # eq. 3.3
        gam_p = 2 * col(f"{self.prefix}_rp_e45") - (col(f"{self.prefix}_rp_e0") + col(f"{self.prefix}_rp_e90"))
        gam_n = 2 * col(f"{self.prefix}_rn_e45") - (col(f"{self.prefix}_rn_e0") + col(f"{self.prefix}_rn_e90"))
        gt = (gam_p - gam_n) / 2               # eqs. 3.4, 3.5
        u = self.i1 @ ea                       # eq. 4.4
        v = (2 / self.h) * (self.i2 @ ev)      # eq. 4.5
        tz = (2 / self.h) * (self.i1 @ ev)     # eq. 4.6
        w = (2 / self.b) * (self.i2 @ ew)      # eq. 4.7
        ty = -(2 / self.b) * (self.i1 @ ew)    # eq. 4.8
        tx = 2 * self.length * gt / self.torsion_depth  # eq. 4.9
        return np.stack([u, v, w], axis=1), np.stack([tx, ty, tz], axis=1)


class Peer:
    def __init__(self, robot_file):
        r = yaml.safe_load(open(robot_file))
        self.pb = np.array(r["base"]["position"], dtype=float)
        self.l2, self.l3 = Link("l2", r["links"]["l2"]), Link("l3", r["links"]["l3"])
        self.l4 = float(r["end_effector"]["length"])
        self.wrist = float(r["end_effector"].get("angle", 0.0))
        self.m = np.array([1.0, 1.0, 1.0 if r.get("joint2", "pinned") == "rigid" else 0.0])  # eq. 5.1

    @staticmethod
    def rot_z(d, phi):
        """R(phi) d (eq. 1.4) for N vectors and N angles."""
        c, s = np.cos(phi), np.sin(phi)
        return np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1)

    def run(self, col):
        """x y z, dx dy dz, rx ry rz in G for every scan: N x 9."""
        yaw, phi1 = col("yaw"), col("shoulder")
        phi2 = phi1 + col("elbow")             # eq. 1.2
        phi3 = phi2 + self.wrist
        d2, r2 = self.l2.tips(col)
        d3, r3 = self.l3.tips(col)

        def e(phi):
            return np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
        p2 = self.pb + self.l2.length * e(phi1)  # eq. 1.3
        p3 = p2 + self.l3.length * e(phi2)
        p4 = p3 + self.l4 * e(phi3)
        D2, rho2 = self.rot_z(d2, phi1), self.rot_z(r2 * self.m, phi1)  # eq. 5.3
        D3, rho3 = self.rot_z(d3, phi2), self.rot_z(r3, phi2)
        dp4 = D2 + D3 + np.cross(rho2, p4 - p2) + np.cross(rho3, p4 - p3)  # eq. 5.6
        omega = rho2 + rho3
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]

        def ry(v):  # eq. 1.1: the right-handed turn about +Y
            return np.concatenate([c * v[:, :1] + s * v[:, 2:], v[:, 1:2], -s * v[:, :1] + c * v[:, 2:]], axis=1)
        return np.concatenate([ry(p4 + dp4), ry(dp4), ry(omega)], axis=1)  # eq. 5.8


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
            cols = {}
            for name in ["joints", "strains"]:
                for k, c in enumerate(f[name].attrs["channels"]):
                    cols[str(c)] = np.ascontiguousarray(f[name][:, k])

        def col(name):
            return cols[name]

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
        got = peer.run(lambda c: col(c)[:m])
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
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            peer.run(col)
            times.append(time.perf_counter() - t0)
        peer_rate = n / statistics.median(times)
        st = os.path.join(d, "stats.json")
        subprocess.run([a.exe, "run", os.path.join(HERE, "..", "pipeline_configs", "throughput.yaml"), "--duration",
                        "5", "--quiet", "--stats-json", st], check=True, capture_output=True)
        s = json.load(open(st))
        done = max(x["scans_in"] for x in s["nodes"] if x["name"] == "sink")
        rate = done / s["elapsed_s"]
        print(f"NumPy peer ({n} scans in memory, median of 3): {peer_rate / 1e6:.3f} M scans/s")
        print(f"throughput.yaml (sim -> condition -> lagrange -> chain -> global -> null, threads: auto, 5 s): "
              f"{rate / 1e6:.3f} M scans/s")
        print(f"ratio, strainflow to the NumPy peer: {rate / peer_rate:.2f}x")


if __name__ == "__main__":
    main()
