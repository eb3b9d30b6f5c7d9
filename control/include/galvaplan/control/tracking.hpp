// TrackingController: follows a verified plan with a swaying, mismatched cell seen by a camera.
//
// The reference. The plan's schedule E_p(t) run on the nominal overdamped model (dynamics.hpp)
// from the plan's start pose, sampled every h (reference_step): p_i, φ_i, the turning rate
// ω_i = φ̇_i, the speed v_i and the field magnitude m_i = |E_p(t_i)|; after the plan's end it
// goes on straight along φ_N for `extension` seconds (a cell a little short of the last disc
// carries on into it). A plan made with the sway (its phase known, model::Scenario::
// planned_sway) is sampled on the swaying model: the cilia act at b = φ + φ̄(t), φ_i in a sample
// is that planned body axis and ω_i = ḃ_i includes the planned φ̄'(t_i) (Sample::sway_rate);
// past the plan's end the reference goes on along the mean axis, still swaying.
// The reference is indexed by progress, not by the clock: each tick the
// index i advances (never back) to the sample nearest the estimated centre within
// `search_window` seconds ahead, so a late cell is steered along the path, not toward where
// the plan would be by now.
//
// The feedback: a time-varying LQR on the path-frame error. With the cross-track error
// e_y = (p − p_i)·n_i (n_i the left normal) and the heading error e_φ = b − φ_i of the body
// axis b (the axis the cilia act at: it is what moves the cell, sway or not), the overdamped
// model linearized along the reference is the double integrator of the plan's speed,
//   ė_y = v_i e_φ,   ė_φ = u,   u = ḃ − ω_i,
// discretized over h (A_i = [1, v_i h; 0, 1], B_i = [v_i h²/2; h]). One backward Riccati pass
// over the whole reference (extension included, so the gains at the plan's end are those of a
// long horizon) gives K_i for the cost Σ (e_y/ŷ)² + (e_φ/φ̂)² + (u/û)², and the commanded turn
// rate of the body axis is ḃ* = ω_i − K_i (e_y, e_φ), within ± max_turn_rate.
//
// The field that gives it. The estimator (state_estimator.hpp) says how fast the sway turns
// the axis, φ̄'(t), and how strong the cell's torque is, k_τ; the cilia must supply
//   τ* = D' (ḃ* − φ̄'(t)) / k_τ                                                          (Eq. 9)
// — the sway is cancelled, not fought by feedback (with a plan made with the sway ω_i holds the
// planned φ̄', so the cilia supply only its difference from the estimated one; before the phase
// is estimated the planned φ̄' stands in for it). At the plan's magnitude m = m_i (clamped to
// [E_min, E_max]) τ(α, m) is odd in the relative angle α = b − ψ and |τ| rises on [0, α*] to
// its peak (Eq. 5), so α = −sign(τ*) τ⁻¹(|τ*|) by bisection on [0, α*] (α* when |τ*| is beyond
// the peak), and the target field is E* = m (cos ψ, sin ψ), ψ = b − α. Torque and propulsion
// depend on α through sin α, cos² α and |cos α| alone (Eqs. 5, 6), so α and sign(α) π − α — E*
// and its mirror image in the line across the axis, E* − 2 (E*·e_b) e_b — turn and push the cell
// alike. A plan may hold its field behind the axis — a re-plan that starts from a field there,
// often where the sway has turned the axis past it, keeps it there while that is faster than
// swinging it round — and the target is then put on the plan's side too
// (follow_plans_field_side, on in the receding-horizon controller's tracker): aimed ahead, the
// field would swing round through the axis while the plan's stays behind it, and the cell would
// leave the plan. Not while an obstacle stands on the straight way to the next waypoint
// (ObstacleInTheWay): there the target stays ahead, as a plan that swings the field back ahead
// later would have it swung round through small magnitudes for a few tenths of a second, on no
// plan, beside the obstacle.
//
// The limits by construction. The command moves from the last one toward E* by at most
// max_rate·Δ (a straight line in the field plane) and is then projected onto |E| ≤ E_max, the
// plant's own rule (plant.hpp): the electrodes never clip it. A free start (no field before
// t = 0) applies the first command whole, as a plan's first field is.
//
// Through a response lag (ControlContext::response_lag = τ > 0: the cell acts on E_c,
// Ė_c = (E_a − E_c)/τ) E* is the field the cell should act on. The tracker knows E_c from its
// own commands (the plant's exact rule over a held tick) and aims the command at
//   E_a* = E_c + (E* − E_c) / (1 − e^(−T/τ)),   T = lag_settling_time,
// the field that, held, would bring E_c to E* in T; then the limits as above. With plan_with_lag
// the plan was made through the lag, and its reference is its path through it.
// The lead leaves the acting field a first-order response to the target with time constant
// τ_m = τ (1 − e^(−T/τ)) (τ without a lead), and the LQR is designed for it
// (lag_aware_feedback): the acting turn-rate error u_c = ḃ_c − ω_i, with ḃ_c = k_τ τ(b − ψ_c,
// |E_c|)/D' + φ̄'(t) what the cilia turn the axis at under E_c, becomes a third state,
//   ė_y = v_i e_φ,   ė_φ = u_c,   u̇_c = (u − u_c)/τ_m,
// discretized exactly over h with u held (ρ = e^(−h/τ_m), g1 = τ_m (1 − ρ), g2 = τ_m (h − g1)):
//   A_i = [1, v_i h, v_i g2; 0, 1, g1; 0, 0, ρ],   B_i = [v_i (h²/2 − g2); h − g1; 1 − ρ],
// the same cost (u_c unweighted), and ḃ* = ω_i + τ_m ḋ_i − K_i (e_y, e_φ, u_c): the plan's cilia
// rate d = ω_i − φ̄' is led by τ_m ḋ (ω̇_i from the samples, φ̄'' the estimator's), so that the
// acting rate follows the plan's instead of trailing it by τ_m.
//
// Why not an LQR on the field itself (the field in the state, its rate as the input)? The sway
// turns the axis by up to ±63° at up to 4 rad/s (Sec. 3.5's ω = 2, V_Ȳ/V_X̄ = 1): cancelling it
// needs the field's direction to swing with it, far from the plan's field, where a
// linearization about the plan does not hold. Inverting the torque (exact, Eq. 5) keeps the
// body axis on the plan and leaves the LQR the small path-frame errors it linearizes well.
//
// Before the first frame, with a free start, the field is off when a wall or an obstacle is
// within the cell's reach of the start in the time the rate limit takes to turn the field round
// (field_off_near_walls, StartNearerThanTurnRound), or always (field_off_until_first_frame): the
// swaying axis starts up to 63° off the plan's heading, and a plan's first field aimed for the
// plan's heading can be on the wrong side of it, where the rate limit takes ~0.3 s to swing it
// across; the first command after the first frame, aimed at the axis the camera saw, is applied
// whole (the plant's free start is the field's switching on). Otherwise, and with a start field,
// the plan's field is played open loop until the first frame — but a free start's blind field
// is aimed along the route (blind_field_along_route) when the plan's would turn one of the
// sway's extreme start axes, b± = φ0 ± arctan(ω V_Ȳ / V_X̄), away from it: the Ludloff torque
// turns the axis toward the field's side, sign τ = sign sin(ψ − b) (Eq. 5), and a start whose
// axis is within 90° of the route's chord χ — the direction from the start to the plan's first
// position route_chord_length from it, or to its end — must turn toward χ, the way
// sign(χ − b). A field along χ turns every such start that way; the plan's first field, made
// for an axis at φ0, turns the sway's extremes one way, right for one of them on a straight
// route (where it lies across the axis, for speed, Eq. 6). Finished() turns true when the
// progress index has reached the plan's end and the estimated centre has passed every
// waypoint in order (the controller's own judge, on the estimate; judge_margin_sigmas can shrink
// its discs by a multiple of the camera's position σ and its heading windows by the same
// multiple of its angle σ, since the plant judges the true centre and the direction of travel),
// or the extension runs out.
//
// The return to a missed waypoint (return_to_missed). When the progress index is miss_time past
// the sample where the plan reaches the next waypoint w and the estimated centre has never been
// inside w's disc (its heading window alone missed does not count: the plant judges that later,
// on the direction of travel), the progress is held and the body axis is steered back: at E_max,
// ḃ* = clamp(k (β − b), ± ω_r) toward the bearing β of the aim point, which is w, or, for a
// heading window (h, tol) while the bearing is outside it, the point 2R behind w along h. R is
// the nominal cell's turning radius at E_max turning at ω_r (return_turn_rate, its relative
// angle from τ⁻¹). A disc (radius r = half w's) that lies inside the turning circle — the circle
// of radius R tangent to the axis on the side of the aim, |c − aim| < R − r, i.e.
// d² − 2 d R |sin e| + 2 R r − r² < 0 for the distance d and bearing error e — cannot be reached
// by turning toward it, and the axis is held straight until it can. It ends when the judge
// passes w or a new reference is swapped in. A plan that does not reach w at all — a re-plan
// whose window of waypoints ended before w, followed while the re-plans after it fail — counts
// as missed once the progress is miss_time into its extension: the axis is steered to w the
// same way instead of along the extension, which leads off straight (into a wall, on the
// zigzag).
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "galvaplan/control/controller.hpp"
#include "galvaplan/control/state_estimator.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::control {

