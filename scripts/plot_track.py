#!/usr/bin/env python3
"""Plots a closed-loop run (`galvaplan track`): every cell's path over the chamber, with the
waypoints and obstacles, successes and failures in two colours (like Fig. 8 of the paper).

Usage: plot_track.py --summary summary.json --paths paths.csv --out plot.png
paths.csv: cell,succeeded,X_um,Y_um (rows of one cell together). Runs with Debian's
python3-matplotlib.
"""
import argparse
import csv
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    for name in ("--summary", "--paths", "--out"):
        p.add_argument(name, required=True)
    a = p.parse_args()
    with open(a.summary) as f:
        summary = json.load(f)
    geo = summary["scenario"]
    paths = {}
    with open(a.paths, newline="") as f:
        for r in csv.DictReader(f):
            key = (int(r["cell"]), r["succeeded"] == "1")
            paths.setdefault(key, []).append((float(r["X_um"]), float(r["Y_um"])))

    fig, ax = plt.subplots(figsize=(8, 6.5))
    if "chamber" in geo:
        c = geo["chamber"]
        ax.add_patch(Rectangle((c["x_min_um"], c["y_min_um"]), c["x_max_um"] - c["x_min_um"],
                               c["y_max_um"] - c["y_min_um"], fill=False, lw=1.5, ec="0.3"))
    for o in geo["obstacles"]:
        ax.add_patch(Circle((o["x_um"], o["y_um"]), o["radius_um"], color="0.6"))
    ok = [v for (cell, s), v in paths.items() if s]
    bad = [v for (cell, s), v in paths.items() if not s]
    if ok:
        ax.add_collection(LineCollection(ok, colors="tab:blue", linewidths=0.5, alpha=0.5,
                                         label="reached every waypoint"))
    if bad:
        ax.add_collection(LineCollection(bad, colors="tab:red", linewidths=0.5, alpha=0.5,
                                         label="failed"))
    for i, w in enumerate(geo["waypoints"]):
        ax.add_patch(Circle((w["x_um"], w["y_um"]), w["radius_um"], fill=False, ec="k", lw=1.2))
        ax.annotate(str(i), (w["x_um"], w["y_um"]), xytext=(4, 4), textcoords="offset points",
                    fontsize=8)
    ax.plot([geo["start"]["x_um"]], [geo["start"]["y_um"]], "ko", ms=4)
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X [um]")
    ax.set_ylabel("Y [um]")
    f = summary["failures"]
    lo, hi = summary["success_ci95"]
    title = (f"{summary['controller']}: {summary['succeeded']}/{summary['cells']} cells reached "
             f"every waypoint ({100 * summary['success_fraction']:.1f} %, 95 % CI "
             f"{100 * lo:.1f}-{100 * hi:.1f} %)\n"
             f"failures: missed {f['missed_waypoint']}, collision {f['collision']}, "
             f"chamber {f['chamber']}, timeout {f['timeout']}")
    if len(paths) < summary["cells"]:
        title += f"; paths of the first {len(paths)} cells"
    ax.set_title(title, fontsize=9)
    if ok or bad:
        ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, format="png", dpi=110)


if __name__ == "__main__":
    main()
