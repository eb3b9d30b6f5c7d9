#include "galvaplan/calibration/calibration.hpp"

#include <nlopt.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unsupported/Eigen/AutoDiff>

#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/field.hpp"
#include "galvaplan/model/ludloff_forces.hpp"

namespace galvaplan::calibration {
namespace {

constexpr int kParameters = 9;  // every Parameter
constexpr int kMaxPose = 4;     // X0, Y0, φ0 and, with the sway, its phase
constexpr int kMaxDerivatives = kParameters + kMaxPose;
using Derivatives = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDerivatives, 1>;
using Jet = Eigen::AutoDiffScalar<Derivatives>;
constexpr double kPi = std::numbers::pi;
constexpr double kPositionScale = 1e-5;  // positions are optimized in units of 10 µm

double ValueOf(double v) {
  return v;
}
// arctan (Eigen's AutoDiffScalar has none): d atan(v) = dv / (1 + v²).
double Atan(double v) {
  return std::atan(v);
}
Jet Atan(const Jet& v) {
  return Jet(std::atan(v.value()), v.derivatives() / (1.0 + v.value() * v.value()));
}
double ValueOf(const Jet& v) {
  return v.value();
}

// The cell's parameters in the order of Parameter.
using Values = std::array<double, kParameters>;
using Pose = std::array<double, kMaxPose>;

Values ValuesOf(const model::CellParameters& c, const TrackModel& m) {
  return {c.beta,
          c.f0n,
          c.delta,
          2.0 * c.half_length,
          2.0 * c.half_width,
          c.boundary_offset,
          m.response_lag,
          m.sway_angular_velocity,
          m.sway_amplitude};
}
model::CellParameters CellOf(Values v, const model::CellParameters& base) {
  model::CellParameters c = base;
  c.beta = v[0];
  c.f0n = v[1];
  c.delta = v[2];
  c.half_length = 0.5 * v[3];
  c.half_width = 0.5 * v[4];
  c.boundary_offset = v[5];
  return c;
}
bool ValidShape(const Values& v) {
  return v[0] >= 0.0 && v[1] > 0.0 && v[2] > 0.0 && v[5] > 0.0 && v[5] < 0.5 * v[4] &&
         v[4] < v[3] && v[6] >= 0.0 && v[7] >= 0.0 && v[8] >= 0.0;
}

// The model for scalar S (double, or Jet for the sensitivities).
template <typename S>
struct Model {
  model::LudloffForces::Shape<S> shape;
  S inv_drag, inv_rotational_drag, lag;
  bool sway;
  S omega, slope;  // the sway's ω and ω V_Ȳ / V_X̄ (V_X̄ = 1)

