// The output files shared by `plan` and `verify --report` (docs/architecture.md, the command line):
// schedule.csv, trajectory.csv (the full-model simulation), summary.json and plot.png, written
// together.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/verification.hpp"

namespace galvaplan::cli {

/// What produced the schedule.
struct PlanInfo {
  std::string method;  ///< "collocation", "ompl", "ompl+collocation", "given"
  std::string status;  ///< "success", "failed", ...
  double solve_time_s = 0.0;
  int iterations = 0;
};

/// Trajectory CSV: t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm.
template <typename State>
void WriteTrajectoryCsv(std::ostream& out, const model::SimulationResult<State>& r,
                        const model::FieldSchedule& schedule);

/// The scenario's start, chamber, obstacles and waypoints in file units (for plots).
nlohmann::json ScenarioGeometryJson(const model::Scenario& scenario);

/// summary.json (docs/architecture.md, the command line, plus the field-rate keys and the
/// scenario's geometry for plots).
nlohmann::json SummaryJson(const model::Scenario& scenario, const model::FieldSchedule& schedule,
                           const model::VerificationReport& report, const PlanInfo& info);

/// Writes the four files into `dir` atomically (all or none; without `plot`, the three CSV
/// and JSON files: the plot's Python process is most of a plan's wall time). Throws UsageError
/// for a bad directory, std::runtime_error if writing or plotting fails.
void WritePlanOutputs(const std::string& dir, const model::Scenario& scenario,
                      const model::FieldSchedule& schedule, const model::VerificationReport& report,
                      const PlanInfo& info, bool plot = true);

}  // namespace galvaplan::cli