/// What a plan meant to be tracked leaves in reserve: a swaying, mismatched cell needs room to
/// be corrected. TrackingScenario applies it to a scenario, and that scenario is planned.
struct TrackingReserve {
  /// Waypoints reached within this fraction of their radius and of their heading window.
  double waypoint_fraction = 0.5;
  /// Added to every obstacle's radius and kept from every wall [m].
  double clearance = 25e-6;
  /// Share of the cell's turning authority the plan may not use (its rotational drag is
  /// planned × 1 / (1 − turn_reserve)): the sway and a weaker cell need it. Swimming speed is
  /// unchanged. (The receding-horizon controller, which re-plans for the cell as estimated,
  /// keeps 0.1 by default: ReplanningReserve, receding_horizon.hpp.)
  double turn_reserve = 0.25;
  /// Share of the field's rate limit the plan may not use.
  double rate_reserve = 0.3;
  /// The plan's field magnitude is kept ≥ this fraction of E_max (and ≥ E_min): the torque, and
  /// with it the authority to cancel the sway, falls with |E| (τ ∝ 1 + β|E|, Eq. 5), and a plan
  /// that drops |E| to swing the field round quickly leaves the tracker none.
  double min_field_fraction = 0.6;
  /// Share of the cell's peak turn rate the plan may not use, kept with the cell's true drag: a
  /// bound |φ̇| ≤ (1 − turn_rate_reserve) × the peak at every node of the plan
  /// (model::Scenario::turn_rate_fraction). Unlike turn_reserve, the plan then turns the cell as
  /// the cell turns, at field angles the tracker also holds. 0 by default (docs/control.md, "The
  /// turn-rate reserve", measures 0.05 with a turn_reserve of 0.05 on the receding-horizon
  /// controller).
  double turn_rate_reserve = 0.0;
  /// Throws std::invalid_argument naming the member when invalid.
  void Validate() const;
};

