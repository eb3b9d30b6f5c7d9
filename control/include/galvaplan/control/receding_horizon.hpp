// RecedingHorizonController: re-plans the rest of the route from the estimated state and
// tracks each new plan.
//
// Every replan_period (the first at the first frame: the first plan assumed the scenario's
// start, and the swaying axis starts up to 63° off it) it asks for a plan of the next
// horizon_waypoints waypoints (those the tracker's own judge has not yet seen passed) from the
// estimated state at that tick — the centre, the body axis b as the planner's heading (the axis
// the cilia act at), and the field just commanded as the start field, fixed in the
// transcription so the new plan starts exactly where the electrodes are (ReplanningProblem,
// optimal_control/replanning.hpp: built once, warm-started from the previous solution and
// seeded with the first plan). Through a response lag, with lag-free plans, the start field is
// the one the cell acts on instead, its magnitude brought inside the plans' bounds
// (replan_from_acting_field): the tracker leads its command to a plan's field as the one the
// cell should act on, so a plan from the command would start from the lead's overshoot.
// Once the estimator's phase confidence reaches
// tracking.sway_confidence (plan_with_sway; the first such request at once), the heading is the
// estimated mean axis φ and the plan is made on the swaying model with the estimated phase moved
// to the request's time (StartState::sway): it turns with the sway instead of against it, and
// its ReferencePath is the swaying model's. Each plan is made, verified and tracked for the cell
// as estimated (plan_with_estimated_cell): the planning cell with the estimator's speed and
// torque scales k_v, k_τ applied (f0n ← k_v f0n, δ ← δ k_v / k_τ: EstimatedCell,
// state_estimator.hpp), so a slower or stiffer cell gets the path it can swim, not the nominal
// cell's — with the torque scale taken torque_margin of its standard deviations low,
// k_τ − m σ_τ (ReplanningCell), when asked: while the estimate is young a plan then asks no more
// turning than a weaker cell has, and as the frames pin k_τ down the plan comes to the cell's
// own. Where the window's first leg passes an obstacle that can be passed either way, each
// re-plan is solved round both sides and the faster plan kept (ReplanningOptions): the side
// of the first plan, made before the cell was seen, is often the one its sway turns it away
// from. A request falls due when the previous one is done; it waits, tick by tick, while the
// field is outside the plans' magnitude bounds (the tracker swings the field round through small
// magnitudes, and no plan of TrackingScenario's |E| ≥ 0.6 E_max can start there). A converged,
// verified plan becomes a ReferencePath (tracking.hpp) and is handed to the tracker by a pointer
// swap; the tracker's progress search then finds where the cell has got to on it, and its field
// moves to the new plan's within the rate limit — every tick, splices included, obeys the
// electrodes' limits by construction.
//
// Where the work runs.
//  - Deterministic (the default; the closed-loop simulation): the solve runs in
//    BackgroundWork(), after the Update that asked for it, capped by max_iterations; its result
//    is usable from the request's time + `latency` (a modelled solve time), so the same seed
//    gives the same bytes under any load.
//  - Threaded (a rig): a worker thread solves under a wall-clock deadline (`deadline`) and the
//    result is usable as soon as it is ready. Update only reads and writes an atomic flag and
//    swaps pointers: it never waits for the solver and makes no system call (the worker looks
//    at the flag every millisecond instead of being woken, so a request waits ≤ 1 ms).
// A result is refused as stale when it arrives more than max_age after its request, or when the
// tracker has passed the waypoint it started from in the meantime; it is refused as worse when
// it reaches the last waypoint of its window more than max_delay later than the plan being
// followed does (arrival times on each reference's own nominal path, ReferencePath::
// FindArrivals): min-time problems through waypoints have many local optima — turn left or
// right round a waypoint — and a solve from a cell that has drifted off its plan may land in a
// loop the plan never needed. A failed solve (iteration limit, deadline, infeasible, not
// verified) keeps the previous plan. All are counted.
//
// Update allocates nothing and throws nothing; Reset may allocate (it builds the first
// reference and seeds the problem).
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "galvaplan/control/tracking.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "galvaplan/optimal_control/replanning.hpp"

