// ControllerTally: named counts and a solve-time histogram, added up over cells.
#include <algorithm>
#include <stdexcept>

#include "galvaplan/control/controller.hpp"

namespace galvaplan::control {

void ControllerTally::Add(const std::string& name, long n) {
  for (auto& [key, count] : counts) {
    if (key == name) {
      count += n;
      return;
    }
  }
  counts.emplace_back(name, n);
}

void ControllerTally::AddSolveTimes(const std::vector<long>& histogram, double bin) {
  if (!(bin > 0.0)) {
    throw std::invalid_argument("ControllerTally::AddSolveTimes: the bin width must be positive");
  }
  if (solve_time_bin > 0.0 && bin != solve_time_bin) {
    throw std::invalid_argument(
        "ControllerTally::AddSolveTimes: the bin width differs from the histogram's");
  }
  solve_time_bin = bin;
  if (solve_times.size() < histogram.size()) solve_times.resize(histogram.size(), 0);
  for (std::size_t i = 0; i < histogram.size(); ++i)
    solve_times[i] += histogram[i];
}

void ControllerTally::Merge(const ControllerTally& other) {
  for (const auto& [name, n] : other.counts)
    Add(name, n);
  if (!other.solve_times.empty()) AddSolveTimes(other.solve_times, other.solve_time_bin);
}

long ControllerTally::Count(const std::string& name) const {
  for (const auto& [key, count] : counts) {
    if (key == name) return count;
  }
  return 0;
}

long ControllerTally::Solves() const {
  long total = 0;
  for (const long n : solve_times)
    total += n;
  return total;
}

double ControllerTally::SolveTimeQuantile(double q) const {
  const long total = Solves();
  if (total == 0) return 0.0;
  // The smallest bin whose cumulative count reaches q of the total (at least one solve).
  const double wanted = std::max(1.0, std::clamp(q, 0.0, 1.0) * static_cast<double>(total));
  long cumulative = 0;
  for (std::size_t i = 0; i < solve_times.size(); ++i) {
    cumulative += solve_times[i];
    if (static_cast<double>(cumulative) >= wanted - 1e-9) {
      return (static_cast<double>(i) + 0.5) * solve_time_bin;
    }
  }
  return (static_cast<double>(solve_times.size()) - 0.5) * solve_time_bin;
}

}  // namespace galvaplan::control
