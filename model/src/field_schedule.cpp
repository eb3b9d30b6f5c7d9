#include "galvaplan/model/field_schedule.hpp"

#include "galvaplan/model/text_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include "galvaplan/model/units.hpp"

namespace galvaplan::model {
namespace {

constexpr const char* kHeader = "t_s,Ex_V_per_cm,Ey_V_per_cm";

std::string Where(const std::string& source, int line) {
  return line > 0 ? source + ":" + std::to_string(line) + ": " : source + ": ";
}

std::string Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return std::string(s.substr(first, last - first + 1));
}

std::string Format(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

}  // namespace

FieldSchedule::FieldSchedule(std::vector<Row> rows) {
  std::vector<int> lines(rows.size(), 0);
  Validate(rows, lines, "schedule rows");
  rows_ = std::move(rows);
}

FieldSchedule FieldSchedule::Constant(const FieldVector& field) {
  return FieldSchedule({Row{0.0, field}});
}

void FieldSchedule::Validate(const std::vector<Row>& rows, const std::vector<int>& lines,
                             const std::string& source) {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    const int line = lines[i];
    auto where = [&] {
      return line > 0 ? Where(source, line) : source + ": row " + std::to_string(i) + ": ";
    };
    if (!std::isfinite(r.time) || !std::isfinite(r.field.x()) || !std::isfinite(r.field.y())) {
      throw ScheduleError(where() + "non-finite value; every entry must be a finite number");
    }
    if (i == 0 && r.time != 0.0) {
      throw ScheduleError(where() + "the first time is " + Format(r.time) +
                          " s; schedules start at t = 0");
    }
    if (r.time < 0.0 || r.time > kMaxTime) {
      throw ScheduleError(where() + "time " + Format(r.time) + " s is outside [0, " +
                          Format(kMaxTime) + "] s");
    }
    if (std::abs(r.field.x()) > kMaxFieldComponent || std::abs(r.field.y()) > kMaxFieldComponent) {
      throw ScheduleError(where() + "field component above " +
                          Format(units::ToVoltsPerCentimetre(kMaxFieldComponent)) +
                          " V/cm is absurd (cells die above 6 V/cm); check the units (V/cm)");
    }
    if (i > 0 && r.time < rows[i - 1].time) {
      throw ScheduleError(where() + "time " + Format(r.time) + " s is before the previous row's " +
                          Format(rows[i - 1].time) + " s; times must be non-decreasing");
    }
    if (i > 1 && r.time == rows[i - 1].time && r.time == rows[i - 2].time) {
      throw ScheduleError(where() + "three rows at t = " + Format(r.time) +
                          " s; a jump is exactly two rows with the same time");
    }
  }
}

FieldVector FieldSchedule::FieldAt(double t, std::size_t* hint) const {
  const std::size_t n = rows_.size();
  if (n == 0) return FieldVector::Zero();
  if (t < rows_[0].time) return rows_[0].field;
  // i = index of the last row with time <= t.
  std::size_t i = hint ? std::min(*hint, n - 1) : 0;
  if (rows_[i].time > t) i = 0;
  if (i + 1 < n && rows_[i + 1].time <= t) {
    // Walk a few rows forward, then fall back to binary search.
    std::size_t steps = 0;
    while (i + 1 < n && rows_[i + 1].time <= t && steps < 4)
      ++i, ++steps;
    if (i + 1 < n && rows_[i + 1].time <= t) {
      const auto it = std::upper_bound(rows_.begin() + static_cast<std::ptrdiff_t>(i), rows_.end(),
                                       t, [](double v, const Row& r) { return v < r.time; });
      i = static_cast<std::size_t>(it - rows_.begin()) - 1;
    }
  }
  if (hint) *hint = i;
  if (i + 1 >= n) return rows_[i].field;
  const Row& a = rows_[i];
  const Row& b = rows_[i + 1];  // b.time > t >= a.time
  const double s = (t - a.time) / (b.time - a.time);
  return a.field + s * (b.field - a.field);
}

FieldVector FieldSchedule::LeftLimitAt(double t, std::size_t* hint) const {
  const FieldVector right = FieldAt(t, hint);
  const std::size_t i = hint ? *hint : 0;
  // Only at a jump (rows i−1 and i both at t) does the left limit differ.
  if (hint && i > 0 && rows_[i].time == t && rows_[i - 1].time == t) return rows_[i - 1].field;
  if (!hint) {
    for (std::size_t k = 1; k < rows_.size(); ++k) {
      if (rows_[k].time == t && rows_[k - 1].time == t) return rows_[k - 1].field;
    }
  }
  return right;
}

