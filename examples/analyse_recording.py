#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Notebook-style: a recording, two estimators, one figure.

    /usr/bin/python3 examples/analyse_recording.py RECORDING GRAPH OUT.png

Reads RECORDING (.sfrec, .mcap, .h5 or a Scan CSV) with strainflow.read,
runs GRAPH's stages over it twice, as the graph says (its shape stage) and
with the shape stage swapped for Ko displacement theory, and plots a strain
and the EECP's vertical deflection from both with matplotlib. Run it with
PYTHONPATH=build/python from a build, or as installed.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import strainflow


def main(recording, graph, out):
    # 1. The scans, as numpy arrays, with their metadata.
    scans = strainflow.read(recording)
    ch = scans["channels"]
    # The board's own time when it records one (channel t), else the acquisition clock.
    t = scans["data"][:, ch.index("t")] if "t" in ch else (scans["t_ns"] - scans["t_ns"][0]) * 1e-9
    print(f"{recording}: {len(scans['seq'])} scans, {len(ch)} channels, gaps {scans['gaps'][:3]}")

    # 2. Two estimators over the same scans, in process.
    estimates = {}
    for label, override in [("lagrange (the paper)", {}), ("ko", {"nodes.shape.plugin": "ko"})]:
        est = strainflow.run(graph, scans, set=override)
        estimates[label] = est
        dy = est["data"][:, est["channels"].index("dy")]
        print(f"{label:22s} EECP dy: mean {dy.mean() * 1e3:+.4f} mm, range {np.ptp(dy) * 1e3:.4f} mm")

    # 3. One figure: a strain on top, the deflection below.
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    strain = "l2_s1_g1"
    some = estimates["lagrange (the paper)"]
    col = some["channels"].index(strain) if strain in some["channels"] else None
    series = some["data"][:, col] if col is not None else scans["data"][:, ch.index(strain)]
    a.plot(t, series * 1e6, lw=0.8)
    a.set_ylabel(f"{strain}, microstrain")
    for label, est in estimates.items():
        b.plot(t, est["data"][:, est["channels"].index("dy")] * 1e3, lw=0.8, label=label)
    b.set_ylabel("EECP deflection dy, mm")
    b.set_xlabel("t, s")
    b.legend()
    fig.suptitle(f"strainflow: {recording.rsplit('/', 1)[-1]}")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:4])