namespace galvaplan::control {

/// The reserve the receding-horizon controller plans with by default (its first plan and every
/// re-plan): TrackingReserve's, with a turn reserve of 0.1 instead of 0.25. The re-plans are
/// made for the cell as estimated (its torque scale k_τ), so the turning authority held back
/// has to cover the sway and the estimate's error, not the cell's own mismatch; at 0.25 the
/// re-planner's turns take a third longer than the cell needs, most of its medians' excess on
/// turn90 and the U-turn (docs/control.md, "The turn reserve"). Keeping half of it as a bound on
/// the planned turn rate instead (turn_rate_reserve) is measured in "The turn-rate reserve".
TrackingReserve ReplanningReserve();

/// The tracker's options the receding-horizon controller uses by default: TrackingController's,
/// with follow_plans_field_side and blind_field_along_route on and judge_margin_sigmas 3. Its
/// re-plans start from the field where it is, and a re-plan from a field behind the body axis
/// often holds it there, where a target aimed ahead would swing it round through small
/// magnitudes, off the plan (docs/control.md, "The field behind the axis"). The first re-plan, at
/// the first frame, starts from the blind field: one that turns the swaying start axis away from
/// the route leaves it a turn round before it can make way (docs/control.md, "The blind start").
/// The margin makes the controller's own judge want the estimated centre 3 camera σ inside a
/// waypoint's disc, so that a pass the estimate puts just inside the rim, and the plant just
/// outside, is planned back to the waypoint instead of left behind.
TrackingController::Options ReplanningTrackerOptions();

/// The re-planning problem's options the receding-horizon controller uses by default:
/// ReplanningProblem's, with try_other_side on. Under the reference condition a re-plan that
/// keeps its guess's side round the obstacle example's disc lost 14 of 200 cells to collisions,
/// most of them cells whose sway turned them the other way; with both sides tried, 7
/// (docs/control.md, "The other side of an obstacle"). With concurrent_sides on too: the two
/// solves run at once, the same plans in the longer one's wall time (docs/performance.md).
optimal_control::ReplanningProblem::Options ReplanningOptions();

/// The q-quantile (0 ≤ q ≤ 1) of the solve times in `histogram` (RecedingHorizonController::
/// AddSolveTimes) [s]: the midpoint of the bin that holds it; 0 when the histogram is empty.
double SolveTimeQuantile(const std::vector<long>& histogram, double q);

/// The cell a re-plan is made for: EstimatedCell(planning, k_v, k_τ − torque_margin σ_τ) of the
/// estimate (its speed scale, and its torque scale lowered by that many of its standard
/// deviations; EstimatedCell clamps the scales to [0.5, 2]).
model::CellParameters ReplanningCell(const model::CellParameters& planning,
                                     const StateEstimate& estimate, double torque_margin) noexcept;

class RecedingHorizonController final : public Controller {
 public:
  struct Options {
    double replan_period = 0.1;  ///< between re-plan requests [s]
    int horizon_waypoints = 3;   ///< waypoints each re-plan covers (≥ 1)
    int max_iterations = 150;    ///< Ipopt iterations per re-plan (deterministic budget)
    double latency =
        0.05;  ///< deterministic mode: a result is usable this long after its request [s]
    double max_age = 0.3;  ///< a result older than this on arrival is refused [s]
    /// A result that reaches the last waypoint of its window more than this much later than the
    /// plan being followed does is refused [s] (a solve that found a new, worse optimum, such
    /// as a loop round the waypoint); ∞: never.
    double max_delay = 0.3;
    bool threaded = false;   ///< solve in a worker thread (a rig) instead of BackgroundWork
    double deadline = 0.08;  ///< threaded mode: wall-clock limit of a solve [s]
    /// Plan with the sway once its phase is estimated (the context tells the sway, and the
    /// estimator's phase confidence has reached tracking.sway_confidence): each re-plan is made
    /// on the swaying model from the mean axis, with the estimated phase, and tracked as such.
    bool plan_with_sway = true;
    /// Plan each re-plan for the cell as estimated (default true): the planning cell with the
    /// estimator's speed and torque scales applied (EstimatedCell), and track it on that cell.
    bool plan_with_estimated_cell = true;
    /// Make every re-plan through the plant's response lag (the scenario's plant.response_lag,
    /// as model::Scenario::planned_response_lag, from the acting field the tracker knows) and
    /// track it through the lag; the first plan must have been made so too. Off by default: under
    /// the reference condition with a lag of 0.1–0.3 s it took no more cells through, and fewer
    /// at the obstacle (docs/control.md, "Through a response lag").
    bool plan_with_lag = false;
    /// With a response lag and plan_with_lag off, start each (lag-free) re-plan from the field
    /// the cell acts on, E_c, instead of the field last commanded: the tracker reads a plan's
    /// field as the one the cell should act on and leads the command to it, so the plan
    /// continues from where the cell's field is, not from the lead's overshoot.
    bool replan_from_acting_field = true;
    /// With plan_with_estimated_cell: the re-plan's cell turns as a cell of k_τ −
    /// torque_margin σ_τ would (ReplanningCell), a cautious plan while the estimate is still
    /// uncertain (≥ 0). Default 0: the estimate itself. On every re-plan, 1.5 with the
    /// estimator's torque_scale_sigma at 0.22 takes more cells past the obstacle (97.0 % of 200
    /// against 92.5 %, one side tried, no obstacle_torque_margin) and fewer along tight walls and
    /// the random chains, every median 3–12 % slower (docs/control.md, "The torque margin");
    /// obstacle_torque_margin keeps the gain without the cost.
    double torque_margin = 0.0;
    /// With plan_with_estimated_cell: while an obstacle stands on the straight way from the
    /// estimated centre to the next waypoint (ObstacleInTheWay on the planning scenario), the
    /// re-plan's cell is the one of k_τ − m σ_τ with m the larger of this and torque_margin
    /// (≥ 0). Default 3: on the obstacle example, with each re-plan solved round both sides,
    /// 199 of 200 reference cells pass against 192 at 0 (docs/control.md, "The torque margin
    /// near an obstacle"); a scenario without obstacles never uses it.
    double obstacle_torque_margin = 3.0;
    TrackingController::Options tracking = ReplanningTrackerOptions();
    /// Re-plans are made on TrackingScenario(scenario, reserve), like the first plan should be.
    TrackingReserve reserve = ReplanningReserve();
    /// The re-planning problem's options: ReplanningOptions() (the other side of an obstacle
    /// tried on every re-plan whose first leg has one).
    optimal_control::ReplanningProblem::Options replanning = ReplanningOptions();
    /// Throws std::invalid_argument naming the option when invalid.
    void Validate() const;
  };