std::vector<double> FieldSchedule::Breakpoints() const {
  std::vector<double> out;
  for (const Row& r : rows_) {
    if (out.empty() || r.time > out.back()) out.push_back(r.time);
  }
  return out;
}

bool FieldSchedule::HasJumps() const {
  for (std::size_t i = 1; i < rows_.size(); ++i) {
    if (rows_[i].time == rows_[i - 1].time) return true;
  }
  return false;
}

FieldSchedule FieldSchedule::ParseCsv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  bool have_header = false;
  std::vector<Row> rows;
  std::vector<int> lines;
  while (std::getline(in, raw)) {
    ++line;
    const std::string content = Trim(raw);
    if (content.empty()) continue;
    if (!have_header) {
      // A UTF-8 byte-order mark (editors on some systems write one) is not part of the header.
      std::string_view view(content);
      if (view.substr(0, 3) == "\xEF\xBB\xBF") view.remove_prefix(3);
      std::string compact;
      for (char c : view) {
        if (c != ' ' && c != '\t') compact += c;
      }
      if (compact != kHeader) {
        const std::string shown = content.size() > 80 ? content.substr(0, 77) + "..." : content;
        throw ScheduleError(Where(source, line) + "expected the header '" + kHeader + "', got '" +
                            shown + "'");
      }
      have_header = true;
      continue;
    }
    double values[3];
    std::size_t start = 0;
    for (int k = 0; k < 3; ++k) {
      const std::size_t comma = content.find(',', start);
      const bool last = k == 2;
      if (!last && comma == std::string::npos) {
        throw ScheduleError(Where(source, line) + "expected 3 columns (t_s,Ex_V_per_cm," +
                            "Ey_V_per_cm), got " + std::to_string(k + 1));
      }
      if (last && comma != std::string::npos) {
        throw ScheduleError(Where(source, line) + "expected 3 columns, got more");
      }
      const std::string cell =
          Trim(std::string_view(content).substr(start, last ? std::string::npos : comma - start));
      const char* names[] = {"t_s", "Ex_V_per_cm", "Ey_V_per_cm"};
      const char* begin = cell.data() + (cell.size() > 1 && cell[0] == '+' ? 1 : 0);
      const char* end = cell.data() + cell.size();
      const auto [ptr, ec] = std::from_chars(begin, end, values[k]);
      if (cell.empty() || ec != std::errc() || ptr != end) {
        throw ScheduleError(Where(source, line) + "column " + names[k] + ": '" + cell +
                            "' is not a number");
      }
      if (!std::isfinite(values[k])) {
        throw ScheduleError(Where(source, line) + "column " + names[k] + ": '" + cell +
                            "' is not finite");
      }
      start = comma + 1;
    }
    // Range before conversion: 1e308 V/cm is finite, its V/m is not.
    const double max_vcm = units::ToVoltsPerCentimetre(kMaxFieldComponent);
    for (int k = 1; k < 3; ++k) {
      if (std::abs(values[k]) > max_vcm) {
        throw ScheduleError(Where(source, line) + (k == 1 ? "Ex_V_per_cm" : "Ey_V_per_cm") + " " +
                            Format(values[k]) + " is outside [-" + Format(max_vcm) + ", " +
                            Format(max_vcm) + "] V/cm");
      }
    }
    rows.push_back(Row{values[0], FieldVector(units::FromVoltsPerCentimetre(values[1]),
                                              units::FromVoltsPerCentimetre(values[2]))});
    lines.push_back(line);
  }
  if (!have_header)
    throw ScheduleError(Where(source, 0) + "empty file; expected the header '" + kHeader +
                        "' and at least one row");
  if (rows.empty()) throw ScheduleError(Where(source, 0) + "no rows after the header");
  Validate(rows, lines, source);
  FieldSchedule s;
  s.rows_ = std::move(rows);
  return s;
}

FieldSchedule FieldSchedule::ReadCsv(const std::string& path) {
  const std::string text = ReadTextFile<ScheduleError>(path, "a schedule file (CSV)");
  return ParseCsv(text, path);
}

void FieldSchedule::WriteCsv(std::ostream& out) const {
  out << kHeader << "\n";
  char line[128];
  for (const Row& r : rows_) {
    std::snprintf(line, sizeof line, "%.15g,%.15g,%.15g\n", r.time,
                  units::ToVoltsPerCentimetre(r.field.x()) + 0.0,
                  units::ToVoltsPerCentimetre(r.field.y()) + 0.0);
    out << line;
  }
}

}  // namespace galvaplan::model
