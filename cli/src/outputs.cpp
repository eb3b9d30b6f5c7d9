#include "outputs.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "galvaplan/model/units.hpp"
#include "plotting.hpp"
#include "staged_directory.hpp"

namespace galvaplan::cli {

using namespace galvaplan::model;

template <typename State>
void WriteTrajectoryCsv(std::ostream& out, const SimulationResult<State>& r,
                        const FieldSchedule& schedule) {
  out << "t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm\n";
  char line[200];
  std::size_t hint = 0;
  for (std::size_t i = 0; i < r.times.size(); ++i) {
    const Pose p = PoseOf(r.states[i]);
    const FieldVector e = schedule.FieldAt(r.times[i], &hint);
    std::snprintf(line, sizeof line, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", r.times[i],
                  units::ToMicrometres(p.x), units::ToMicrometres(p.y), units::ToDegrees(p.heading),
                  units::ToVoltsPerCentimetre(e.x()) + 0.0,
                  units::ToVoltsPerCentimetre(e.y()) + 0.0);
    out << line;
  }
}
template void WriteTrajectoryCsv(std::ostream&, const SimulationResult<FullDynamics::State>&,
                                 const FieldSchedule&);
template void WriteTrajectoryCsv(std::ostream&, const SimulationResult<OverdampedDynamics::State>&,
                                 const FieldSchedule&);

nlohmann::json ScenarioGeometryJson(const Scenario& scenario) {
  using nlohmann::json;
  using units::ToMicrometres;
  json geometry;
  geometry["start"] = {{"x_um", ToMicrometres(scenario.start.x)},
                       {"y_um", ToMicrometres(scenario.start.y)},
                       {"heading_deg", units::ToDegrees(scenario.start.heading)}};
  if (scenario.chamber) {
    geometry["chamber"] = {{"x_min_um", ToMicrometres(scenario.chamber->x_min)},
                           {"x_max_um", ToMicrometres(scenario.chamber->x_max)},
                           {"y_min_um", ToMicrometres(scenario.chamber->y_min)},
                           {"y_max_um", ToMicrometres(scenario.chamber->y_max)}};
  }
  geometry["obstacles"] = json::array();
  for (const Obstacle& o : scenario.obstacles) {
    geometry["obstacles"].push_back({{"x_um", ToMicrometres(o.centre.x())},
                                     {"y_um", ToMicrometres(o.centre.y())},
                                     {"radius_um", ToMicrometres(o.radius)}});
  }
  geometry["waypoints"] = json::array();
  for (const Waypoint& w : scenario.waypoints) {
    geometry["waypoints"].push_back({{"x_um", ToMicrometres(w.position.x())},
                                     {"y_um", ToMicrometres(w.position.y())},
                                     {"radius_um", ToMicrometres(w.radius)}});
  }
  return geometry;
}

nlohmann::json SummaryJson(const Scenario& scenario, const FieldSchedule& schedule,
                           const VerificationReport& report, const PlanInfo& info) {
  using nlohmann::json;
  using units::ToMicrometres;
  using units::ToVoltsPerCentimetre;
  json waypoints = json::array();
  for (const WaypointResult& w : report.waypoints) {
    waypoints.push_back({{"index", w.index},
                         {"reached", w.reached},
                         {"time_s", w.reached ? json(w.time) : json(nullptr)},
                         {"miss_um", ToMicrometres(w.miss)},
                         {"closest_um", ToMicrometres(w.closest)}});
  }
  json violations = json::array();
  for (const Violation& v : report.violations)
    violations.push_back(v.message);
  const json geometry = ScenarioGeometryJson(scenario);
  const auto rate = [](double r) {
    return std::isinf(r) ? json("jump") : json(ToVoltsPerCentimetre(r));
  };
  return {{"status", info.status},
          {"method", info.method},
          {"objective", ObjectiveName(scenario.objective)},
          {"duration_s", schedule.Duration()},
          {"solve_time_s", info.solve_time_s},
          {"iterations", info.iterations},
          {"max_field_V_per_cm", ToVoltsPerCentimetre(report.max_field)},
          {"max_rate_V_per_cm_per_s", scenario.field.max_rate
                                          ? json(ToVoltsPerCentimetre(*scenario.field.max_rate))
                                          : json("unlimited")},
          {"peak_rate_V_per_cm_per_s", rate(report.peak_rate)},
          {"waypoints", waypoints},
          {"verification",
           {{"model", "full"},
            {"passed", report.passed},
            {"max_miss_um", ToMicrometres(report.max_miss)},
            {"violations", violations},
            {"monte_carlo_success_fraction",
             report.monte_carlo_success ? json(*report.monte_carlo_success) : json(nullptr)}}},
          {"scenario", geometry}};
}

void WritePlanOutputs(const std::string& dir, const Scenario& scenario,
                      const FieldSchedule& schedule, const VerificationReport& report,
                      const PlanInfo& info, bool plot) {
  StagedDirectory out(dir);
  const std::string schedule_path = out.Stage("schedule.csv");
  const std::string trajectory_path = out.Stage("trajectory.csv");
  const std::string summary_path = out.Stage("summary.json");
  {
    std::ofstream f(schedule_path);
    schedule.WriteCsv(f);
    std::ofstream t(trajectory_path);
    WriteTrajectoryCsv(t, report.trajectory, schedule);
    std::ofstream j(summary_path);
    j << SummaryJson(scenario, schedule, report, info).dump(2) << "\n";
    if (!f || !t || !j) throw std::runtime_error("cannot write the outputs in " + dir);
  }
  if (plot) {
    RunPlotScript("plot_plan.py", {"--summary", summary_path, "--trajectory", trajectory_path,
                                   "--schedule", schedule_path, "--out", out.Stage("plot.png")});
  }
  out.Commit();
}

}  // namespace galvaplan::cli
