#include "galvaplan/calibration/track.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include "galvaplan/model/text_file.hpp"
#include "galvaplan/model/units.hpp"

namespace galvaplan::calibration {
namespace {

constexpr const char* kHeaderWithAngle = "t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm";
constexpr const char* kHeaderWithout = "t_s,X_um,Y_um,Ex_V_per_cm,Ey_V_per_cm";
constexpr double kMaxFieldComponent = 1.0e4;  // V/cm
constexpr double kMaxPosition = 1.0e6;        // µm

std::string Where(const std::string& source, int line) {
  return source + ":" + std::to_string(line) + ": ";
}

std::string Trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r'))
    ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r'))
    --e;
  return std::string(s.substr(b, e - b));
}

std::string Shown(const std::string& s) {
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}

}  // namespace

void Track::Validate() const {
  const std::string where = name.empty() ? std::string("track") : name;
  if (time.size() < 2) throw TrackError(where + ": a track needs at least two samples");
  if (position.size() != time.size() || field.size() != time.size() ||
      (!body_angle.empty() && body_angle.size() != time.size())) {
    throw TrackError(where + ": the columns have different lengths");
  }
  for (std::size_t i = 0; i < time.size(); ++i) {
    const std::string row = where + ": sample " + std::to_string(i) + ": ";
    if (!std::isfinite(time[i]) || !position[i].allFinite() || !field[i].allFinite() ||
        (!body_angle.empty() && !std::isfinite(body_angle[i]))) {
      throw TrackError(row + "not finite");
    }
    if (i > 0 && !(time[i] > time[i - 1])) throw TrackError(row + "times must increase");
  }
}

Track ParseTrackCsv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  int columns = 0;  // 6 with the angle, 5 without
  Track track;
  track.name = source;
  double previous_t = 0.0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string content = Trim(raw);
    if (content.empty()) continue;
    if (columns == 0) {
      std::string_view view(content);
      if (view.substr(0, 3) == "\xEF\xBB\xBF") view.remove_prefix(3);  // a byte-order mark
      std::string compact;
      for (char c : view)
        if (c != ' ' && c != '\t') compact += c;
      if (compact == kHeaderWithAngle) {
        columns = 6;
      } else if (compact == kHeaderWithout) {
        columns = 5;
      } else {
        throw TrackError(Where(source, line) + "expected the header '" + kHeaderWithAngle +
                         "' (or without phi_deg), got '" + Shown(content) + "'");
      }
      continue;
    }
    const char* names6[] = {"t_s", "X_um", "Y_um", "phi_deg", "Ex_V_per_cm", "Ey_V_per_cm"};
    const char* names5[] = {"t_s", "X_um", "Y_um", "Ex_V_per_cm", "Ey_V_per_cm"};
    const char* const* names = columns == 6 ? names6 : names5;
    double v[6];
    std::size_t start = 0;
    for (int k = 0; k < columns; ++k) {
      const std::size_t comma = content.find(',', start);
      const bool last = k == columns - 1;
      if (!last && comma == std::string::npos) {
        throw TrackError(Where(source, line) + "expected " + std::to_string(columns) +
                         " columns, got " + std::to_string(k + 1));
      }
      if (last && comma != std::string::npos) {
        throw TrackError(Where(source, line) + "expected " + std::to_string(columns) +
                         " columns, got more");
      }
      const std::string cell =
          Trim(std::string_view(content).substr(start, last ? std::string::npos : comma - start));
      const char* begin = cell.data() + (cell.size() > 1 && cell[0] == '+' ? 1 : 0);
      const char* end = cell.data() + cell.size();
      const auto [ptr, ec] = std::from_chars(begin, end, v[k]);
      if (cell.empty() || ec != std::errc() || ptr != end) {
        throw TrackError(Where(source, line) + "column " + names[k] + ": '" + Shown(cell) +
                         "' is not a number");
      }
      if (!std::isfinite(v[k])) {
        throw TrackError(Where(source, line) + "column " + names[k] + ": '" + Shown(cell) +
                         "' is not finite");
      }
      start = comma + 1;
    }
    const double ex = v[columns - 2], ey = v[columns - 1];
    if (std::abs(ex) > kMaxFieldComponent || std::abs(ey) > kMaxFieldComponent) {
      throw TrackError(Where(source, line) + "the field must be within +-1e4 V/cm per component");
    }
    if (std::abs(v[1]) > kMaxPosition || std::abs(v[2]) > kMaxPosition) {
      throw TrackError(Where(source, line) + "the position must be within +-1e6 um (1 m)");
    }
    if (!track.time.empty() && !(v[0] > previous_t)) {
      throw TrackError(Where(source, line) + "t_s must increase (got " +
                       Shown(std::to_string(v[0])) + " after " + std::to_string(previous_t) + ")");
    }
    previous_t = v[0];
    track.time.push_back(v[0]);
    track.position.emplace_back(model::units::FromMicrometres(v[1]),
                                model::units::FromMicrometres(v[2]));
    if (columns == 6) track.body_angle.push_back(v[3] * M_PI / 180.0);
    track.field.emplace_back(model::units::FromVoltsPerCentimetre(ex),
                             model::units::FromVoltsPerCentimetre(ey));
  }
  if (columns == 0) {
    throw TrackError(source + ": empty file; expected the header '" + kHeaderWithAngle +
                     "' and at least two rows");
  }
  if (track.time.size() < 2) {
    throw TrackError(source + ": a track needs at least two rows after the header, got " +
                     std::to_string(track.time.size()));
  }
  return track;
}

Track ReadTrackFile(const std::string& path) {
  const std::string text =
      model::ReadTextFile<TrackError>(path, "a track file (CSV)");  // at most 64 MiB
  return ParseTrackCsv(text, path);
}

std::string TrackToCsv(const Track& track) {
  std::string out = track.has_angle() ? kHeaderWithAngle : kHeaderWithout;
  out += "\n";
  char line[256];
  for (std::size_t i = 0; i < track.size(); ++i) {
    const double x = model::units::ToMicrometres(track.position[i].x()) + 0.0;
    const double y = model::units::ToMicrometres(track.position[i].y()) + 0.0;
    const double ex = model::units::ToVoltsPerCentimetre(track.field[i].x()) + 0.0;
    const double ey = model::units::ToVoltsPerCentimetre(track.field[i].y()) + 0.0;
    if (track.has_angle()) {
      std::snprintf(line, sizeof line, "%.15g,%.15g,%.15g,%.15g,%.15g,%.15g\n", track.time[i], x, y,
                    track.body_angle[i] * 180.0 / M_PI, ex, ey);
    } else {
      std::snprintf(line, sizeof line, "%.15g,%.15g,%.15g,%.15g,%.15g\n", track.time[i], x, y, ex,
                    ey);
    }
    out += line;
  }
  return out;
}

}  // namespace galvaplan::calibration
