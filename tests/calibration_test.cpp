// Track files and the calibration of the cell's parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "galvaplan/calibration/calibration.hpp"
#include "galvaplan/calibration/track.hpp"
#include "galvaplan/model/field.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/integrators.hpp"

namespace galvaplan::calibration {
namespace {

constexpr double kPi = std::numbers::pi;

// The cell the tracks come from: Table 1 with β +20 %, f0n −10 %, δ +10 %.
model::CellParameters Truth() {
  model::CellParameters c;
  c.beta *= 1.2;
  c.f0n *= 0.9;
  c.delta *= 1.1;
  return c;
}

// A Fig. 12-like track: `still` s without field, then a step to |E| = magnitude along −X, from
// heading `deg`, sampled every `dt`, simulated on the full model (ETDRK4, an independent
// integrator from the fit's midpoint rule on the overdamped model), with Gaussian noise.
Track MakeTrack(const model::CellParameters& cell, double deg, double magnitude, double still,
                double duration, double dt, std::mt19937_64& rng, double sp = 2e-6,
                double sa = 2.0 * kPi / 180) {
  const model::FieldVector e(-magnitude, 0.0);
  model::FieldSchedule schedule(
      still > 0.0 ? std::vector<model::FieldSchedule::Row>{{0.0, {0, 0}},
                                                           {still, {0, 0}},
                                                           {still, e},
                                                           {duration, e}}
                  : std::vector<model::FieldSchedule::Row>{{0.0, e}, {duration, e}});
  const model::ExponentialIntegrator sim{model::FullDynamics(cell)};
  model::SimulationOptions so;
  so.duration = duration;
  so.output_interval = dt;
  const auto run = sim.Simulate(model::FullDynamics::AtRest(0, 0, deg * kPi / 180), schedule, so);
  std::normal_distribution<double> g;
  Track t;
  t.name = "deg" + std::to_string(deg);
  for (std::size_t i = 0; i < run.times.size(); ++i) {
    t.time.push_back(run.times[i]);
    t.position.emplace_back(run.states[i][0] + sp * g(rng), run.states[i][1] + sp * g(rng));
    t.body_angle.push_back(run.states[i][model::FullDynamics::kHeading] + sa * g(rng));
    t.field.push_back(schedule.FieldAt(run.times[i]));
  }
  return t;
}

TEST(TrackFile, RoundTripsAndRejectsBadRowsNamingTheLine) {
  std::mt19937_64 rng(1);
  Track t = MakeTrack(Truth(), 30.0, 410.0, 0.1, 0.3, 0.01, rng);
  const Track back = ParseTrackCsv(TrackToCsv(t), "t.csv");
  ASSERT_EQ(back.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(back.position[i].x(), t.position[i].x(), 1e-15);  // 15 digits of µm
    EXPECT_NEAR(back.body_angle[i], t.body_angle[i], 1e-13);
    EXPECT_NEAR(back.field[i].x(), t.field[i].x(), 1e-10);
  }
  struct Bad {
    std::string text, expected;
  };
  const std::string h = "t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm\n";
  for (const Bad& b : std::vector<Bad>{
           {h + "0,0,0,0,1,0\n", "at least two rows"},
           {h + "0,0,0,0,1,0\n0.1,1,0,0,1,0\n0.05,2,0,0,1,0\n", "bad.csv:4: t_s must increase"},
           {h + "0,0,0,0,1,0\n0.1,nan,0,0,1,0\n", "bad.csv:3: column X_um"},
           {"t_s,X_um,Y_um,phi_deg\n0,0,0,0\n", "bad.csv:1: expected the header"},
           {h + "0,0,0,0,1\n", "bad.csv:2: expected 6 columns"},
           {"", "empty file"}}) {
    try {
      (void)ParseTrackCsv(b.text, "bad.csv");
      ADD_FAILURE() << "accepted: " << b.text;
    } catch (const TrackError& e) {
      EXPECT_NE(std::string(e.what()).find(b.expected), std::string::npos) << e.what();
    }
  }
}

// The gradient of the objective against Richardson-extrapolated central differences, over every
// fittable parameter (a lag included, so its sensitivity is exercised) and the poses.
TEST(CalibrationObjective, TheGradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(2);
  std::vector<Track> tracks = {MakeTrack(Truth(), 40.0, 410.0, 0.05, 0.4, 1e-3, rng),
                               MakeTrack(Truth(), 20.0, 200.0, 0.0, 0.4, 1e-3, rng)};
  tracks[1].body_angle.clear();  // one track without angles
  CalibrationOptions o;
  o.fit = {Parameter::kBeta,       Parameter::kF0n,   Parameter::kDelta,
           Parameter::kLength,     Parameter::kWidth, Parameter::kBoundaryOffset,
           Parameter::kResponseLag};
  o.loss = CalibrationOptions::Loss::kHuber;  // the loss's derivative too
  model::CellParameters cell;
  const double lag = 0.05;
  o.track_model.response_lag = lag;
  std::vector<TrackPose> poses = {{1e-6, -2e-6, 0.7, 0.0}, {0.0, 1e-6, 0.3, 0.0}};
  Eigen::VectorXd g;
  const double f0 = CalibrationObjective(tracks, cell, poses, o, &g);
  ASSERT_TRUE(std::isfinite(f0));
  ASSERT_EQ(g.size(), 7 + 6);
  // Steps relative to each variable's scale; the cost is smooth there (no kink crossed: the
  // Richardson error (h/ℓ)⁴ is far below the 1e-5 bound; the midpoint rule's substeps are fixed).
  const double scales[13] = {cell.beta,
                             cell.f0n,
                             cell.delta,
                             2 * cell.half_length,
                             2 * cell.half_width,
                             cell.boundary_offset,
                             lag,
                             1e-5,
                             1e-5,
                             1.0,
                             1e-5,
                             1e-5,
                             1.0};
  auto cost_at = [&](int i, double step) {
    model::CellParameters c = cell;
    CalibrationOptions oo = o;
    auto p = poses;
    switch (i) {
      case 0:
        c.beta += step;
        break;
      case 1:
        c.f0n += step;
        break;
      case 2:
        c.delta += step;
        break;
      case 3:
        c.half_length += 0.5 * step;
        break;
      case 4:
        c.half_width += 0.5 * step;
        break;
      case 5:
        c.boundary_offset += step;
        break;
      case 6:
        oo.track_model.response_lag += step;
        break;
      default: {
        TrackPose& q = p[(i - 7) / 3];
        double* fields[3] = {&q.x0, &q.y0, &q.heading0};
        *fields[(i - 7) % 3] += step;
        break;
      }
    }
    return CalibrationObjective(tracks, c, p, oo, nullptr);
  };
  for (int i = 0; i < 13; ++i) {
    const double h = 1e-4 * scales[i];
    const double d1 = (cost_at(i, h) - cost_at(i, -h)) / (2 * h);
    const double d2 = (cost_at(i, 0.5 * h) - cost_at(i, -0.5 * h)) / h;
    const double fd = (4 * d2 - d1) / 3;
    EXPECT_NEAR(g[i], fd, 1e-5 * (std::abs(fd) + std::abs(f0) / scales[i] * 1e-3))
        << "variable " << i;
  }
}

// The fit recovers β, f0n, δ from two field magnitudes with a zero-field segment, within 3 SE on
// each of 8 seeds (and within 1 %).
TEST(Calibrate, RecoversTheParametersWithinTheirStandardErrors) {
  const model::CellParameters truth = Truth();
  int within = 0;
  for (int seed = 1; seed <= 8; ++seed) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
    std::vector<Track> tracks;
    const double angles[4] = {58.9, 20.9, 36.2, 29.3};
    for (int k = 0; k < 4; ++k)
      tracks.push_back(MakeTrack(truth, angles[k], k < 2 ? 410.0 : 200.0, 0.3, 1.5, 2e-3, rng));
    const CalibrationSummary s = Calibrate(tracks, model::CellParameters{}, CalibrationOptions{});
    ASSERT_TRUE(s.IsConverged()) << s.FullReport();
    EXPECT_TRUE(s.warnings.empty()) << s.FullReport();
    const double values[3] = {truth.beta, truth.f0n, truth.delta};
    bool ok = true;
    for (int a = 0; a < 3; ++a) {
      const double err = s.parameters[a].value - values[a];
      EXPECT_LT(std::abs(err), 0.01 * values[a]) << s.parameters[a].name << " seed " << seed;
      ok = ok && std::abs(err) <= 3.0 * s.parameters[a].std_error;
    }
    within += ok ? 1 : 0;
  }
  // P(all three within 3 SE) ≈ 0.99 per seed for honest errors; ≥ 7 of 8.
  EXPECT_GE(within, 7);
}

// Over 60 noisy replicates of one small experiment the truth lies within ±2 SE in about 95 % of
// them. The tracks are simulated on the fit's own model at 10× finer steps, so the test is about
// the statistics, not the model's error. Binomial(60, 0.95): 51 or more in ~99.6 % of runs; an
// SE off by a factor 1.5 gives ~82 % (about 49).
TEST(Calibrate, TheStandardErrorsAreHonest) {
  model::CellParameters truth = Truth();
  int covered_f0n = 0, covered_delta = 0;
  constexpr int kReplicates = 60;
  CalibrationOptions o;
  o.fit = {Parameter::kF0n, Parameter::kDelta};
  for (int r = 0; r < kReplicates; ++r) {
    std::mt19937_64 rng(100 + static_cast<std::uint64_t>(r));
    std::normal_distribution<double> g;
    std::vector<Track> tracks;
    for (double deg : {40.0, 25.0}) {
      Track t;
      t.name = "r";
      for (int i = 0; i <= 150; ++i) {
        t.time.push_back(0.01 * i);
        t.field.emplace_back(i < 20 ? 0.0 : -410.0, 0.0);
        t.position.emplace_back(0.0, 0.0);
      }
      TrackModel fine;
      fine.max_step = 1e-4;
      const SimulatedTrack s = SimulateTrack(t, truth, {0.0, 0.0, deg * kPi / 180, 0.0}, fine);
      for (std::size_t i = 0; i < t.size(); ++i) {
        t.position[i] = s.position[i] + 2e-6 * Eigen::Vector2d(g(rng), g(rng));
        t.body_angle.push_back(s.heading[i] + 2.0 * kPi / 180 * g(rng));
      }
      tracks.push_back(t);
    }
    model::CellParameters initial = truth;  // β known; f0n and δ start at Table 1's
    initial.f0n = model::CellParameters{}.f0n;
    initial.delta = model::CellParameters{}.delta;
    const CalibrationSummary s = Calibrate(tracks, initial, o);
    ASSERT_TRUE(s.IsConverged()) << s.FullReport();
    covered_f0n += std::abs(s.parameters[0].value - truth.f0n) <= 2 * s.parameters[0].std_error;
    covered_delta += std::abs(s.parameters[1].value - truth.delta) <= 2 * s.parameters[1].std_error;
  }
  EXPECT_GE(covered_f0n, 51);
  EXPECT_GE(covered_delta, 51);
  EXPECT_LE(covered_f0n, 60);
}

TEST(Calibrate, WarnsWhenOneFieldMagnitudeCannotSeparateBetaFromF0n) {
  std::mt19937_64 rng(5);
  std::vector<Track> tracks = {MakeTrack(Truth(), 40.0, 410.0, 0.0, 1.0, 2e-3, rng),
                               MakeTrack(Truth(), 25.0, 410.0, 0.0, 1.0, 2e-3, rng)};
  const CalibrationSummary s = Calibrate(tracks, model::CellParameters{}, CalibrationOptions{});
  bool warned = false;
  for (const std::string& w : s.warnings)
    warned = warned || w.find("beta_m_per_V and f0n_N_per_m") != std::string::npos;
  EXPECT_TRUE(warned) << s.FullReport();
}

// Tracker glitches (every 50th sample 300 µm off): the Huber loss keeps the fit within 1 %; the
// squared loss is pulled off by more.
TEST(Calibrate, TheRobustLossResistsGlitches) {
  const model::CellParameters truth = Truth();
  std::mt19937_64 rng(7);
  std::vector<Track> tracks;
  for (double deg : {50.0, 25.0})
    tracks.push_back(MakeTrack(truth, deg, deg > 30 ? 410.0 : 200.0, 0.3, 1.5, 2e-3, rng));
  for (Track& t : tracks)
    for (std::size_t i = 25; i < t.size(); i += 50)
      t.position[i].x() += 300e-6;
  CalibrationOptions huber;
  huber.loss = CalibrationOptions::Loss::kHuber;
  const CalibrationSummary robust = Calibrate(tracks, model::CellParameters{}, huber);
  const CalibrationSummary plain = Calibrate(tracks, model::CellParameters{}, CalibrationOptions{});
  const double rerr = std::abs(robust.cell.f0n / truth.f0n - 1.0);
  const double perr = std::abs(plain.cell.f0n / truth.f0n - 1.0);
  EXPECT_LT(rerr, 0.01) << robust.FullReport();
  EXPECT_GT(perr, rerr) << plain.FullReport();
}

// Without measured angles the initial headings come from the multistart.
TEST(Calibrate, FitsTracksWithoutAngles) {
  const model::CellParameters truth = Truth();
  std::mt19937_64 rng(9);
  std::vector<Track> tracks;
  const double angles[4] = {58.9, 20.9, 36.2, 29.3};
  for (int k = 0; k < 4; ++k) {
    tracks.push_back(MakeTrack(truth, angles[k], k < 2 ? 410.0 : 200.0, 0.3, 1.5, 2e-3, rng));
    tracks.back().body_angle.clear();
  }
  const CalibrationSummary s = Calibrate(tracks, model::CellParameters{}, CalibrationOptions{});
  ASSERT_TRUE(s.IsConverged()) << s.FullReport();
  EXPECT_NEAR(s.cell.f0n / truth.f0n, 1.0, 0.01);
  EXPECT_NEAR(s.cell.delta / truth.delta, 1.0, 0.01);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_NEAR(s.tracks[k].pose.heading0, angles[k] * kPi / 180, 3.0 * kPi / 180);
}

// Swaying tracks (Sec. 3.5): the sway's ω and amplitude, each track's phase and the cell's f0n
// and δ. The gradient first, then the recovery.
TEST(Calibrate, FitsTheSwayWithAPhasePerTrack) {
  model::CellParameters truth = Truth();
  TrackModel sway;
  sway.sway = true;
  sway.sway_angular_velocity = 2.2;
  sway.sway_amplitude = 0.9;
  TrackModel fine = sway;
  fine.max_step = 1e-4;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  std::vector<Track> tracks;
  const double phases[3] = {0.4, 2.5, -1.9};
  for (int k = 0; k < 3; ++k) {
    Track t;
    t.name = "sway" + std::to_string(k);
    for (int i = 0; i <= 600; ++i) {
      t.time.push_back(0.005 * i);
      t.field.emplace_back(i < 60 ? 0.0 : (k == 1 ? -200.0 : -410.0), 0.0);
      t.position.emplace_back(0.0, 0.0);
    }
    const SimulatedTrack sim = SimulateTrack(t, truth, {0.0, 0.0, 0.5 + 0.2 * k, phases[k]}, fine);
    for (std::size_t i = 0; i < t.size(); ++i) {
      t.position[i] = sim.position[i] + 2e-6 * Eigen::Vector2d(g(rng), g(rng));
      t.body_angle.push_back(sim.heading[i] + 2.0 * kPi / 180 * g(rng));
    }
    tracks.push_back(t);
  }
  CalibrationOptions o;
  o.fit = {Parameter::kF0n, Parameter::kDelta, Parameter::kSwayFrequency,
           Parameter::kSwayAmplitude};
  o.track_model.sway = true;  // the paper's ω = 2, V_Ȳ = 1 to start from
  // The gradient against Richardson differences (f0n, δ, ω, amplitude, then a pose with phase).
  {
    model::CellParameters cell = truth;
    std::vector<TrackPose> poses = {
        {1e-6, 0.0, 0.45, 0.5}, {0.0, 0.0, 0.7, 2.4}, {0.0, -1e-6, 0.9, -1.8}};
    Eigen::VectorXd grad;
    const double f0 = CalibrationObjective(tracks, cell, poses, o, &grad);
    auto at = [&](int i, double step) {
      model::CellParameters c = cell;
      CalibrationOptions oo = o;
      auto p = poses;
      if (i == 0) c.f0n += step;
      if (i == 1) c.delta += step;
      if (i == 2) oo.track_model.sway_angular_velocity += step;
      if (i == 3) oo.track_model.sway_amplitude += step;
      if (i == 4) p[0].heading0 += step;
      if (i == 5) p[0].sway_phase += step;
      return CalibrationObjective(tracks, c, p, oo, nullptr);
    };
    const double scales[6] = {cell.f0n, cell.delta, 2.0, 1.0, 1.0, 1.0};
    const int index[6] = {0, 1, 2, 3, 4 + 2, 4 + 3};  // the first track's heading and phase
    for (int i = 0; i < 6; ++i) {
      const double h = 1e-4 * scales[i];
      const double d1 = (at(i, h) - at(i, -h)) / (2 * h);
      const double d2 = (at(i, 0.5 * h) - at(i, -0.5 * h)) / h;
      const double fd = (4 * d2 - d1) / 3;
      EXPECT_NEAR(grad[index[i]], fd, 1e-5 * (std::abs(fd) + std::abs(f0) / scales[i] * 1e-3))
          << "variable " << i;
    }
  }
  model::CellParameters initial = truth;  // β known; f0n and δ start at Table 1's
  initial.f0n = model::CellParameters{}.f0n;
  initial.delta = model::CellParameters{}.delta;
  const CalibrationSummary s = Calibrate(tracks, initial, o);
  ASSERT_TRUE(s.IsConverged()) << s.FullReport();
  EXPECT_NEAR(s.cell.f0n / truth.f0n, 1.0, 0.02) << s.FullReport();
  EXPECT_NEAR(s.cell.delta / truth.delta, 1.0, 0.02) << s.FullReport();
  EXPECT_NEAR(s.track_model.sway_angular_velocity, 2.2, 0.02 * 2.2) << s.FullReport();
  EXPECT_NEAR(s.track_model.sway_amplitude, 0.9, 0.02 * 0.9) << s.FullReport();
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(model::WrapAngle(s.tracks[k].pose.sway_phase - phases[k]), 0.0, 0.05) << k;
}

TEST(CalibrationOptions, NameTheBadOption) {
  CalibrationOptions o;
  o.fit = {Parameter::kBeta, Parameter::kBeta};
  EXPECT_NE(o.ValidationError().find("beta_m_per_V given twice"), std::string::npos);
  o = CalibrationOptions{};
  o.position_noise = -1;
  EXPECT_NE(o.ValidationError().find("position_noise"), std::string::npos);
  o = CalibrationOptions{};
  o.fit = {Parameter::kSwayAmplitude};
  EXPECT_NE(o.ValidationError().find("needs the sway"), std::string::npos);
  EXPECT_THROW((void)Calibrate({}, model::CellParameters{}, CalibrationOptions{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace galvaplan::calibration
