// A field schedule: the applied field E(t) as a function of time (docs/architecture.md, file
// formats).
//
// Rows (t_k, E_k), times non-decreasing from t_0 = 0. Between rows of different times the field
// is linear in t; two rows with the same time are a jump (the second value holds from t on, so
// E is right-continuous). Before the first row the first value holds; after the last the last.
// At most two rows share a time. Everything is SI inside (s, V/m); the CSV file is in s and
// V/cm with header `t_s,Ex_V_per_cm,Ey_V_per_cm`.
#pragma once

#include <cstddef>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "galvaplan/model/dynamics.hpp"

namespace galvaplan::model {

/// Malformed schedule data. what() names the source and line, e.g. "s.csv:4: time 0.5 s is
/// before the previous row's 0.7 s; times must be non-decreasing".
class ScheduleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FieldSchedule {
 public:
  struct Row {
    double time = 0.0;        ///< t [s]
    FieldVector field{0, 0};  ///< E [V/m]
  };

  /// Largest accepted |E| component: 1e4 V/cm (cells die above 6 V/cm; anything near this
  /// bound is a unit mistake).
  static constexpr double kMaxFieldComponent = 1.0e6;  // V/m
  /// Largest accepted time: 1e5 s (28 hours).
  static constexpr double kMaxTime = 1.0e5;

  /// The empty schedule (zero field for all t).
  FieldSchedule() = default;
  /// Throws ScheduleError (source "rows") when the rows break the rules above.
  explicit FieldSchedule(std::vector<Row> rows);
  /// A constant field from t = 0.
  static FieldSchedule Constant(const FieldVector& field);

  /// E(t) [V/m]. `hint` (optional) speeds up monotone access: pass the same variable on every
  /// call; it holds the index of the last row at or before t.
  [[nodiscard]] FieldVector FieldAt(double t, std::size_t* hint = nullptr) const;
  /// lim_{s→t⁻} E(s): equals FieldAt except at a jump, where it is the value before the jump.
  /// Integrators evaluate the end of a step that lands on a row time this way.
  [[nodiscard]] FieldVector LeftLimitAt(double t, std::size_t* hint = nullptr) const;

  [[nodiscard]] const std::vector<Row>& rows() const { return rows_; }
  [[nodiscard]] bool empty() const { return rows_.empty(); }
  /// Time of the last row [s] (0 when empty).
  [[nodiscard]] double Duration() const { return rows_.empty() ? 0.0 : rows_.back().time; }
  /// The distinct row times, increasing: where E(t) may have a kink or a jump.
  [[nodiscard]] std::vector<double> Breakpoints() const;
  /// True when some pair of consecutive rows shares a time.
  [[nodiscard]] bool HasJumps() const;

  /// Parses CSV text; `source` names it in errors (a file name).
  static FieldSchedule ParseCsv(const std::string& text, const std::string& source);
  /// Reads a CSV file; throws ScheduleError naming the file (and line) on any problem.
  static FieldSchedule ReadCsv(const std::string& path);
  /// Writes the CSV format (header and rows, V/cm, 15 significant digits).
  void WriteCsv(std::ostream& out) const;

 private:
  static void Validate(const std::vector<Row>& rows, const std::vector<int>& lines,
                       const std::string& source);
  std::vector<Row> rows_;
};

}  // namespace galvaplan::model