/// The scenario with `reserve` taken out: smaller waypoint discs and heading windows, larger
/// obstacles, a smaller chamber, a cell that turns more slowly or a bound on its planned turn
/// rate, a lower rate limit. Throws
/// std::invalid_argument when the reserve is invalid, model::ScenarioError when what is left is
/// not a valid scenario (a chamber narrower than twice the clearance, ...).
model::Scenario TrackingScenario(const model::Scenario& scenario,
                                 const TrackingReserve& reserve = {});

/// The reserves to try, in order, when no plan can be found with `full`: `full`, then half of it
/// (waypoint_fraction 0.75, every other member halved), then none. A planner that fails at one
/// tries the next; `galvaplan track` and the benchmarks do.
std::array<TrackingReserve, 3> RelaxedReserves(const TrackingReserve& full);

/// Plans a scenario on TrackingScenario(scenario, r) for r in RelaxedReserves(full), in turn,
/// until one plans. `plan` is the planner (the caller's: control does not depend on planners):
/// it returns the schedule, or empty with why in `message`.
struct RelaxedPlan {
  std::optional<model::FieldSchedule> schedule;  ///< empty: no reserve planned
  TrackingReserve reserve;                       ///< the reserve `schedule` was made with
  bool relaxed = false;                          ///< `full` found no plan
  std::string message;                           ///< the last failure's message
};
using ReservePlanner = std::function<std::optional<model::FieldSchedule>(const model::Scenario&,
                                                                         std::string& message)>;