  struct Counters {
    long requested = 0;  ///< re-plans asked for
    long installed = 0;  ///< handed to the tracker
    long failed = 0;     ///< solver or verification failed: the previous plan kept
    long stale = 0;      ///< refused on arrival: too old, or its waypoint passed meanwhile
    long worse = 0;      ///< refused on arrival: later than the plan followed (max_delay)
    long deferred = 0;  ///< ticks a due request waited for the field to be within the plans' bounds
    /// Solves that started from the default guess: neither the previous solution nor the first
    /// plan, shifted to the request and re-simulated from it, reached the window's first waypoint.
    long cold_started = 0;
    long iteration_limit = 0;  ///< of `failed`: stopped at max_iterations
    /// Of `installed`: plans that go round an obstacle on the other side than their guess
    /// (ReplanningProblem::Options::try_other_side).
    long other_side = 0;
    /// Of `failed`: stopped at the wall-clock deadline (threaded mode).
    long deadline = 0;
    /// Of `failed`: Ipopt found the constraints locally infeasible.
    long infeasible = 0;
    /// Of `failed`: converged, but the full model missed a waypoint or a bound.
    long unverified = 0;
  };

  /// Solve times are kept as counts of bins this wide [s]; the last of kSolveTimeBins holds
  /// every solve of kSolveTimeBins · kSolveTimeBin (1 s) or longer.
  static constexpr double kSolveTimeBin = 0.5e-3;
  static constexpr int kSolveTimeBins = 2000;

