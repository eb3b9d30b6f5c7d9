"""galvaplan: electric-field schedules that steer a Paramecium cell through waypoints, on the
galvanotaxis model of Ogawa et al. (2006) — from Python.

Units are the files' and the command line's: s, um, degrees, V/cm. Arrays are numpy float64
with one row per sample:

- a schedule: (n, 3) t_s, Ex_V_per_cm, Ey_V_per_cm
- a trajectory: (n, 4) t_s, X_um, Y_um, phi_deg
- a track (calibrate): (n, 6) t_s, X_um, Y_um, phi_deg, Ex_V_per_cm, Ey_V_per_cm (or (n, 5)
  without phi_deg), or a track file's path

A scenario is a galvaplan.Scenario (read_scenario), a path to a scenario file, or a dict with
the file's keys. Bad input raises ValueError with the command line's message. The long calls
(plan, verify, simulate, track, calibrate) release the GIL.
"""
from dataclasses import dataclass, field

import numpy as np

from . import _galvaplan
from ._galvaplan import Scenario, read_scenario

__all__ = ["Scenario", "read_scenario", "plan", "PlanResult", "verify", "simulate", "track",
           "calibrate"]


@dataclass
class PlanResult:
    """What plan() returns: success (verified on the full model), the schedule, the full-model
    trajectory and summary.json's keys as a dict."""

    success: bool
    message: str
    schedule: np.ndarray
    trajectory: np.ndarray
    summary: dict = field(default_factory=dict)

    @property
    def duration_s(self):
        return float(self.schedule[-1, 0]) if len(self.schedule) else 0.0


def plan(scenario, method="collocation", seed=1, horizon_waypoints=3):
    """Plans the scenario (collocation, ompl or ompl+collocation) and verifies the schedule on
    the full model: a PlanResult."""
    r = _galvaplan.plan(scenario, method=method, seed=seed, horizon_waypoints=horizon_waypoints)
    return PlanResult(r["success"], r["message"], r["schedule"], r["trajectory"], r["summary"])


def verify(scenario, schedule):
    """Verifies a schedule ((n, 3) array) on the full model: {passed, trajectory, summary}."""
    return _galvaplan.verify(scenario, np.asarray(schedule, dtype=float))


def simulate(scenario, schedule, model="full", rate_hz=1000.0, duration_s=0.0):
    """Simulates a schedule from the scenario's start: the (n, 4) trajectory."""
    return _galvaplan.simulate(scenario, np.asarray(schedule, dtype=float), model=model,
                               rate_hz=rate_hz, duration_s=duration_s)


def track(scenario, controller="point", cells=200, seed=1, threads=0, schedule=None,
          replan_period_ms=100.0, *, torque_margin=None, obstacle_torque_margin=None,
          try_other_side=True, plan_with_sway=True, plan_with_estimated_cell=True,
          return_to_missed=True, judge_margin_sigmas=None, torque_scale_sigma=None,
          warm_start_capture_um=0.0, lag_settling_ms=None, lag_aware_feedback=True,
          replan_from_acting_field=True, plan_with_lag=False, follow_plans_field_side=None,
          blind_field_along_route=None, first_cell=0):
    """Closed-loop Monte Carlo in the scenario's plant (galvaplan track): a dict with
    success_fraction, success_ci95, failures, completion_time_s, ..., and controller_counts
    (what the re-planner counted of its solves, as in summary.json; None for the others).
    first_cell: the run's cells are the seed's cells first_cell, first_cell + 1, ... (galvaplan
    track --first-cell), so one cell of a large run can be run again alone.

    Without a schedule, tracking and receding-horizon follow a plan made with their reserve (half
    of it, then none, when the planner finds no plan with it), as galvaplan track does. The
    keyword-only settings are the controllers' options of those names (galvaplan track's flags;
    None: the controller's default): torque_margin and obstacle_torque_margin (receding-horizon,
    in standard deviations of the torque-scale estimate; defaults 0 and 3), try_other_side,
    plan_with_sway and plan_with_estimated_cell (receding-horizon), return_to_missed,
    judge_margin_sigmas (in camera sigmas: a waypoint's disc shrunk by that many position
    sigmas, its heading window by as many angle sigmas; default 0 for tracking, 3 for
    receding-horizon) and torque_scale_sigma (the estimator's prior, default 0.1; tracking and
    receding-horizon), warm_start_capture_um (receding-horizon: how far past a waypoint's disc a
    replayed previous plan may pass and still seed a re-plan, default 0); through the plant's
    response lag, lag_settling_ms (the lead, default 50), lag_aware_feedback (the LQR designed
    for the lag), replan_from_acting_field (receding-horizon) and plan_with_lag (the plans made
    through the lag, the plan to track included); follow_plans_field_side (tracking,
    receding-horizon: aim the field behind the body axis where the plan holds its own there;
    False: always ahead; None: the controller's default, True for receding-horizon and False
    for tracking); blind_field_along_route (tracking, receding-horizon: before the
    first frame, aim the field along the route where the plan's own would turn one of the
    sway's extreme start axes away from it; False: the plan's field; None: the controller's
    default, True for receding-horizon and False for tracking). An invalid one raises ValueError naming it."""
    if schedule is not None:
        schedule = np.asarray(schedule, dtype=float)
    return _galvaplan.track(scenario, controller=controller, cells=cells, seed=seed,
                            threads=threads, schedule=schedule,
                            replan_period_ms=replan_period_ms, torque_margin=torque_margin,
                            obstacle_torque_margin=obstacle_torque_margin,
                            try_other_side=try_other_side, plan_with_sway=plan_with_sway,
                            plan_with_estimated_cell=plan_with_estimated_cell,
                            return_to_missed=return_to_missed,
                            judge_margin_sigmas=judge_margin_sigmas,
                            torque_scale_sigma=torque_scale_sigma,
                            warm_start_capture_um=warm_start_capture_um,
                            lag_settling_ms=lag_settling_ms,
                            lag_aware_feedback=lag_aware_feedback,
                            replan_from_acting_field=replan_from_acting_field,
                            plan_with_lag=plan_with_lag,
                            follow_plans_field_side=follow_plans_field_side,
                            blind_field_along_route=blind_field_along_route,
                            first_cell=first_cell)


def calibrate(tracks, fit=("beta_m_per_V", "f0n_N_per_m", "delta"), cell=None,
              algorithm="lbfgs", loss="squared", position_noise_um=2.0, angle_noise_deg=2.0,
              sway=False):
    """Fits the cell's parameters to tracks (arrays or track files): a dict with parameters
    ({name: {value, std_error, initial}}, SI), correlation, rms_residual_um, warnings, ..."""
    tracks = [t if isinstance(t, str) or hasattr(t, "__fspath__") else np.asarray(t, dtype=float)
              for t in tracks]
    return _galvaplan.calibrate(tracks, fit=list(fit), cell=cell, algorithm=algorithm, loss=loss,
                                position_noise_um=position_noise_um,
                                angle_noise_deg=angle_noise_deg, sway=sway)
