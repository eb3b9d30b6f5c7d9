// The direct-collocation transcription of a scenario (private; collocation.hpp has the maths).
// Evaluates objective, constraints, the sparse constraint Jacobian and the sparse Hessian of the
// Lagrangian; knows nothing of Ipopt, so tests check every derivative by finite differences.
//
// Sparse derivatives are emitted by one code path per quantity into an accumulator that, the
// first time, records the structure (unique (row, col) pairs and, per emitted entry, its slot)
// and afterwards only adds values into those slots: structure and values cannot disagree, and
// the structure is computed once.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <utility>
#include <vector>

#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/sway.hpp"
#include "galvaplan/optimal_control/collocation.hpp"

namespace galvaplan::optimal_control::detail {

/// Solver-side units: positions in mm, angles in rad, fields in V/cm, times in s.
inline constexpr double kMetresPerUnit = 1e-3;
inline constexpr double kVoltsPerMetrePerUnit = 100.0;

class SparseAccumulator {
 public:
  /// Records the structure on the first pass (Begin(nullptr)) and adds values afterwards.
  void Begin(double* values) {
    values_ = values;
    cursor_ = 0;
    recording_ = !frozen_;
  }
  void End() { frozen_ = true; }
  void Add(int row, int col, double value, bool lower_triangle = false) {
    if (lower_triangle && col > row) std::swap(row, col);
    if (recording_) {
      const auto [it, inserted] = index_.try_emplace({row, col}, static_cast<int>(entries_.size()));
      if (inserted) entries_.emplace_back(row, col);
      tape_.push_back(it->second);
    } else {
      values_[tape_[cursor_++]] += value;
    }
  }
  const std::vector<std::pair<int, int>>& entries() const { return entries_; }

 private:
  std::map<std::pair<int, int>, int> index_;
  std::vector<std::pair<int, int>> entries_;
  std::vector<int> tape_;
  std::size_t cursor_ = 0;
  double* values_ = nullptr;
  bool recording_ = true, frozen_ = false;
};

class Transcription {
 public:
  /// A uniform mesh: `intervals_per_leg` equal intervals in every leg.
  Transcription(const model::Scenario& scenario, const CollocationSolver::Options& options,
                int intervals_per_leg);
  /// Any mesh: leg k has intervals of h = T_k · leg_fractions[k][i] (each leg's fractions > 0,
  /// summing to 1).
  Transcription(const model::Scenario& scenario, const CollocationSolver::Options& options,
                std::vector<std::vector<double>> leg_fractions);

  // Layout: node j (0 … M) holds (X, Y, φ, ex, ey) at 5j; the leg durations T_k follow; with a
  // planned sway, the node times t_j (0 … M) come last. Leg k runs from node LegFirstNode(k) to
  // LegEndNode(k) (shared with the next leg).
  int legs() const { return legs_; }
  int intervals() const { return static_cast<int>(fraction_.size()); }
  int nodes() const { return intervals() + 1; }
  int LegOfInterval(int interval) const { return leg_of_interval_[interval]; }
  /// Interval i's share of its leg's duration.
  double Fraction(int interval) const { return fraction_[static_cast<std::size_t>(interval)]; }
  /// h_i = T_leg / Divisor(i) (N on a uniform leg).
  double Divisor(int interval) const { return divisor_[interval]; }
  /// Where node `node` of leg `leg` lies in the leg, as a fraction of T_leg in [0, 1] (on a
  /// uniform leg exactly (node − first) / N, as the arithmetic of the uniform mesh always was).
  double NodePosition(int leg, int node) const;
  /// N when leg `leg` is uniform, else 0.
  int UniformIntervals(int leg) const { return uniform_n_[leg]; }
  int LegFirstNode(int leg) const { return leg == 0 ? 0 : leg_end_node_[leg - 1]; }
  int LegEndNode(int leg) const { return leg_end_node_[leg]; }
  /// The tightest turn's radius at E_max [m] (model::TightestLeftTurn; the same at every |E|).
  double turning_radius() const { return turning_radius_; }
  /// Largest number of intervals in a leg.
  int MaxIntervalsPerLeg() const;
  int num_variables() const {
    return 5 * nodes() + legs_ + (sway_ ? nodes() : 0) + (lagged() ? 2 * nodes() : 0);
  }
  int num_constraints() const { return static_cast<int>(lower_.size()); }
  int DurationIndex(int leg) const { return 5 * nodes() + leg; }
  static int Index(int node, int component) { return 5 * node + component; }
  /// With a planned sway: the column of node j's time t_j (t_0 = 0, t_{i+1} = t_i + h_i).
  int TimeIndex(int node) const { return 5 * nodes() + legs_ + node; }
  /// With a planned response lag: the column of node j's applied field (c = 0: x, 1: y), after
  /// everything else. (ex, ey) at Index(j, 3..4) is then the field the cell acts on, E_c.
  int AppliedIndex(int node, int c) const {
    return 5 * nodes() + legs_ + (sway_ ? nodes() : 0) + 2 * node + c;
  }
  /// The column of node j's schedule field, the electrodes' (c = 0: x, 1: y): the applied field
  /// with a lag, else (ex, ey).
  int FieldIndex(int node, int c) const {
    return lagged() ? AppliedIndex(node, c) : Index(node, 3 + c);
  }
  /// True when the scenario has a planned response lag (planned_response_lag > 0).
  bool lagged() const { return lag_ > 0.0; }
  /// Sets the applied field of `z` at the nodes where it has none (zero: a guess built from
  /// (X, Y, φ, ex, ey) and T alone): E_a = E_c + τ Ė_c by central differences,
  /// within E_max, the start field at node 0 when given. No-op without a lag or when z is not
  /// of num_variables().
  void FillAppliedField(Eigen::VectorXd& z) const;
  /// True when the scenario has a planned sway: the model is evaluated at the swayed axis
  /// φ + φ̄(t_j), so the node times are variables (TimeIndex).
  bool has_sway() const { return sway_; }
  /// Sets the node times of `z` from its leg durations (no-op without a planned sway or when z is
  /// not of num_variables()): what a
  /// guess built from (X, Y, φ, ex, ey) and T alone needs before it is solved.
  void FillNodeTimes(Eigen::VectorXd& z) const;