  /// Keeps a reference to `scenario` (which must outlive the controller) and a copy of the first
  /// plan (a verified schedule from the scenario's start, planned on TrackingScenario(scenario,
  /// options.reserve)); builds the re-planning problem on that scenario.
  RecedingHorizonController(const model::Scenario& scenario, model::FieldSchedule plan,
                            const Options& options);
  ~RecedingHorizonController() override;

  [[nodiscard]] const char* name() const noexcept override { return "receding-horizon"; }
  void Reset(const ControlContext& context) override;
  FieldVector Update(const Measurement& measurement) noexcept override;
  [[nodiscard]] bool Finished() const noexcept override { return tracker_.Finished(); }
  void BackgroundWork() noexcept override;
  /// Adds counters() — "requested", "installed", "failed", "stale", "worse", "deferred",
  /// "cold_started", "iteration_limit", "other_side", "deadline", "infeasible", "unverified" —
  /// and the solve times.
  void Tally(ControllerTally& tally) const override;

  /// Since the last Reset.
  [[nodiscard]] Counters counters() const;
  /// Adds the wall time of each solve since the last Reset (ReplanningProblem::Solve, failed
  /// ones included) to `histogram`, kSolveTimeBins bins of kSolveTimeBin (resized to that when
  /// smaller): called on many controllers in turn, it merges their solves. Read it with
  /// SolveTimeQuantile.
  void AddSolveTimes(std::vector<long>& histogram) const;
  [[nodiscard]] const TrackingController& tracker() const { return tracker_; }

 private:
  enum State : int { kIdle = 0, kRequested = 1, kReady = 2 };
  struct Request {
    double time = 0.0;
    model::Pose pose;
    FieldVector field = FieldVector::Zero();
    FieldVector acting = FieldVector::Zero();  // the field the cell acts on (the lag's state)
    std::size_t next_waypoint = 0;
    std::size_t window_last = 0;      // the last waypoint the re-plan covers
    double followed_remaining = 0.0;  // on the followed plan, to that waypoint [s]
    bool swaying = false;             // planned on the swaying model, with `sway`
    model::SwayParameters sway;       // its phase at the request's time
    model::CellParameters cell;       // the cell planned for
  };
  void Solve(bool threaded) noexcept;  // the request → spare_ (or a failure)
  void StopWorker();

  const model::Scenario& scenario_;
  model::Scenario planning_;  // TrackingScenario(scenario_, reserve), through the lag if asked
  model::FieldSchedule plan_;
  Options options_;
  TrackingController tracker_;
  std::unique_ptr<optimal_control::ReplanningProblem> problem_;
  std::unique_ptr<ReferencePath> spare_;
  std::vector<model::Waypoint> ahead_;
  Request request_;
  std::atomic<int> state_{kIdle};
  double ready_at_ = 0.0;
  double feedback_lag_ = 0.0;  // the tracker's τ_m, set at Reset (read by the solve)
  bool from_acting_ = false;   // re-plans start from E_c (replan_from_acting_field, a lag)
  double next_request_ = 0.0;
  std::atomic<long> requested_{0}, installed_{0}, failed_{0}, stale_{0}, worse_{0};
  std::atomic<long> deferred_{0}, cold_started_{0}, iteration_limit_{0}, other_side_{0};
  std::atomic<long> infeasible_{0}, unverified_{0};
  std::atomic<long> deadline_{0};
  std::unique_ptr<std::atomic<long>[]> solve_time_bins_;  // kSolveTimeBins, since Reset
  bool ready_other_side_ = false;              // the ready result went round the other side
  bool replanned_ = false;                     // the tracker follows a re-plan (not the first plan)
  std::optional<model::SwayParameters> sway_;  // the context's (its phase unknown)
  bool swaying_asked_ = false;                 // the last request was for a plan with the sway
  // Threaded mode.
  std::thread worker_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<bool> stop_{false};
};

}  // namespace galvaplan::control
