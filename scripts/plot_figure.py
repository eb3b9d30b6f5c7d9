#!/usr/bin/env python3
"""Plots one of the paper's figures from the CSV that `galvaplan reproduce` writes.

Usage: plot_figure.py --figure N --csv DATA.csv --out FIG.png
Figures follow Ogawa et al. (2006), Figs. 5-10 and 12. Runs with Debian's python3-matplotlib.
"""
import argparse
import csv
import sys
from collections import OrderedDict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    return rows


def column(rows, name):
    return [float(r[name]) for r in rows]


def groups(rows, key):
    out = OrderedDict()
    for r in rows:
        out.setdefault(r[key], []).append(r)
    return out


def field_arrow(ax):
    ax.annotate("", xy=(0.95, 0.06), xytext=(0.75, 0.06), xycoords="axes fraction",
                arrowprops=dict(arrowstyle="->", lw=1.5))
    ax.text(0.85, 0.09, "E (cathode at +X)", transform=ax.transAxes, ha="center", fontsize=8)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--figure", required=True)
    p.add_argument("--csv", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    rows = read(a.csv)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    f = a.figure
    if f == "5":
        ax.plot(column(rows, "phi_deg"), column(rows, "torque_Nm"), "k-")
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set(xlabel="cell angle phi [deg]", ylabel="torque tau_z [N m]",
               title="Fig. 5: torque at 5 V/cm (turns the cell toward the cathode)")
        ax.set_xlim(-180, 180)
    elif f == "6":
        ax.plot(column(rows, "phi_deg"), column(rows, "potential_J"), "k-")
        ax.set(xlabel="cell angle phi [deg]", ylabel="potential U [J]",
               title="Fig. 6: potential, minimum only at phi = 0 (5 V/cm)")
        ax.set_xlim(-180, 180)
    elif f in ("7", "8"):
        key = "initial_angle_deg" if f == "7" else "trial"
        for name, g in groups(rows, key).items():
            label = f"{float(name):.0f} deg" if f == "7" else None
            ax.plot(column(g, "X_um"), column(g, "Y_um"), lw=1, label=label)
        ax.plot([0], [0], "ko", ms=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel="X [um]", ylabel="Y [um]")
        if f == "7":
            ax.set_title("Fig. 7: U-turns from eleven initial angles (5 V/cm)")
            ax.legend(fontsize=6, ncol=2, loc="upper left")
        else:
            ends = [(float(g[-1]["X_um"]), float(g[-1]["Y_um"])) for g in groups(rows, key).values()]
            spread = max(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5 for a in ends for b in ends)
            ax.set_title("Fig. 8: ten trials from 180 deg, spiral + noise (5 V/cm)\n"
                         f"largest distance between final positions: {spread:.3g} um", fontsize=10)
        field_arrow(ax)
    elif f in ("9a", "9b", "10a", "10b"):
        xname = {"9a": "field_V_per_cm", "9b": "initial_angle_deg", "10a": "half_length_um",
                 "10b": "half_width_um"}[f]
        xlabel = {"9a": "field magnitude E [V/cm]", "9b": "initial angle phi [deg]",
                  "10a": "semi-major axis L [um] (R = 12.5 um)",
                  "10b": "semi-minor axis R [um] (L = 50 um)"}[f]
        ax.plot(column(rows, xname), column(rows, "uturn_time_s"), "ko-", ms=3)
        ax.set(xlabel=xlabel, ylabel="U-turn time [s]",
               title=f"Fig. {f}: U-turn time (to 15 deg)")
    elif f == "12":
        for name, g in groups(rows, "initial_angle_deg").items():
            mean = abs(float(name) - 33.6457) < 1e-9
            ax.plot(column(g, "t_s"), column(g, "X_um"), "k-" if mean else "-",
                    lw=2.5 if mean else 0.8,
                    label=("33.6457 deg (mean)" if mean else f"{float(name):.4f} deg"))
        ax.set(xlabel="t [s]", ylabel="X [um]",
               title="Fig. 12: X after field reversal, 4.1 V/cm (simulated)")
        ax.legend(fontsize=7)
    else:
        sys.exit(f"unknown figure {f}")
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(a.out, format="png", dpi=110)


if __name__ == "__main__":
    main()