RelaxedPlan PlanWithRelaxedReserves(const model::Scenario& scenario, const TrackingReserve& full,
                                    const ReservePlanner& plan);

/// True when a wall of the chamber or an obstacle is nearer the scenario's start than the
/// nominal cell swims at E_max in 2 E_max / max_rate, the time the rate limit takes to turn the
/// field round (false without a rate limit).
bool StartNearerThanTurnRound(const model::Scenario& scenario);

/// True when the segment from `from` to `to` passes within the radius of one of the scenario's
/// obstacles (a leg that has to go round one). Allocation-free.
bool ObstacleInTheWay(const model::Scenario& scenario, const Eigen::Vector2d& from,
                      const Eigen::Vector2d& to) noexcept;

/// The blind start's test (TrackingController::Options::blind_field_along_route): true when the
/// field `first_field` [V/m] turns one of the start axes heading ± sway_extreme [rad] that lie
/// within 90° of the route's direction `chord` [rad] away from it (the torque's sign is
/// sign sin(ψ − b), Eq. 5, and such an axis b must turn the way sign(χ − b)). A zero field turns
/// nothing away.
bool FieldTurnsAStartAwayFromRoute(double heading, double sway_extreme, double chord,
                                   const Eigen::Vector2d& first_field) noexcept;

/// The largest angle of the swaying axis off the mean one, arctan(ω V_Ȳ / V_X̄) (0 without the
/// spiral).
double SwayExtremeAngle(const model::SwayParameters& sway) noexcept;

/// A plan as the tracker follows it: samples of the nominal path, with their LQR gains.
class ReferencePath {
 public:
  struct Sample {
    double time;              ///< plan time [s]
    double x, y, heading;     ///< p_i [m], φ_i [rad] (continuous)
    double turn_rate;         ///< ω_i [rad/s]
    double speed;             ///< v_i [m/s]
    double magnitude;         ///< m_i [V/m]
    double gain_y, gain_phi;  ///< K_i
    double sway_rate = 0.0;   ///< the plan's φ̄'(t_i) [rad/s] (0 when planned without sway)
    double gain_rate = 0.0;   ///< K_i's third entry, on the acting turn rate (feedback_lag > 0)
    /// cos α of the plan's field from the body axis: < 0 when the plan holds it behind the axis
    /// (the mirror side, π − α).
    double field_along = 1.0;
  };
  struct Weights {
    double cross_track = 20e-6;  ///< ŷ [m]
    double heading = 0.5;        ///< φ̂ [rad]
    double turn_rate = 2.0;      ///< û [rad/s]
  };

  /// Samples `schedule` from `start` on the nominal model of `cell` every `step` seconds, adds
  /// `extension` seconds straight, and runs the Riccati pass. With `sway` (the plan's, its t = 0
  /// the plan's), the model is the swaying one: `start.heading` is the mean axis φ, and each
  /// sample's heading is the body axis φ + φ̄(t). With a `lag` τ > 0 the cell acts on the
  /// schedule's field through it (model::ActingFieldSchedule from `start_acting`), and the
  /// samples' magnitudes are the acting field's. With a `feedback_lag` τ_m > 0 the Riccati pass
  /// is the three-state one of a command that reaches the cell through a first-order lag τ_m
  /// (the tracker's maths above). Allocates; throws std::invalid_argument on an empty schedule
  /// or invalid numbers.
  void Build(const model::CellParameters& cell, const model::Pose& start,
             const model::FieldSchedule& schedule, double step, double extension,
             const Weights& weights, const model::SwayPath* sway = nullptr, double lag = 0.0,
             const model::FieldVector& start_acting = model::FieldVector::Zero(),
             double feedback_lag = 0.0);

