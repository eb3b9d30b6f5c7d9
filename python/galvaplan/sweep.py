"""Sweeps of plan / track runs over many scenarios or a parameter grid, on Dask.

    from dask.distributed import Client, LocalCluster
    from galvaplan.sweep import grid, sweep
    runs = grid(base_scenario_dict, {"plant.mismatch_fraction": [0.0, 0.1, 0.2]})
    with Client(LocalCluster(n_workers=2)) as client:     # or Client("tcp://scheduler:8786")
        results = sweep("track", runs, client=client, controller="point", cells=200, seed=1)

Every item is run by one task (scenario dicts travel to the workers; each worker imports
galvaplan, which must be importable there — installed, or on PYTHONPATH). Results come back in
the items' order and are the same as a serial run (client=None) for the same seeds: each run is
deterministic, whatever the worker or thread count. No scheduler of galvaplan's own: Dask's
distributed scheduler does the mapping, on a LocalCluster here or a multi-node cluster elsewhere
(docs/usage.md).
"""
import copy
import itertools


def _set(d, dotted, value):
    keys = dotted.split(".")
    for k in keys[:-1]:
        d = d.setdefault(k, {})
    d[keys[-1]] = value


def grid(base, axes):
    """The scenario dicts of the Cartesian product of `axes` ({"cell.beta_m_per_V": [...], ...},
    dotted keys into the scenario's schema) applied to `base` (a dict), in row-major order."""
    names = list(axes)
    out = []
    for values in itertools.product(*(axes[n] for n in names)):
        s = copy.deepcopy(base)
        for n, v in zip(names, values):
            _set(s, n, v)
        out.append(s)
    return out


def _run(task, scenario, kwargs):
    import galvaplan  # imported on the worker

    if task == "plan":
        r = galvaplan.plan(scenario, **kwargs)
        return {"success": r.success, "message": r.message, "duration_s": r.duration_s,
                "schedule": r.schedule, "summary": r.summary}
    if task == "track":
        return galvaplan.track(scenario, **kwargs)
    raise ValueError(f"sweep: task must be 'plan' or 'track', got {task!r}")


def sweep(task, scenarios, client=None, **kwargs):
    """Runs galvaplan.plan or galvaplan.track (`task`) on every scenario (dicts or paths) with
    the same keyword arguments; with a dask.distributed Client, as one task each on its
    workers. Returns the results in the scenarios' order."""
    if task not in ("plan", "track"):
        raise ValueError(f"sweep: task must be 'plan' or 'track', got {task!r}")
    scenarios = list(scenarios)
    if client is None:
        return [_run(task, s, kwargs) for s in scenarios]
    futures = client.map(_run, [task] * len(scenarios), scenarios, [kwargs] * len(scenarios),
                         pure=False)
    return client.gather(futures)
