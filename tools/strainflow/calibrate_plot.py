#!/usr/bin/env python3
"""The plot of a `strainflow calibrate` report: calibrate_plot.py REPORT.json OUT.png.

Top: each pose's EECP error before calibration, after it, and held out
(fitted without that pose). Bottom: the residuals after calibration and held
out, in % of each pose's deflection, against the band the stated
uncertainty predicts. strainflow calibrate --plot runs it (matplotlib,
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
    pct = lambda p, k: 100 * p[k] / p["deflection_mm"] if p["deflection_mm"] else 0
    bottom.plot(list(x), [pct(p, "after_mm") for p in poses], "o", label="after", color="#4f81bd")
    bottom.plot(list(x), [pct(p, "held_out_mm") for p in poses], "s", label="held out", color="#9bbb59")
    if r["rms_predicted_mm"] is not None:
        band = [100 * r["rms_predicted_mm"] / p["deflection_mm"] for p in poses if p["deflection_mm"]]
        bottom.plot(list(x)[: len(band)], band, "--", color="grey", label="predicted RMS (stated uncertainty)")
    bottom.set_ylabel("residual, % of deflection")
    bottom.set_xticks(list(x), names, rotation=45, ha="right")
    bottom.legend()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: calibrate_plot.py REPORT.json OUT.png")
    main(sys.argv[1], sys.argv[2])
