#!/usr/bin/env python3
"""How the success of a controller falls with the cell's mismatch: a grid of scenarios run on
Dask — a LocalCluster here; give a scheduler's address to run it on a cluster.

    PYTHONPATH=build/python python3 examples/python/sweep_mismatch.py [tcp://scheduler:8786]
"""
import sys

from dask.distributed import Client, LocalCluster

from galvaplan.sweep import grid, sweep

base = {
    "start": {"x_um": 0, "y_um": 0, "heading_deg": 0},
    "waypoints": [{"x_um": 1000, "y_um": 0, "radius_um": 25}],
    "max_duration_s": 10,
    "plant": {"sway": "none"},
}
runs = grid(base, {"plant.mismatch_fraction": [0.0, 0.05, 0.1, 0.2],
                   "plant.start_error_um": [0, 10]})

if __name__ == "__main__":
    if len(sys.argv) > 1:
        client = Client(sys.argv[1])
    else:
        client = Client(LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None))
    with client:
        results = sweep("track", runs, client=client, controller="tracking", cells=100, seed=1,
                        threads=1)
    for run, r in zip(runs, results):
        p = run["plant"]
        print(f"mismatch {p['mismatch_fraction']:.2f}, start error {p['start_error_um']:>2} um: "
              f"{100 * r['success_fraction']:5.1f} % of {r['cells']} cells")
