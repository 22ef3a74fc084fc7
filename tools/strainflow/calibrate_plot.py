#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The plot of a `strainflow calibrate` report: calibrate_plot.py REPORT.json OUT.png.

Top: each pose's EECP error before calibration, after it, and held out
(fitted without that pose). Bottom: the residuals after calibration and held
out, in mm, against the RMS the stated uncertainty predicts. strainflow calibrate --plot runs it (matplotlib,
Debian's python3-matplotlib)."""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(report, out):
    r = json.load(open(report))
    poses = [p for p in r["poses"] if p["before_mm"] is not None]
    names = [p["name"] for p in poses]
    x = range(len(poses))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 7), constrained_layout=True)
    w = 0.27
    top.bar([i - w for i in x], [p["before_mm"] for p in poses], w, label="before", color="#c0504d")
    top.bar(list(x), [p["after_mm"] for p in poses], w, label="after", color="#4f81bd")
    top.bar([i + w for i in x], [p["held_out_mm"] for p in poses], w, label="held out", color="#9bbb59")
    top.set_yscale("log")
    top.set_ylabel("EECP error, mm")
    top.set_xticks(list(x), names, rotation=45, ha="right")
    top.set_title(f"strainflow calibrate --fit {r['fit']}: RMS {r['rms_before_mm']:.3g} mm before, "
                  f"{r['rms_after_mm']:.3g} after, {r['rms_held_out_mm']:.3g} held out")
    top.legend()
    bottom.plot(list(x), [p["after_mm"] for p in poses], "o", label="after", color="#4f81bd")
    bottom.plot(list(x), [p["held_out_mm"] for p in poses], "s", mfc="none", label="held out", color="#9bbb59")
    if r["rms_predicted_mm"] is not None:
        bottom.axhline(r["rms_predicted_mm"], ls="--", color="grey",
                       label=f"RMS the stated uncertainty predicts ({r['rms_predicted_mm']:.3g} mm)")
    bottom.set_ylim(bottom=0)
    bottom.set_ylabel("residual, mm")
    bottom.set_xticks(list(x), [f"{n}\n{p['deflection_mm']:.1f} mm" for n, p in zip(names, poses)], fontsize=8)
    bottom.set_xlabel("pose, and its deflection")
    bottom.legend()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: calibrate_plot.py REPORT.json OUT.png")
    main(sys.argv[1], sys.argv[2])