  Model(const std::array<S, kParameters>& p, double viscosity, bool with_sway) {
    sway = with_sway;
    omega = p[7];
    slope = p[7] * p[8];
    const S L = 0.5 * p[3], R = 0.5 * p[4];
    shape = model::LudloffForces::MakeShape<S>(L, R, p[5], p[1], p[0], 0.0);
    inv_drag = 1.0 / (6.0 * kPi * viscosity * R);
    inv_rotational_drag = 1.0 / (p[2] * kPi * viscosity * L * L * L);
    lag = p[6];
  }
  Eigen::Matrix<S, 3, 1> Rates(const S& heading, const S& ex, const S& ey) const {
    return model::OverdampedDynamics::RatesWith(shape, inv_drag, inv_rotational_drag, heading, ex,
                                                ey);
  }
};

// Simulates `track` from (x0, y0, h0) with the sway's phase θ; calls visit(i, X, Y, b) at every
// sample, b the body axis (φ plus the sway's φ̄(t) = arctan(−a sin(ω t + θ)) when modelled).
template <typename S, typename Visit>
void Run(const Track& track, const Model<S>& m, const S& x0, const S& y0, const S& h0,
         const S& phase, double max_step, Visit&& visit) {
  using std::exp;
  using std::sin;
  const auto body = [&](const S& heading, double t) {
    if (!m.sway) return heading;
    const S u = m.omega * t + phase;
    const S v = -m.slope * sin(u);
    return S(heading + Atan(v));
  };
  Eigen::Matrix<S, 3, 1> x(x0, y0, h0);
  const bool lagged = ValueOf(m.lag) > 0.0;
  S ecx = S(track.field[0].x()), ecy = S(track.field[0].y());
  for (std::size_t i = 0; i < track.size(); ++i) {
    visit(i, x[0], x[1], body(x[2], track.time[i]));
    if (i + 1 == track.size()) break;
    const double ex = track.field[i].x(), ey = track.field[i].y();
    const double span = track.time[i + 1] - track.time[i];
    const int n = std::max(1, static_cast<int>(std::ceil(span / max_step - 1e-9)));
    const double h = span / n;
    S decay_half = S(1.0), decay = S(1.0);
    if (lagged) {
      decay_half = exp(-0.5 * h / m.lag);
      decay = decay_half * decay_half;
    }
    for (int k = 0; k < n; ++k) {
      S ax = S(ex), ay = S(ey), mx = S(ex), my = S(ey);
      if (lagged) {
        ax = ecx;
        ay = ecy;
        mx = ex + (ecx - ex) * decay_half;
        my = ey + (ecy - ey) * decay_half;
      }
      const double t = track.time[i] + k * h;
      const Eigen::Matrix<S, 3, 1> k1 = m.Rates(body(x[2], t), ax, ay);
      const Eigen::Matrix<S, 3, 1> mid = x + (0.5 * h) * k1;
      const Eigen::Matrix<S, 3, 1> k2 = m.Rates(body(mid[2], t + 0.5 * h), mx, my);
      x += h * k2;
      if (lagged) {
        ecx = ex + (ecx - ex) * decay;
        ecy = ey + (ecy - ey) * decay;
      }
    }
  }
}

// ρ(s) and ρ'(s) of the loss.
std::pair<double, double> Loss(CalibrationOptions::Loss loss, double c, double s) {
  switch (loss) {
    case CalibrationOptions::Loss::kHuber:
      if (s <= c * c) return {s, 1.0};
      return {2.0 * c * std::sqrt(s) - c * c, c / std::sqrt(s)};
    case CalibrationOptions::Loss::kSoftL1: {
      const double r = std::sqrt(1.0 + s / (c * c));
      return {2.0 * c * c * (r - 1.0), 1.0 / r};
    }
    case CalibrationOptions::Loss::kSquared:
      break;
  }
  return {s, 1.0};
}

// One track's share of the cost at `values` and `pose`; with `jets`, its gradient (over the
// fitted parameters, then the pose) and its JᵀJ block.
struct TrackEval {
  double cost = 0.0;         // ½ Σ ρ(s_i)
  double squared = 0.0;      // Σ r² (no loss)
  double position_sq = 0.0;  // Σ of squared position residuals [m²]
  long residuals = 0;
  Eigen::VectorXd gradient;  // nf + pose size
  Eigen::MatrixXd jtj;       // (nf + pose size)²
};

// The pose's size: X0, Y0, φ0, and the sway's phase when the sway is modelled.
int PoseSize(const CalibrationOptions& o) {
  return o.track_model.sway ? 4 : 3;
}

TrackEval EvaluateTrack(const Track& track, const Values& values, const std::vector<int>& fitted,
                        const Pose& pose, const model::CellParameters& base,
                        const CalibrationOptions& o, bool jets) {
  TrackEval out;
  const double sp = o.position_noise, sa = o.angle_noise;
  const bool angles = track.has_angle();
  if (!jets) {
    std::array<double, kParameters> p;
    std::copy(values.begin(), values.end(), p.begin());
    const Model<double> m(p, base.viscosity, o.track_model.sway);
    Run(track, m, pose[0], pose[1], pose[2], pose[3], o.track_model.max_step,
        [&](std::size_t i, double x, double y, double h) {
          const double rx = (x - track.position[i].x()) / sp;
          const double ry = (y - track.position[i].y()) / sp;
          double s = rx * rx + ry * ry;
          out.position_sq += (rx * rx + ry * ry) * sp * sp;
          out.residuals += 2;
          if (angles) {
            const double ra = model::WrapAngle(h - track.body_angle[i]) / sa;
            s += ra * ra;
            ++out.residuals;
          }
          out.squared += s;
          out.cost += 0.5 * Loss(o.loss, o.loss_scale, s).first;
        });
    return out;
  }
  const int nf = static_cast<int>(fitted.size());
  const int ps = PoseSize(o);
  const int n = nf + ps;
  std::array<Jet, kParameters> p;
  for (int j = 0; j < kParameters; ++j)
    p[j] = Jet(values[j], Derivatives::Zero(n));
  for (int a = 0; a < nf; ++a)
    p[fitted[a]].derivatives()[a] = 1.0;
  const Model<Jet> m(p, base.viscosity, o.track_model.sway);
  const Jet x0(pose[0], n, nf), y0(pose[1], n, nf + 1), h0(pose[2], n, nf + 2);
  const Jet phase =
      o.track_model.sway ? Jet(pose[3], n, nf + 3) : Jet(pose[3], Derivatives::Zero(n));
  out.gradient = Eigen::VectorXd::Zero(n);
  out.jtj = Eigen::MatrixXd::Zero(n, n);
  Run(track, m, x0, y0, h0, phase, o.track_model.max_step,
      [&](std::size_t i, const Jet& x, const Jet& y, const Jet& h) {
        const double rx = (x.value() - track.position[i].x()) / sp;
        const double ry = (y.value() - track.position[i].y()) / sp;
        const Derivatives dx = x.derivatives() / sp, dy = y.derivatives() / sp;
        double s = rx * rx + ry * ry;
        out.position_sq += (rx * rx + ry * ry) * sp * sp;
        out.residuals += 2;
        Eigen::VectorXd g = rx * dx + ry * dy;
        out.jtj.noalias() += dx * dx.transpose() + dy * dy.transpose();
        if (angles) {
          const double ra = model::WrapAngle(h.value() - track.body_angle[i]) / sa;
          const Derivatives da = h.derivatives() / sa;
          s += ra * ra;
          g += ra * da;
          out.jtj.noalias() += da * da.transpose();
          ++out.residuals;
        }
        const auto [rho, drho] = Loss(o.loss, o.loss_scale, s);
        out.squared += s;
        out.cost += 0.5 * rho;
        out.gradient += drho * g;
      });
  return out;
}

struct Problem {
  const std::vector<Track>& tracks;
  const model::CellParameters& base;
  const CalibrationOptions& options;
  std::vector<int> fitted;  // indices into Values
  Values fixed;             // the initial values (the unfitted ones stay)
  Eigen::VectorXd scale;    // physical = u · scale
  int threads = 1;
  int evaluations = 0;

