"""The Python module: reading scenarios, plan / verify / simulate / track / calibrate, errors,
and sweeps on Dask (a LocalCluster with 2 workers gives the serial results)."""
import json
import os
import subprocess
import tempfile

import numpy as np
import pytest

import galvaplan
from galvaplan.sweep import grid, sweep

SOURCE = os.environ.get("GALVAPLAN_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
EXAMPLES = os.path.join(SOURCE, "examples", "scenarios")
TURN90 = os.path.join(EXAMPLES, "turn90.yaml")

STRAIGHT = {
    "start": {"x_um": 0, "y_um": 0, "heading_deg": 0},
    "waypoints": [{"x_um": 600, "y_um": 0, "radius_um": 25}],
    "max_duration_s": 10,
}


def test_read_scenario_from_a_path_and_a_dict():
    s = galvaplan.read_scenario(TURN90)
    assert s.waypoints == 1
    assert galvaplan.read_scenario(STRAIGHT).waypoints == 1


@pytest.mark.parametrize("bad, expected", [
    ({"start": {"x_um": 0}}, "start.y_um"),
    ({**STRAIGHT, "bogus": 1}, "bogus"),
    ({**STRAIGHT, "waypoints": [{"x_um": "far", "y_um": 0}]}, "x_um"),
])
def test_bad_scenarios_raise_value_error_with_the_clis_message(bad, expected):
    with pytest.raises(ValueError, match=expected):
        galvaplan.read_scenario(bad)


def test_a_missing_file_names_it():
    with pytest.raises(ValueError, match="/nonexistent.yaml"):
        galvaplan.read_scenario("/nonexistent.yaml")


def test_plan_gives_the_same_schedule_as_the_command_line():
    r = galvaplan.plan(TURN90)
    assert r.success
    assert r.schedule.shape[1] == 3 and r.trajectory.shape[1] == 4
    for key in ("status", "method", "objective", "duration_s", "solve_time_s", "iterations",
                "max_field_V_per_cm", "waypoints", "verification"):
        assert key in r.summary
    assert r.summary["verification"]["passed"]
    cli = os.environ.get("GALVAPLAN_CLI")
    if cli:
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([cli, "plan", TURN90, "--out", os.path.join(d, "p")], check=True,
                           capture_output=True)
            rows = np.loadtxt(os.path.join(d, "p", "schedule.csv"), delimiter=",", skiprows=1)
            with open(os.path.join(d, "p", "summary.json")) as f:
                summary = json.load(f)
        # The CLI writes 15 significant digits.
        np.testing.assert_allclose(rows, r.schedule, rtol=1e-12, atol=1e-12)
        assert summary["duration_s"] == pytest.approx(r.summary["duration_s"], rel=1e-12)


def test_verify_and_simulate_agree_with_the_plan():
    r = galvaplan.plan(TURN90)
    v = galvaplan.verify(TURN90, r.schedule)
    assert v["passed"]
    traj = galvaplan.simulate(TURN90, r.schedule)
    # The same full-model simulation: the end points agree to the integrator's output.
    assert traj[-1, 1] == pytest.approx(r.trajectory[-1, 1], abs=1e-6)
    # A schedule that goes nowhere fails verification.
    idle = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    assert not galvaplan.verify(TURN90, idle)["passed"]
    with pytest.raises(ValueError, match="schedule"):
        galvaplan.verify(TURN90, np.zeros((2, 2)))


def test_track_is_deterministic_for_a_seed():
    a = galvaplan.track(STRAIGHT, controller="point", cells=6, seed=3, threads=1)
    b = galvaplan.track(STRAIGHT, controller="point", cells=6, seed=3, threads=2)
    assert a == b
    assert a["cells"] == 6 and 0.0 <= a["success_fraction"] <= 1.0
    assert a["controller_counts"] is None  # pointing does no background work to count
    with pytest.raises(ValueError, match="controller must be"):
        galvaplan.track(STRAIGHT, controller="pid")


def test_track_passes_the_lag_settings_on():
    # The straight scenario with a 300 ms response lag; ticks differ when a setting reaches the
    # tracker (the same seed, the same cells).
    s = {**STRAIGHT, "plant": {"response_lag_ms": 300}}
    a = galvaplan.track(s, controller="tracking", cells=4, seed=1, threads=1)
    b = galvaplan.track(s, controller="tracking", cells=4, seed=1, threads=1,
                        lag_aware_feedback=False)
    c = galvaplan.track(s, controller="tracking", cells=4, seed=1, threads=1,
                        lag_settling_ms=0.0)
    assert a["cells"] == b["cells"] == c["cells"] == 4
    assert a["ticks"] != b["ticks"] and a["ticks"] != c["ticks"]
    # The plan to track made through the lag is a slower one.
    d = galvaplan.track(s, controller="tracking", cells=1, seed=1, threads=1, plan_with_lag=True)
    assert d["plan_duration_s"] > a["plan_duration_s"]
    with pytest.raises(ValueError, match="lag_settling_time"):
        galvaplan.track(s, controller="tracking", cells=1, lag_settling_ms=-1.0)


def test_track_passes_the_controllers_settings_on():
    obstacle = os.path.join(EXAMPLES, "obstacle.yaml")
    a = galvaplan.track(obstacle, controller="receding-horizon", cells=3, seed=1, threads=1)
    b = galvaplan.track(obstacle, controller="receding-horizon", cells=3, seed=1, threads=2)
    assert a == b  # the re-planner's work is deterministic whatever the thread count
    n = a["controller_counts"]
    assert n["requested"] > 0 and n["installed"] > 0
    # Each request is installed, failed or refused, or still pending when its cell ended.
    settled = n["installed"] + n["failed"] + n["stale"] + n["worse"]
    assert settled <= n["requested"] <= settled + a["cells"]
    # Round one side of the obstacle, without its torque margin: other plans, other times.
    c = galvaplan.track(obstacle, controller="receding-horizon", cells=3, seed=1, threads=2,
                        try_other_side=False, obstacle_torque_margin=0.0)
    assert c["cells"] == 3
    assert c["completion_time_s"] != a["completion_time_s"]
    with pytest.raises(ValueError, match="obstacle_torque_margin"):
        galvaplan.track(obstacle, controller="receding-horizon", cells=1,
                        obstacle_torque_margin=float("nan"))
    # The warm start let pass the disc by: fewer re-plans start from the default guess.
    d = galvaplan.track(obstacle, controller="receding-horizon", cells=3, seed=1, threads=2,
                        warm_start_capture_um=1000.0)
    assert d["controller_counts"]["cold_started"] < n["cold_started"]
    with pytest.raises(ValueError, match="warm_start_capture"):
        galvaplan.track(obstacle, controller="receding-horizon", cells=1,
                        warm_start_capture_um=-1.0)
    with pytest.raises(ValueError, match="torque_scale_sigma"):
        galvaplan.track(obstacle, controller="tracking", cells=1, torque_scale_sigma=-1.0)


def _one_cell_differs(scenario, controller, **setting):
    # The first cell run with the controller's defaults and with the setting: both run one cell,
    # and the setting changes when it ends.
    a = galvaplan.track(scenario, controller=controller, cells=1, seed=1, threads=1)
    b = galvaplan.track(scenario, controller=controller, cells=1, seed=1, threads=1,
                        **setting)
    assert a["cells"] == b["cells"] == 1
    assert a["completion_time_s"] != b["completion_time_s"]


def test_track_passes_the_field_side_on():
    # turn90's first cell: its re-plans hold the field behind the axis, where the tracker follows
    # them by default and swings the field round to the front with follow_plans_field_side off.
    _one_cell_differs(TURN90, "receding-horizon", follow_plans_field_side=False)
    # The tracker alone aims ahead by default; the U-turn's first cell, on the plan's side,
    # ends otherwise.
    _one_cell_differs(os.path.join(EXAMPLES, "uturn.yaml"), "tracking",
                      follow_plans_field_side=True)


def test_track_runs_a_later_cell_alone():
    # first_cell=2 runs the seed's cell 2, which ends otherwise than cell 0; a negative one is
    # refused, named.
    straight = os.path.join(EXAMPLES, "straight.yaml")
    a = galvaplan.track(straight, controller="point", cells=1, threads=1)
    b = galvaplan.track(straight, controller="point", cells=1, threads=1, first_cell=2)
    assert a["cells"] == b["cells"] == 1
    assert a["completion_time_s"] != b["completion_time_s"]
    with pytest.raises(ValueError, match="first_cell"):
        galvaplan.track(straight, controller="point", cells=1, first_cell=-1)


def test_track_passes_the_judge_margin_on():
    # The zigzag's first cell under the re-planner, whose judge wants the estimate 3 camera sigmas
    # inside a waypoint's disc by default: with no margin it passes a waypoint sooner.
    _one_cell_differs(os.path.join(EXAMPLES, "zigzag5.yaml"), "receding-horizon",
                      judge_margin_sigmas=0.0)


def test_track_passes_the_blind_field_on():
    # straight's first cell, tracked: before the first frame the plan's own field by default,
    # the field along the route with blind_field_along_route on.
    _one_cell_differs(os.path.join(EXAMPLES, "straight.yaml"), "tracking",
                      blind_field_along_route=True)


def test_calibrate_recovers_the_cell_from_simulated_tracks():
    # Tracks of the nominal cell simulated by galvaplan.simulate: zero field, then 4.1 V/cm or
    # 2 V/cm along -X (two magnitudes separate beta from f0n).
    tracks = []
    rng = np.random.default_rng(1)
    for heading, magnitude in ((40.0, 4.1), (25.0, 2.0)):
        scenario = {**STRAIGHT, "start": {"x_um": 0, "y_um": 0, "heading_deg": heading},
                    "field": {"max_rate_V_per_cm_per_s": "unlimited"}}
        schedule = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.3, -magnitude, 0.0],
                             [1.5, -magnitude, 0.0]])
        traj = galvaplan.simulate(scenario, schedule, rate_hz=500)
        e = np.where(traj[:, 0] < 0.3, 0.0, -magnitude)
        t = np.column_stack([traj[:, 0], traj[:, 1] + 2 * rng.standard_normal(len(traj)),
                             traj[:, 2] + 2 * rng.standard_normal(len(traj)),
                             traj[:, 3] + 2 * rng.standard_normal(len(traj)), e,
                             np.zeros(len(traj))])
        tracks.append(t)
    r = galvaplan.calibrate(tracks)
    assert r["converged"], r["message"]
    assert r["parameters"]["f0n_N_per_m"]["value"] == pytest.approx(4.71e-6, rel=0.01)
    assert r["parameters"]["delta"]["value"] == pytest.approx(7.5, rel=0.01)
    with pytest.raises(ValueError, match="track 0"):
        galvaplan.calibrate([np.zeros((3, 2))])


def test_grid_sets_dotted_keys():
    runs = grid(STRAIGHT, {"cell.beta_m_per_V": [1e-3, 2e-3], "plant.mismatch_fraction": [0, 0.1]})
    assert len(runs) == 4
    assert runs[1]["cell"]["beta_m_per_V"] == 1e-3 and runs[1]["plant"]["mismatch_fraction"] == 0.1
    assert "cell" not in STRAIGHT  # the base is not modified


def test_a_sweep_on_a_local_cluster_gives_the_serial_results():
    distributed = pytest.importorskip("dask.distributed")
    runs = grid(STRAIGHT, {"plant.mismatch_fraction": [0.0, 0.1, 0.2]})
    serial = sweep("track", runs, controller="point", cells=4, seed=7, threads=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = sweep("track", runs, client=client, controller="point", cells=4, seed=7,
                           threads=1)
            plans = sweep("plan", [TURN90, STRAIGHT], client=client)
    assert remote == serial
    assert [p["success"] for p in plans] == [True, True]
    np.testing.assert_array_equal(plans[0]["schedule"], galvaplan.plan(TURN90).schedule)