  /// Records when the plan (its samples before the extension) first comes within each waypoint's
  /// radius, in order, from route[first] on: what a re-planning controller compares plans by.
  /// Allocates (once per route size).
  void FindArrivals(const std::vector<model::Waypoint>& route, std::size_t first);
  /// Plan time at which waypoint `index` of the route is reached; NaN when it is not reached,
  /// not searched for, or FindArrivals was not called.
  [[nodiscard]] double arrival(std::size_t index) const;
  /// The sample at that time; kNoSample when there is none.
  [[nodiscard]] std::size_t arrival_sample(std::size_t index) const;
  static constexpr std::size_t kNoSample = static_cast<std::size_t>(-1);

  [[nodiscard]] const std::vector<Sample>& samples() const { return samples_; }
  [[nodiscard]] std::size_t plan_samples() const {
    return plan_samples_;
  }  ///< before the extension
  [[nodiscard]] double step() const { return step_; }
  [[nodiscard]] double duration() const { return duration_; }  ///< the plan's

 private:
  void LaggedRiccati(const Weights& weights, double lag);

  std::vector<Sample> samples_;
  std::vector<double> arrivals_;
  std::vector<std::size_t> arrival_samples_;
  std::size_t plan_samples_ = 0;
  double step_ = 0.0, duration_ = 0.0;
};

