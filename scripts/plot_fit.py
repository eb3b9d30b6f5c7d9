#!/usr/bin/env python3
"""Plots a calibration (`galvaplan calibrate`): each track's measured and fitted paths, and the
position residual |measured - fitted| over time.

Usage: plot_fit.py --fit fit.csv --out fit.png
fit.csv: track,t_s,X_um,Y_um,fit_X_um,fit_Y_um. Runs with Debian's python3-matplotlib.
"""
import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--fit", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    tracks = {}
    with open(a.fit, newline="") as f:
        for row in csv.DictReader(f):
            t = tracks.setdefault(int(row["track"]), {"t": [], "x": [], "y": [], "fx": [], "fy": []})
            t["t"].append(float(row["t_s"]))
            t["x"].append(float(row["X_um"]))
            t["y"].append(float(row["Y_um"]))
            t["fx"].append(float(row["fit_X_um"]))
            t["fy"].append(float(row["fit_Y_um"]))
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 5))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, t in sorted(tracks.items()):
        c = colours[k % len(colours)]
        left.plot(t["x"], t["y"], ".", color=c, markersize=1, alpha=0.4)
        left.plot(t["fx"], t["fy"], "-", color=c, linewidth=1.2, label=f"track {k}")
        res = [math.hypot(x - fx, y - fy) for x, y, fx, fy in zip(t["x"], t["y"], t["fx"], t["fy"])]
        right.plot(t["t"], res, "-", color=c, linewidth=0.6)
    left.set_xlabel("X [um]")
    left.set_ylabel("Y [um]")
    left.set_aspect("equal", adjustable="datalim")
    left.set_title("measured (dots) and fitted (lines)")
    if len(tracks) <= 12:
        left.legend(fontsize=7)
    right.set_xlabel("t [s]")
    right.set_ylabel("|measured - fitted| [um]")
    right.set_title("residual")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110, format="png")


if __name__ == "__main__":
    main()