  [[nodiscard]] int pose_size() const { return PoseSize(options); }
  [[nodiscard]] int size() const {
    return static_cast<int>(fitted.size() + pose_size() * tracks.size());
  }

  void Unpack(const double* u, Values& values, std::vector<Pose>& poses) const {
    const std::size_t ps = static_cast<std::size_t>(pose_size());
    values = fixed;
    for (std::size_t a = 0; a < fitted.size(); ++a)
      values[fitted[a]] = u[a] * scale[static_cast<Eigen::Index>(a)];
    poses.assign(tracks.size(), Pose{0.0, 0.0, 0.0, 0.0});
    for (std::size_t k = 0; k < tracks.size(); ++k) {
      for (std::size_t c = 0; c < ps; ++c) {
        const std::size_t at = fitted.size() + ps * k + c;
        poses[k][c] = u[at] * scale[static_cast<Eigen::Index>(at)];
      }
    }
  }

  // Evaluates every track (in parallel; summed in track order).
  std::vector<TrackEval> EvaluateAll(const Values& values, const std::vector<Pose>& poses,
                                     bool jets) const {
    std::vector<TrackEval> out(tracks.size());
    auto work = [&](std::size_t first) {
      for (std::size_t k = first; k < tracks.size(); k += static_cast<std::size_t>(threads))
        out[k] = EvaluateTrack(tracks[k], values, fitted, poses[k], base, options, jets);
    };
    if (threads <= 1 || tracks.size() == 1) {
      work(0);
    } else {
      std::vector<std::thread> pool;
      for (int t = 1; t < threads; ++t)
        pool.emplace_back(work, static_cast<std::size_t>(t));
      work(0);
      for (std::thread& t : pool)
        t.join();
    }
    return out;
  }