class TrackingController final : public Controller {
 public:
  struct Options {
    double reference_step = 2e-3;  ///< h [s]
    double extension = 2.0;        ///< straight reference after the plan's end [s]
    double search_window = 0.25;   ///< how far ahead the progress index looks [s]
    ReferencePath::Weights weights;
    double max_turn_rate = 8.0;  ///< bound on the feedback's share of ḃ*, |ḃ* − ω_i| [rad/s]
    /// The approach angle to the path far from it [rad] (default 60°).
    double max_approach_angle = 1.0471975511965976;
    /// Cancel the sway with the estimator's φ̄' once its phase confidence reaches this (0: always).
    double sway_confidence = 0.5;
    bool cancel_sway = true;
    /// Aim the field on the side of the body axis the plan holds its own on (see above): where
    /// the plan's field lies behind the axis (Sample::field_along < 0), the target is the mirror
    /// image of E*, at sign(α) π − α, which turns and pushes the cell alike — except while an
    /// obstacle stands on the straight way to the next waypoint. false (the default): always
    /// ahead, at α on [−α*, α*]. The receding-horizon controller turns it on for its tracker
    /// (ReplanningTrackerOptions): its re-plans start from the field where it is, behind the
    /// axis or not, and under the reference condition following them there takes the medians of
    /// turn90 and the U-turn down by 5–6 % and turn90 through a 300 ms lag in 60 % of cells
    /// against 40 %. The tracker alone, on its one plan, loses on the U-turn with it (a median
    /// 2.71× the nominal plan against 2.24×; docs/control.md).
    bool follow_plans_field_side = false;
    /// With a free start, keep the field off until the first frame (see above); false: play
    /// the plan's field open loop until then.
    bool field_off_until_first_frame = false;
    /// With a free start, keep the field off until the first frame anyway when a wall or an
    /// obstacle is nearer the scenario's start than the cell swims at E_max in the time the rate
    /// limit takes to turn the field round, 2 E_max / max_rate (StartNearerThanTurnRound): a
    /// blind first field on the wrong side of the axis cannot be swung across before the cell
    /// is there.
    bool field_off_near_walls = true;
    /// With a free start and the field on before the first frame, aim it along the route's
    /// chord (at the plan's magnitude) where the plan's first field would turn one of the
    /// sway's extreme start axes away from the route (see above); false (the default): the
    /// plan's field. The receding-horizon controller turns it on for its tracker
    /// (ReplanningTrackerOptions: its first re-plan starts from the blind field); the tracker
    /// alone, which follows the plan the field was made for, keeps 3–6 cells more of 200 with
    /// the plan's field on straight, the obstacle and the wall (docs/control.md).
    bool blind_field_along_route = false;
    /// The chord's length: from the start to the plan's position this far from it, or to the
    /// plan's end when it never gets so far [m].
    double route_chord_length = 1e-3;
    /// The controller's own judge (Finished, next_waypoint) sees a waypoint reached only when
    /// the estimated centre is this many camera position sigmas (ControlContext::position_noise)
    /// inside its disc (the radius shrunk by at most half), and the estimated body axis this
    /// many camera angle sigmas (ControlContext::angle_noise) inside its heading window (the
    /// tolerance shrunk by at most half): the plant judges the true centre, and the heading on
    /// the direction of travel, so a pass the estimate puts just inside a rim may be outside
    /// it. A waypoint the own judge has not seen is planned for again. Default 0 (the disc and
    /// the window themselves); the receding-horizon controller's tracker uses 3
    /// (ReplanningTrackerOptions), which took its judges' disagreements away on straight and
    /// the U-turn (docs/control.md).
    double judge_margin_sigmas = 0.0;
    /// Return to a missed waypoint (see above): once the progress is `miss_time` past the plan's
    /// arrival at the next waypoint and the estimated centre has not been inside its disc (or
    /// `miss_time` past the plan's end, when the plan does not reach that waypoint), the
    /// axis is steered back to it at E_max until it is passed or a new reference is swapped in.
    /// In the re-planner it takes the zigzag's 200 reference cells from 76.0 % to 90.5 % (a
    /// slower tail) and changes at most two cells' outcome on each other example; the tracker
    /// alone it takes from 34.5–71 % to 100 % on straight, turn90 and the U-turn, with the
    /// median cell looping back (docs/control.md).
    bool return_to_missed = true;
    /// [s] Long enough for a re-planner's next plans (every 0.1 s) to come first: at 0.2 s the
    /// return's wide turn cost two straight cells the re-plans would have saved.
    double miss_time = 0.5;
    double return_turn_rate = 3.0;  ///< the return's largest ḃ* [rad/s]
    double return_gain = 5.0;       ///< ḃ* = gain · (bearing − b) [1/s], within ± that
    /// With a response lag τ (ControlContext::response_lag) the target is the field the cell
    /// should act on, and the command leads it so that the acting field would reach it in this
    /// time with the command held (see above): E_a = E_c + (E* − E_c) / (1 − e^(−T/τ)). 0: the
    /// target is commanded as it is.
    double lag_settling_time = 0.05;
    /// With a response lag, design the LQR for a command that reaches the cell through a lag
    /// (see above): τ_m = τ (1 − e^(−T/τ)), the time constant the lead leaves (τ without it),
    /// the acting turn rate a third state, and the plan's turn rate led by τ_m. false: the
    /// lag-free LQR of the two path-frame errors.
    bool lag_aware_feedback = true;
    /// The plan was made through the plant's response lag (ControlContext::response_lag, as
    /// model::Scenario::planned_response_lag): its reference is then its path through the lag.
    /// Off by default (docs/control.md, "Through a response lag").
    bool plan_with_lag = false;
    StateEstimator::Options estimator;
    /// The cell the plan was made for (TrackingScenario's); empty: the scenario's.
    std::optional<model::CellParameters> plan_cell;
    /// Throws std::invalid_argument naming the option when invalid.
    void Validate() const;
  };

  /// Keeps a copy of the plan (a verified schedule from the scenario's start).
  explicit TrackingController(model::FieldSchedule plan);
  TrackingController(model::FieldSchedule plan, const Options& options);
  ~TrackingController() override;

  [[nodiscard]] const char* name() const noexcept override { return "tracking"; }
  void Reset(const ControlContext& context) override;
  FieldVector Update(const Measurement& measurement) noexcept override;
  [[nodiscard]] bool Finished() const noexcept override { return finished_; }

