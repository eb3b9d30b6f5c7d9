// How much faster does a weaving field drive a cell than a field aligned with it?
// Prints the mean speed along the initial heading for square-wave weaves (jumps; the
// "unlimited" rate) and for ramped weaves at the default 25 V/cm/s limit (docs/model.md).
// Build: part of the project (build/examples/weave_speed). Uses only the public model API.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "galvaplan/model/integrators.hpp"

using namespace galvaplan::model;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

FieldVector At(double angle_deg) {  // 5 V/cm = 500 V/m
  return {500.0 * std::cos(angle_deg * kDeg), 500.0 * std::sin(angle_deg * kDeg)};
}

// Alternates ±amplitude; `sweep` s between the two sides (0: a jump), `hold` s on each side.
FieldSchedule Weave(double amplitude_deg, double sweep, double hold, double duration) {
  std::vector<FieldSchedule::Row> rows;
  double t = 0.0;
  for (int k = 0; t <= duration + sweep + hold; ++k) {
    const FieldVector e = At(k % 2 ? -amplitude_deg : amplitude_deg);
    if (k > 0 && sweep == 0.0 && hold == 0.0) rows.push_back({t, rows.back().field});
    rows.push_back({t, e});
    if (hold > 0.0) rows.push_back({t += hold, e});
    t += sweep;
  }
  return FieldSchedule(rows);
}

void Report(const char* label, const FieldSchedule& schedule, double duration) {
  SimulationOptions so;
  so.duration = duration;
  so.output_interval = 0.01;
  const auto r = ExponentialIntegrator(FullDynamics(CellParameters{}), {1e-3})
                     .Simulate(FullDynamics::AtRest(0, 0, 0), schedule, so);
  double y_min = 1e9, y_max = -1e9;
  for (std::size_t i = r.states.size() / 2; i < r.states.size(); ++i) {
    y_min = std::min(y_min, r.states[i][1]);
    y_max = std::max(y_max, r.states[i][1]);
  }
  const double aligned = 2.0 * CellParameters{}.RegularSpeed();
  const double speed = r.final_state[0] / duration;
  std::printf("%-36s %7.1f um/s along X (%+5.1f %% vs aligned), swing %6.1f um\n", label,
              speed * 1e6, 100.0 * (speed / aligned - 1.0), (y_max - y_min) * 1e6);
}

}  // namespace

int main() {
  std::printf("5 V/cm; aligned field: %.1f um/s\n", 2e6 * CellParameters{}.RegularSpeed());
  for (double f : {50.0, 10.0, 1.0}) {
    char label[64];
    std::snprintf(label, sizeof label, "+-75 deg square wave at %g Hz", f);
    Report(label, Weave(75.0, 0.0, 0.5 / f, 4.0), 4.0);
  }
  const double limit = 25.0;  // V/cm/s
  for (double amplitude : {45.0, 75.0}) {
    for (double hold : {0.0, 0.2}) {
      const double sweep = 2.0 * 5.0 * std::sin(amplitude * kDeg) / limit;
      char label[64];
      std::snprintf(label, sizeof label, "+-%g deg at 25 V/cm/s, hold %.1f s", amplitude, hold);
      Report(label, Weave(amplitude, sweep, hold, 20.0), 20.0);
    }
  }
}