  double Objective(unsigned n, const double* u, double* grad) {
    ++evaluations;
    Values values;
    std::vector<Pose> poses;
    Unpack(u, values, poses);
    if (!ValidShape(values)) {
      if (grad) std::fill(grad, grad + n, 0.0);
      return 1e30;
    }
    const std::vector<TrackEval> evals = EvaluateAll(values, poses, grad != nullptr);
    double cost = 0.0;
    if (grad) std::fill(grad, grad + n, 0.0);
    const std::size_t nf = fitted.size();
    for (std::size_t k = 0; k < evals.size(); ++k) {
      cost += evals[k].cost;
      if (!grad) continue;
      for (std::size_t a = 0; a < nf; ++a)
        grad[a] +=
            evals[k].gradient[static_cast<Eigen::Index>(a)] * scale[static_cast<Eigen::Index>(a)];
      const std::size_t ps = static_cast<std::size_t>(pose_size());
      for (std::size_t c = 0; c < ps; ++c) {
        const std::size_t at = nf + ps * k + c;
        grad[at] += evals[k].gradient[static_cast<Eigen::Index>(nf + c)] *
                    scale[static_cast<Eigen::Index>(at)];
      }
    }
    if (!std::isfinite(cost)) {
      if (grad) std::fill(grad, grad + n, 0.0);
      return 1e30;
    }
    return cost;
  }
};

// NLopt sees the cost per residual (O(1) at a good fit): SLSQP fails at once on costs of 1e7.
struct Scaled {
  Problem* problem;
  double factor;
};
double NloptObjective(unsigned n, const double* u, double* grad, void* data) {
  const Scaled& s = *static_cast<Scaled*>(data);
  const double cost = s.problem->Objective(n, u, grad);
  if (grad) {
    for (unsigned i = 0; i < n; ++i)
      grad[i] *= s.factor;
  }
  return cost * s.factor;
}

const char* ResultName(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
      return "NLOPT_SUCCESS";
    case NLOPT_STOPVAL_REACHED:
      return "NLOPT_STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED:
      return "NLOPT_FTOL_REACHED";
    case NLOPT_XTOL_REACHED:
      return "NLOPT_XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED:
      return "NLOPT_MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED:
      return "NLOPT_MAXTIME_REACHED";
    case NLOPT_FAILURE:
      return "NLOPT_FAILURE";
    case NLOPT_INVALID_ARGS:
      return "NLOPT_INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY:
      return "NLOPT_OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED:
      return "NLOPT_ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP:
      return "NLOPT_FORCED_STOP";
    default:
      return "NLOPT_UNKNOWN";
  }
}

std::string Number(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

// The physical value in the unit of its name (µm, ms).
double Displayed(int p, double v) {
  if (p == 3 || p == 4 || p == 5) return v * 1e6;
  if (p == 6) return v * 1e3;
  return v;
}

}  // namespace

const char* ParameterName(Parameter p) {
  switch (p) {
    case Parameter::kBeta:
      return "beta_m_per_V";
    case Parameter::kF0n:
      return "f0n_N_per_m";
    case Parameter::kDelta:
      return "delta";
    case Parameter::kLength:
      return "length_um";
    case Parameter::kWidth:
      return "width_um";
    case Parameter::kBoundaryOffset:
      return "boundary_offset_um";
    case Parameter::kResponseLag:
      return "response_lag_ms";
    case Parameter::kSwayFrequency:
      return "sway_omega_rad_per_s";
    case Parameter::kSwayAmplitude:
      return "sway_amplitude";
  }
  return "unknown";
}

std::optional<Parameter> ParameterFromName(const std::string& name) {
  for (int k = 0; k < kParameters; ++k) {
    const auto p = static_cast<Parameter>(k);
    if (name == ParameterName(p)) return p;
  }
  return std::nullopt;
}

const char* AlgorithmName(CalibrationOptions::Algorithm a) {
  switch (a) {
    case CalibrationOptions::Algorithm::kLbfgs:
      return "lbfgs";
    case CalibrationOptions::Algorithm::kSlsqp:
      return "slsqp";
    case CalibrationOptions::Algorithm::kMma:
      return "mma";
    case CalibrationOptions::Algorithm::kBobyqa:
      return "bobyqa";
  }
  return "unknown";
}

std::optional<CalibrationOptions::Algorithm> AlgorithmFromName(const std::string& name) {
  using A = CalibrationOptions::Algorithm;
  for (A a : {A::kLbfgs, A::kSlsqp, A::kMma, A::kBobyqa})
    if (name == AlgorithmName(a)) return a;
  return std::nullopt;
}

std::optional<CalibrationOptions::Loss> LossFromName(const std::string& name) {
  using L = CalibrationOptions::Loss;
  if (name == "squared") return L::kSquared;
  if (name == "huber") return L::kHuber;
  if (name == "soft-l1") return L::kSoftL1;
  return std::nullopt;
}

std::string CalibrationOptions::ValidationError() const {
  if (fit.empty()) return "fit: at least one parameter";
  for (std::size_t i = 0; i < fit.size(); ++i)
    for (std::size_t j = i + 1; j < fit.size(); ++j)
      if (fit[i] == fit[j]) return std::string("fit: ") + ParameterName(fit[i]) + " given twice";
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(loss_scale)) return "loss_scale must be > 0";
  if (!positive(position_noise)) return "position_noise must be > 0";
  if (!positive(angle_noise)) return "angle_noise must be > 0";
  if (!(std::isfinite(track_model.response_lag) && track_model.response_lag >= 0.0 &&
        track_model.response_lag <= 2.0)) {
    return "track_model.response_lag must be in [0, 2] s";
  }
  if (!(positive(track_model.max_step) && track_model.max_step <= 0.1)) {
    return "track_model.max_step must be in (0, 0.1] s";
  }
  if (!(positive(track_model.sway_angular_velocity) &&
        track_model.sway_angular_velocity <= 100.0)) {
    return "track_model.sway_angular_velocity must be in (0, 100] rad/s";
  }
  if (!(positive(track_model.sway_amplitude) && track_model.sway_amplitude <= 100.0)) {
    return "track_model.sway_amplitude must be in (0, 100]";
  }
  for (Parameter p : fit) {
    if ((p == Parameter::kSwayFrequency || p == Parameter::kSwayAmplitude) && !track_model.sway) {
      return std::string("fit: ") + ParameterName(p) +
             " needs the sway modelled (track_model.sway)";
    }
  }
  if (phase_starts < 1 || phase_starts > 360) return "phase_starts must be in [1, 360]";
  if (heading_starts < 1 || heading_starts > 360) return "heading_starts must be in [1, 360]";
  if (max_evaluations < 1 || max_evaluations > 1000000)
    return "max_evaluations must be in [1, 1e6]";
  if (!(positive(relative_tolerance) && relative_tolerance < 1.0)) {
    return "relative_tolerance must be in (0, 1)";
  }
  if (!(std::isfinite(correlation_warning) && correlation_warning > 0.0 &&
        correlation_warning <= 1.0)) {
    return "correlation_warning must be in (0, 1]";
  }
  if (threads < 0 || threads > 1024) return "threads must be in [0, 1024]";
  return {};
}