  void VariableBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const;
  const Eigen::VectorXd& ConstraintLower() const { return lower_; }
  const Eigen::VectorXd& ConstraintUpper() const { return upper_; }

  double Objective(const Eigen::VectorXd& z) const;
  void ObjectiveGradient(const Eigen::VectorXd& z, Eigen::VectorXd& grad) const;
  void Constraints(const Eigen::VectorXd& z, Eigen::VectorXd& g) const;

  const std::vector<std::pair<int, int>>& JacobianStructure() const { return jacobian_.entries(); }
  void JacobianValues(const Eigen::VectorXd& z, Eigen::VectorXd& values) const;
  /// Lower triangle (row ≥ column) of ∇²(σ f + Σ λ_i g_i).
  const std::vector<std::pair<int, int>>& HessianStructure() const { return hessian_.entries(); }
  void HessianValues(const Eigen::VectorXd& z, double sigma, const Eigen::VectorXd& lambda,
                     Eigen::VectorXd& values) const;

  /// Time of node j [s] for the durations in z.
  double NodeTime(const Eigen::VectorXd& z, int node) const;

  /// True when `scenario` has this transcription's structure: as many waypoints, with headings
  /// where it has them, a start field, a max_duration_s and a turn-rate bound (a
  /// turn_rate_fraction below 1) when it has them, the same obstacles
  /// (count), chamber, field bounds and objective. SetRoute then re-parameterises it.
  bool SameStructure(const model::Scenario& scenario) const;
  /// Takes `scenario`'s start (pose and field), waypoints, max_duration_s, planned sway,
  /// turn_rate_fraction and cell
  /// (its dynamics and the tightest turn of the sagitta bound); the row bounds are recomputed,
  /// the sparsity is kept. Throws std::invalid_argument when the structure differs
  /// (SameStructure).
  void SetRoute(const model::Scenario& scenario);
  const model::Scenario& scenario() const { return scenario_; }

