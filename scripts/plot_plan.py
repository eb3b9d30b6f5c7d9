#!/usr/bin/env python3
"""Plots a plan or a verification report: the chamber, obstacles and waypoint discs with the
simulated path and field arrows along it; |E|, field direction and field rate against time.

Usage: plot_plan.py --summary summary.json --trajectory trajectory.csv --schedule schedule.csv
                    --out plot.png
Runs with Debian's python3-matplotlib.
"""
import argparse
import csv
import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def main():
    p = argparse.ArgumentParser()
    for name in ("--summary", "--trajectory", "--schedule", "--out"):
        p.add_argument(name, required=True)
    a = p.parse_args()
    with open(a.summary) as f:
        summary = json.load(f)
    traj = read_csv(a.trajectory)
    sched = read_csv(a.schedule)
    geo = summary["scenario"]

    fig = plt.figure(figsize=(11, 6.5))
    ax = fig.add_subplot(1, 2, 1)
    if "chamber" in geo:
        c = geo["chamber"]
        ax.add_patch(Rectangle((c["x_min_um"], c["y_min_um"]), c["x_max_um"] - c["x_min_um"],
                               c["y_max_um"] - c["y_min_um"], fill=False, lw=1.5, ec="0.3"))
    for o in geo["obstacles"]:
        ax.add_patch(Circle((o["x_um"], o["y_um"]), o["radius_um"], color="0.6"))
    results = summary["waypoints"]
    for i, w in enumerate(geo["waypoints"]):
        reached = i < len(results) and results[i]["reached"]
        ax.add_patch(Circle((w["x_um"], w["y_um"]), w["radius_um"], fill=False,
                            ec="tab:green" if reached else "tab:red", lw=1.5))
        ax.annotate(str(i), (w["x_um"], w["y_um"]), xytext=(4, 4), textcoords="offset points",
                    fontsize=8)
    xs = [r["X_um"] for r in traj]
    ys = [r["Y_um"] for r in traj]
    ax.plot(xs, ys, "k-", lw=1)
    ax.plot([geo["start"]["x_um"]], [geo["start"]["y_um"]], "ko", ms=4)
    step = max(1, len(traj) // 25)
    qx = [traj[i]["X_um"] for i in range(0, len(traj), step)]
    qy = [traj[i]["Y_um"] for i in range(0, len(traj), step)]
    qu = [traj[i]["Ex_V_per_cm"] for i in range(0, len(traj), step)]
    qv = [traj[i]["Ey_V_per_cm"] for i in range(0, len(traj), step)]
    ax.quiver(qx, qy, qu, qv, color="tab:blue", width=0.004, alpha=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="X [um]", ylabel="Y [um]")
    v = summary["verification"]
    ax.set_title(f"{summary['method']}: {summary['status']}, verification "
                 f"{'passed' if v['passed'] else 'FAILED'}", fontsize=10)

    t = [r["t_s"] for r in sched]
    mag = [math.hypot(r["Ex_V_per_cm"], r["Ey_V_per_cm"]) for r in sched]
    ang = [math.degrees(math.atan2(r["Ey_V_per_cm"], r["Ex_V_per_cm"])) for r in sched]
    ax1 = fig.add_subplot(3, 2, 2)
    ax1.plot(t, mag, "k-")
    ax1.set(ylabel="|E| [V/cm]")
    ax2 = fig.add_subplot(3, 2, 4, sharex=ax1)
    ax2.plot(t, ang, "tab:blue", marker=".", ms=2, lw=0.8)
    ax2.set(ylabel="direction [deg]", ylim=(-185, 185))
    ax3 = fig.add_subplot(3, 2, 6, sharex=ax1)
    rt, rv = [], []
    for i in range(1, len(sched)):
        dt = sched[i]["t_s"] - sched[i - 1]["t_s"]
        de = math.hypot(sched[i]["Ex_V_per_cm"] - sched[i - 1]["Ex_V_per_cm"],
                        sched[i]["Ey_V_per_cm"] - sched[i - 1]["Ey_V_per_cm"])
        if dt > 0:
            rt += [sched[i - 1]["t_s"], sched[i]["t_s"]]
            rv += [de / dt, de / dt]
        elif de > 0:
            ax3.axvline(sched[i]["t_s"], color="tab:red", lw=1)
    ax3.plot(rt, rv, "k-", lw=1)
    limit = summary["max_rate_V_per_cm_per_s"]
    if limit != "unlimited":
        ax3.axhline(limit, color="tab:red", ls="--", lw=1, label="limit")
        ax3.legend(fontsize=7)
    ax3.set(xlabel="t [s]", ylabel="|dE/dt| [V/cm/s]")
    for axis in (ax1, ax2, ax3):
        axis.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(a.out, format="png", dpi=100)


if __name__ == "__main__":
    main()