SimulatedTrack SimulateTrack(const Track& track, const model::CellParameters& cell,
                             const TrackPose& pose, const TrackModel& track_model) {
  track.Validate();
  cell.Validate();
  CalibrationOptions check;
  check.track_model = track_model;
  if (const std::string e = check.ValidationError(); !e.empty()) {
    throw std::invalid_argument("calibration: " + e);
  }
  const Values v = ValuesOf(cell, track_model);
  std::array<double, kParameters> p;
  std::copy(v.begin(), v.end(), p.begin());
  const Model<double> m(p, cell.viscosity, track_model.sway);
  SimulatedTrack out;
  out.position.resize(track.size());
  out.heading.resize(track.size());
  Run(track, m, pose.x0, pose.y0, pose.heading0, pose.sway_phase, track_model.max_step,
      [&](std::size_t i, double x, double y, double h) {
        out.position[i] = {x, y};
        out.heading[i] = h;
      });
  return out;
}

double CalibrationObjective(const std::vector<Track>& tracks, const model::CellParameters& cell,
                            const std::vector<TrackPose>& poses, const CalibrationOptions& options,
                            Eigen::VectorXd* gradient) {
  if (const std::string e = options.ValidationError(); !e.empty()) {
    throw std::invalid_argument("calibration: " + e);
  }
  if (tracks.empty() || poses.size() != tracks.size()) {
    throw std::invalid_argument("calibration: one pose per track");
  }
  cell.Validate();
  for (const Track& t : tracks)
    t.Validate();
  Problem problem{tracks, cell, options, {}, ValuesOf(cell, options.track_model), {}, 1, 0};
  for (Parameter p : options.fit)
    problem.fitted.push_back(static_cast<int>(p));
  const int nf = static_cast<int>(problem.fitted.size());
  const int ps = problem.pose_size();
  const int n = problem.size();
  problem.scale = Eigen::VectorXd::Ones(n);  // u = physical
  std::vector<double> u(n), grad(n);
  for (int a = 0; a < nf; ++a)
    u[a] = problem.fixed[problem.fitted[a]];
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    const double pose[4] = {poses[k].x0, poses[k].y0, poses[k].heading0, poses[k].sway_phase};
    for (int c = 0; c < ps; ++c)
      u[nf + ps * static_cast<int>(k) + c] = pose[c];
  }
  const double cost =
      problem.Objective(static_cast<unsigned>(n), u.data(), gradient ? grad.data() : nullptr);
  if (gradient) *gradient = Eigen::Map<Eigen::VectorXd>(grad.data(), n);
  return cost;
}