  /// Follows `reference` from now on (its first sample near the cell), handing the one
  /// followed so far back in `reference`: a pointer swap, no allocation.
  void SwapReference(std::unique_ptr<ReferencePath>& reference) noexcept;
  [[nodiscard]] const ReferencePath& reference() const { return *reference_; }
  [[nodiscard]] const StateEstimator& estimator() const { return estimator_; }
  /// The next waypoint by the controller's own judge (== count when all are passed).
  [[nodiscard]] std::size_t next_waypoint() const;
  /// The last field commanded [V/m].
  [[nodiscard]] const FieldVector& field() const { return field_; }
  /// The field the cell acts on at the last Update's tick (before that tick's command acts), as
  /// the commands so far and the response lag make it (the previous command without a lag)
  /// [V/m].
  [[nodiscard]] const FieldVector& acting_field() const { return acting_at_tick_; }
  /// τ_m the LQR is designed for since the last Reset (Options::lag_aware_feedback; 0 without
  /// a lag) [s]: a reference built for this tracker passes it to ReferencePath::Build.
  [[nodiscard]] double feedback_lag() const { return feedback_lag_; }
  [[nodiscard]] std::size_t progress() const { return index_; }
  /// Steering back to a missed waypoint (return_to_missed).
  [[nodiscard]] bool returning() const { return returning_; }
  /// The estimated centre's distance from the reference sample it has progressed to, at the last
  /// Update [m] (0 before the first frame).
  [[nodiscard]] double tracking_error() const { return tracking_error_; }
  [[nodiscard]] const Options& options() const { return options_; }

  /// τ⁻¹: the relative angle α = b − ψ at which the nominal cell's torque is `torque` at field
  /// magnitude `magnitude` (the peak's angle beyond the peak). Public for the tests.
  [[nodiscard]] double RelativeAngleForTorque(double torque, double magnitude) const noexcept;

 private:
  // ḃ* toward the missed waypoint `w` (or its approach point).
  [[nodiscard]] double ReturnRate(const StateEstimate& est,
                                  const model::Waypoint& w) const noexcept;

 private:
  model::FieldSchedule plan_;
  Options options_;
  const model::Scenario* scenario_ = nullptr;
  std::unique_ptr<ReferencePath> reference_;
  StateEstimator estimator_;
  std::optional<model::LudloffForces> forces_;
  double rotational_drag_ = 0.0;
  double peak_angle_ = 0.0;        // α*: |τ| is largest there
  double peak_torque_unit_ = 0.0;  // |τ(α*, m)| / (1 + β m)
  double max_step_ = 0.0;          // largest field change per tick [V/m]
  double tick_ = 1e-3;
  FieldVector field_ = FieldVector::Zero();
  FieldVector acting_ = FieldVector::Zero();  // E_c at this tick, from the commands and the lag
  FieldVector acting_at_tick_ = FieldVector::Zero();  // E_c at the last Update's tick
  double lag_decay_ = 0.0;                            // e^(−Δ/τ) (0 without a lag)
  double lag_lead_ = 1.0;                             // 1 / (1 − e^(−T/τ)) (1: no lead)
  double feedback_lag_ = 0.0;  // τ_m of the lag-aware LQR (0: the lag-free one)
  bool free_start_ = true, first_ = true;
  bool field_off_ = false;          // the field off until the first frame (the options, the start)
  bool blind_along_route_ = false;  // the blind field along the route (blind_field_along_route)
  FieldVector route_direction_ = FieldVector::UnitX();  // the route's chord, a unit vector
  std::size_t index_ = 0;
  double tracking_error_ = 0.0;
  bool returning_ = false;        // steering back to a missed waypoint
  std::size_t miss_samples_ = 0;  // miss_time in reference samples
  double return_radius_ = 0.0;    // the return's turning radius: fastest speed / its turn rate
  std::vector<model::Waypoint> judged_waypoints_;  // the judge's discs (judge_margin_sigmas)
  std::optional<model::WaypointSequence> judge_;
  bool finished_ = false;
};

}  // namespace galvaplan::control