 private:
  enum class Kind {
    kDefect,
    kMagnitude,
    kMidMagnitude,
    kRate,
    kWaypoint,
    kHeading,
    kObstacle,
    kDuration,
    kNodeTime,
    kTurnRate,
    kLag
  };
  struct Row {
    Kind kind;
    int a = 0, b = 0;  // defect: interval; magnitude: node; rate: interval; waypoint/heading:
                       // waypoint (node b); obstacle: obstacle a at node b (or midpoint if
                       // b < 0: interval −b−1); duration: —; node time: interval
  };
  // The chord midpoint of an interval against an obstacle: d = m − c, u = p_{i+1} − p_i and the
  // clearance it needs, q = radius + margin + κ|u|² (κ|u|² the sagitta bound).
  struct MidpointClearance {
    Eigen::Vector2d d, u;
    double q = 0.0;
  };
  MidpointClearance Midpoint(const Eigen::VectorXd& z, int interval, int obstacle) const;
  // Columns of the variables interval i's defect depends on nonlinearly:
  // (φ_a, ex_a, ey_a, φ_b, ex_b, ey_b, T_leg, t_a, t_b); the node times are −1 without a sway.
  std::array<int, 9> DefectColumns(int interval) const;
  void AddRow(Kind kind, int a, int b, double lower, double upper);
  // The bounds of the waypoint, heading and duration rows from scenario_.
  void RouteBounds();
  void EmitJacobian(const Eigen::VectorXd& z) const;
  // ∂D/∂w of interval `interval`'s defect by forward AD over the first N of its columns.
  template <int N>
  void DefectJacobian(const Eigen::VectorXd& z, int interval, const std::array<int, 9>& cols,
                      bool hermite_simpson, Eigen::Matrix<double, 3, 9>& dD) const;
  void EmitHessian(const Eigen::VectorXd& z, double sigma, const Eigen::VectorXd& lambda) const;
  Eigen::Matrix<double, 9, 9> DefectHessian(bool hermite_simpson, double fraction, const double* w,
                                            const Eigen::Vector3d& lambda) const;
  // φ̄(t) and its first two derivatives for the planned sway (zero without one).
  struct SwayValue {
    double angle = 0.0, rate = 0.0, acceleration = 0.0;
  };
  SwayValue Sway(double t) const;
  // The turn-rate row at node j: g = f_φ(ψ_j, E_j) / ((1 + β|E_j|) ω̂), ψ_j = φ_j + φ̄(t_j), and
  // up to `order` (0, 1 or 2) of its gradient and Hessian over (φ_j, ex_j, ey_j, t_j) (the time
  // column zero without a sway), by forward AD of that order.
  struct TurnRateValue {
    double g = 0.0;
    Eigen::Vector4d gradient = Eigen::Vector4d::Zero();
    Eigen::Matrix4d hessian = Eigen::Matrix4d::Zero();
  };
  TurnRateValue TurnRate(const Eigen::VectorXd& z, int node, int order) const;
  // The lag row of interval i, component c: g = E_c,b − φ E_c,a − γ_a A_a − γ_b A_b, exact for
  // a field linear in time over h (first-order hold), with the weights' first and second
  // derivatives in h.
  struct LagWeights {
    double phi, ga, gb;        // φ = e^(−h/τ), γ_a, γ_b
    double dphi, dga, dgb;     // d/dh
    double ddphi, ddga, ddgb;  // d²/dh²
  };
  LagWeights Lag(double h) const;
  // The planned sway, noise-free (SetRoute takes its phase).
  void TakeSway(const model::Scenario& scenario);

  model::Scenario scenario_;
  CollocationSolver::Options options_;
  model::OverdampedDynamics dynamics_;
  void TakeCell(const model::CellParameters& cell);
  int legs_;
  std::vector<std::vector<double>> leg_fractions_;
  std::vector<double> fraction_;       // per interval, of its leg
  std::vector<double> divisor_;        // per interval: h_i = T_leg / divisor_i
  std::vector<int> uniform_n_;         // per leg: N if uniform, else 0
  std::vector<double> node_position_;  // per node: its place in its leg (shared nodes: 1)
  std::vector<int> leg_of_interval_;   // per interval
  std::vector<int> leg_end_node_;      // per leg
  double rate_limit_ = 0.0;            // V/cm/s; 0 = unlimited
  double turning_radius_ = 0.0;        // [m]
  double sagitta_coefficient_ = 0.0;   // κ = 1 / (8 R_min) [1/mm]
  double turn_rate_scale_ = 0.0;       // ω̂ = max_φ |τ(φ, E_max)| / (D'(1 + βE_max)) [rad/s]
  bool sway_ = false;                  // a planned sway: node times are variables
  double lag_ = 0.0;                   // τ [s]; 0: the cell acts on the schedule's field
  model::SwayPath sway_path_;          // its noise-free spiral φ̄(t)
  std::vector<Row> rows_;
  Eigen::VectorXd lower_, upper_;
  mutable SparseAccumulator jacobian_, hessian_;
};

}  // namespace galvaplan::optimal_control::detail