CalibrationSummary Calibrate(const std::vector<Track>& tracks, const model::CellParameters& initial,
                             const CalibrationOptions& options) {
  if (const std::string e = options.ValidationError(); !e.empty()) {
    throw std::invalid_argument("calibration: " + e);
  }
  if (tracks.empty()) throw std::invalid_argument("calibration: no tracks");
  initial.Validate();
  for (const Track& t : tracks)
    t.Validate();
  const auto t0 = std::chrono::steady_clock::now();

  CalibrationSummary summary;
  summary.algorithm = AlgorithmName(options.algorithm);
  Problem problem{tracks, initial, options, {}, ValuesOf(initial, options.track_model), {}, 1, 0};
  for (Parameter p : options.fit)
    problem.fitted.push_back(static_cast<int>(p));
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  problem.threads = std::min<int>(static_cast<int>(tracks.size()),
                                  options.threads > 0 ? options.threads : static_cast<int>(hw));
  const int nf = static_cast<int>(problem.fitted.size());
  const int n = problem.size();
  problem.scale = Eigen::VectorXd::Ones(n);
  std::vector<double> lower(n), upper(n), u(n);
  for (int a = 0; a < nf; ++a) {
    const int p = problem.fitted[a];
    double s = problem.fixed[p];
    if (p == 0 && !(s > 0.0)) s = 1e-3;  // β = 0 initially: scale 1 mm/V
    if (p == 6 && !(s > 0.0)) s = 0.01;  // no lag initially: scale 10 ms
    problem.scale[a] = s;
    u[a] = problem.fixed[p] / s;
    lower[a] = p == 0 ? 0.0 : (p == 6 ? 0.0 : 0.2);
    upper[a] = p == 6 ? 2.0 / s : 5.0;
  }
  // Initial poses: the first sample's centre; the heading measured, else a multistart around
  // the direction of the first 20 µm; with the sway, a multistart over its phase (the measured
  // body angle then gives the mean axis for each phase tried).
  const Values start_values = problem.fixed;
  const int ps = problem.pose_size();
  const bool sway = options.track_model.sway;
  const double slope = start_values[7] * start_values[8];
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    const Track& t = tracks[k];
    double guess = 0.0;
    int heading_starts = 1;
    if (t.has_angle()) {
      guess = t.body_angle[0];
    } else {
      std::size_t j = 1;
      while (j + 1 < t.size() && (t.position[j] - t.position[0]).norm() < 20e-6)
        ++j;
      const Eigen::Vector2d d = t.position[j] - t.position[0];
      guess = std::atan2(d.y(), d.x());
      heading_starts = options.heading_starts;
    }
    const int phase_starts = sway ? options.phase_starts : 1;
    Pose best_pose{t.position[0].x(), t.position[0].y(), guess, 0.0};
    double best = 1e300;
    for (int hs = 0; hs < heading_starts; ++hs) {
      for (int qs = 0; qs < phase_starts; ++qs) {
        const double phase = sway ? 2.0 * kPi * qs / phase_starts : 0.0;
        double body = guess + 2.0 * kPi * hs / heading_starts;
        // The measured (or guessed) angle is the body axis b0 = φ0 + φ̄(t0).
        const double mean_axis =
            sway ? body - std::atan(-slope * std::sin(start_values[7] * t.time[0] + phase)) : body;
        const Pose pose{t.position[0].x(), t.position[0].y(), mean_axis, phase};
        const double c =
            EvaluateTrack(t, start_values, problem.fitted, pose, initial, options, false).cost;
        if (c < best) best = c, best_pose = pose;
      }
    }
    const double scales[4] = {kPositionScale, kPositionScale, 1.0, 1.0};
    for (int c = 0; c < ps; ++c) {
      const int at = nf + ps * static_cast<int>(k) + c;
      problem.scale[at] = scales[c];
      u[at] = best_pose[static_cast<std::size_t>(c)] / scales[c];
      const double reach = c < 2 ? 1e-3 / kPositionScale : 2.0 * kPi;  // 1 mm, a full turn
      lower[at] = u[at] - reach;
      upper[at] = u[at] + reach;
    }
  }
  summary.initial_cost = problem.Objective(static_cast<unsigned>(n), u.data(), nullptr);
  problem.evaluations = 0;

  nlopt_algorithm algorithm = NLOPT_LD_LBFGS;
  switch (options.algorithm) {
    case CalibrationOptions::Algorithm::kSlsqp:
      algorithm = NLOPT_LD_SLSQP;
      break;
    case CalibrationOptions::Algorithm::kMma:
      algorithm = NLOPT_LD_MMA;
      break;
    case CalibrationOptions::Algorithm::kBobyqa:
      algorithm = NLOPT_LN_BOBYQA;
      break;
    case CalibrationOptions::Algorithm::kLbfgs:
      break;
  }
  nlopt_opt opt = nlopt_create(algorithm, static_cast<unsigned>(n));
  if (opt == nullptr) throw std::runtime_error("calibration: nlopt_create failed");
  long residual_count = 0;
  for (const Track& t : tracks)
    residual_count += static_cast<long>(t.size()) * (t.has_angle() ? 3 : 2);
  Scaled scaled{&problem, 1.0 / static_cast<double>(residual_count)};
  nlopt_set_min_objective(opt, NloptObjective, &scaled);
  nlopt_set_lower_bounds(opt, lower.data());
  nlopt_set_upper_bounds(opt, upper.data());
  nlopt_set_ftol_rel(opt, options.relative_tolerance);
  nlopt_set_xtol_rel(opt, options.relative_tolerance);
  nlopt_set_maxeval(opt, options.max_evaluations);
  if (options.algorithm == CalibrationOptions::Algorithm::kBobyqa) {
    std::vector<double> step(n, 0.05);
    nlopt_set_initial_step(opt, step.data());
  }
  double cost = 0.0;
  const nlopt_result result = nlopt_optimize(opt, u.data(), &cost);
  nlopt_destroy(opt);
  summary.status = ResultName(result);
  summary.evaluations = problem.evaluations;
  if (result < 0 && result != NLOPT_ROUNDOFF_LIMITED) {
    summary.termination = CalibrationSummary::Termination::kFailure;
    summary.message = std::string("NLopt failed: ") + summary.status;
  } else if (result == NLOPT_MAXEVAL_REACHED || result == NLOPT_MAXTIME_REACHED ||
             result == NLOPT_ROUNDOFF_LIMITED) {
    summary.termination = CalibrationSummary::Termination::kNotConverged;
    summary.message = std::string("stopped before converging: ") + summary.status;
  } else {
    summary.termination = CalibrationSummary::Termination::kConverged;
    summary.message = std::string("converged: ") + summary.status;
  }

  // The fit, its residuals and its covariance.
  Values values;
  std::vector<Pose> poses;
  problem.Unpack(u.data(), values, poses);
  summary.final_cost = problem.Objective(static_cast<unsigned>(n), u.data(), nullptr);
  const std::vector<TrackEval> evals = problem.EvaluateAll(values, poses, true);
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(n, n);
  double squared = 0.0;
  long residuals = 0;
  for (std::size_t k = 0; k < evals.size(); ++k) {
    const TrackEval& e = evals[k];
    squared += e.squared;
    residuals += e.residuals;
    std::vector<int> map(nf + ps);
    for (int a = 0; a < nf; ++a)
      map[a] = a;
    for (int c = 0; c < ps; ++c)
      map[nf + c] = nf + ps * static_cast<int>(k) + c;
    for (int a = 0; a < nf + ps; ++a)
      for (int b = 0; b < nf + ps; ++b)
        jtj(map[a], map[b]) += e.jtj(a, b);
    CalibrationSummary::TrackResult tr;
    tr.name = tracks[k].name;
    tr.pose.x0 = poses[k][0];
    tr.pose.y0 = poses[k][1];
    tr.pose.heading0 = model::WrapAngle(poses[k][2]);
    tr.pose.sway_phase = model::WrapAngle(poses[k][3]);
    tr.samples = tracks[k].size();
    tr.rms_position_residual = std::sqrt(e.position_sq / (2.0 * static_cast<double>(tr.samples)));
    summary.tracks.push_back(tr);
  }
  const long dof = residuals - n;
  const double s2 = dof > 0 ? squared / static_cast<double>(dof) : 1.0;
  // Inverted in the optimizer's scaled coordinates (θ = D u): JᵀJ in SI spans ~1e16 between
  // f0n and a position, which no pivoting recovers; D (JᵀJ) D is O(1)-scaled.
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Constant(n, n, std::nan(""));
  const Eigen::VectorXd d = problem.scale;
  const Eigen::MatrixXd scaled_jtj = d.asDiagonal() * jtj * d.asDiagonal();
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(scaled_jtj);
  const bool singular = !lu.isInvertible() || lu.rcond() < 1e-12;
  if (!singular) covariance = s2 * (d.asDiagonal() * lu.inverse() * d.asDiagonal());
  summary.correlation = Eigen::MatrixXd::Identity(nf, nf);
  for (int a = 0; a < nf; ++a) {
    const int p = problem.fitted[a];
    CalibrationSummary::Fitted f;
    f.name = ParameterName(static_cast<Parameter>(p));
    f.value = values[p];
    f.initial = problem.fixed[p];
    f.std_error = singular ? std::nan("") : std::sqrt(std::max(0.0, covariance(a, a)));
    summary.parameters.push_back(f);
    for (int b = 0; b < nf; ++b) {
      if (a != b) {
        summary.correlation(a, b) =
            singular ? std::nan("")
                     : covariance(a, b) / std::sqrt(covariance(a, a) * covariance(b, b));
      }
    }
  }
  summary.cell = CellOf(values, initial);
  summary.track_model = options.track_model;
  summary.track_model.response_lag = values[6];
  summary.track_model.sway_angular_velocity = values[7];
  summary.track_model.sway_amplitude = values[8];

  // Warnings: what the data cannot separate.
  auto fitted = [&](Parameter p) {
    return std::find(options.fit.begin(), options.fit.end(), p) != options.fit.end();
  };
  if (fitted(Parameter::kBeta) && fitted(Parameter::kF0n)) {
    std::vector<double> magnitudes;
    for (const Track& t : tracks) {
      for (const model::FieldVector& e : t.field) {
        const double m = e.norm();
        bool seen = false;
        for (double q : magnitudes)
          seen = seen || std::abs(m - q) <= 0.01 * std::max(q, 1.0);
        if (!seen) magnitudes.push_back(m);
      }
    }
    if (magnitudes.size() < 2) {
      summary.warnings.push_back(
          "beta_m_per_V and f0n_N_per_m cannot be separated: every track has one field magnitude "
          "(" +
          Number(magnitudes.empty() ? 0.0 : magnitudes[0] / 100.0) +
          " V/cm), where they enter only as f0n (1 + beta |E|); add a zero-field segment (it fixes "
          "f0n through v0 = 2 f0n l / D) or a second magnitude");
    }
  }
  if (singular) {
    summary.warnings.push_back(
        "the Gauss-Newton matrix is singular: some fitted parameters cannot be determined from "
        "these tracks (standard errors are NaN)");
  } else {
    for (int a = 0; a < nf; ++a) {
      for (int b = a + 1; b < nf; ++b) {
        const double r = summary.correlation(a, b);
        if (std::abs(r) > options.correlation_warning) {
          summary.warnings.push_back(
              summary.parameters[a].name + " and " + summary.parameters[b].name +
              " are not separated by the data (correlation " + Number(r) + ")");
        }
      }
    }
  }
  summary.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

std::string CalibrationSummary::BriefReport() const {
  std::ostringstream os;
  os << "calibration (" << algorithm << "): " << message << ", " << evaluations
     << " evaluations, cost " << Number(initial_cost) << " -> " << Number(final_cost) << ", "
     << Number(solve_time) << " s";
  return os.str();
}

std::string CalibrationSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n";
  for (const Fitted& f : parameters) {
    const auto p = ParameterFromName(f.name);
    const int i = p ? static_cast<int>(*p) : 0;
    os << "  " << f.name << " = " << Number(Displayed(i, f.value)) << " +- "
       << Number(Displayed(i, f.std_error)) << " (initial " << Number(Displayed(i, f.initial))
       << ")\n";
  }
  for (const TrackResult& t : tracks) {
    os << "  track " << t.name << ": " << t.samples << " samples, RMS residual "
       << Number(t.rms_position_residual * 1e6) << " um\n";
  }
  for (const std::string& w : warnings)
    os << "  warning: " << w << "\n";
  return os.str();
}

}  // namespace galvaplan::calibration
