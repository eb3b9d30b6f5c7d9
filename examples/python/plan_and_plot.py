#!/usr/bin/env python3
"""Plan a scenario, plot the path and the field with matplotlib, and play the plan to swaying,
mismatched cells.

    PYTHONPATH=build/python python3 examples/python/plan_and_plot.py [SCENARIO.yaml] [OUT.png]
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import galvaplan  # noqa: E402

here = os.path.dirname(os.path.abspath(__file__))
scenario = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "scenarios", "zigzag5.yaml")
out = sys.argv[2] if len(sys.argv) > 2 else "plan.png"

result = galvaplan.plan(scenario)
print(f"plan: success {result.success}, {result.duration_s:.3f} s of schedule, "
      f"{result.summary['iterations']} iterations")

fig, (path, field) = plt.subplots(1, 2, figsize=(11, 4.5))
t, x, y = result.trajectory[:, 0], result.trajectory[:, 1], result.trajectory[:, 2]
path.plot(x, y, "-", linewidth=1.5)
for w in result.summary["scenario"]["waypoints"]:
    path.add_patch(plt.Circle((w["x_um"], w["y_um"]), w["radius_um"], fill=False, color="red"))
path.set_aspect("equal", adjustable="datalim")
path.set_xlabel("X [um]")
path.set_ylabel("Y [um]")
s = result.schedule
field.plot(s[:, 0], s[:, 1], label="Ex")
field.plot(s[:, 0], s[:, 2], label="Ey")
field.set_xlabel("t [s]")
field.set_ylabel("E [V/cm]")
field.legend()
fig.tight_layout()
fig.savefig(out, dpi=110)
print(f"wrote {out}")

# The plan played open loop to 50 cells of the reference condition, then the tracking
# controller (which follows a plan made with a reserve) on the same cells.
for controller in ("open-loop", "tracking"):
    r = galvaplan.track(scenario, controller=controller, cells=50, seed=1)
    print(f"{controller}: {r['succeeded']}/{r['cells']} cells reached every waypoint")
