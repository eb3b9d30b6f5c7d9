#include "galvaplan/model/scenario_reader.hpp"

#include "galvaplan/model/text_file.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "galvaplan/model/units.hpp"

namespace galvaplan::model {
namespace {

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// A value as shown in a message: at most 60 characters.
std::string Shown(const std::string& v) {
  return v.size() > 60 ? v.substr(0, 57) + "..." : v;
}

// The last line that holds anything: a null node's mark can point past the end of the file.
int LastLine(const std::string& text) {
  int line = 0, last = 0;
  bool content = false;
  for (char c : text) {
    if (c != '\n' && c != ' ' && c != '\t' && c != '\r') content = true;
    if (c == '\n') {
      ++line;
      if (content) last = line;
      content = false;
    }
  }
  if (content) last = line + 1;
  return last;
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key,
                         const std::string& msg) const {
    int line = at.Mark().is_null() ? -1 : at.Mark().line + 1;
    if (line > last_line_ && last_line_ > 0) line = last_line_;  // an empty item at the end
    Fail(line, key, msg);
  }
  [[noreturn]] void Fail(int line, const std::string& key, const std::string& msg) const {
    std::string where = source_ + (line > 0 ? ":" + std::to_string(line) : "") + ": ";
    throw ScenarioError(where + (key.empty() ? "" : Shown(key) + ": ") + msg);
  }

  void Remember(const std::string& key, const YAML::Node& node) {
    if (!node.Mark().is_null()) lines_[key] = node.Mark().line + 1;
  }
  int LineOf(std::string key) const {
    // The key itself, else its nearest recorded parent ("waypoints[2].radius_um" → "waypoints[2]").
    while (!key.empty()) {
      if (auto it = lines_.find(key); it != lines_.end()) return it->second;
      const auto cut = key.find_last_of(".[");
      key = cut == std::string::npos ? "" : key.substr(0, cut);
    }
    return -1;
  }

  // Checks that `node` is a map whose keys are all in `allowed`.
  void RequireMap(const YAML::Node& node, const std::string& key,
                  const std::vector<std::string>& allowed) {
    if (!node.IsMap()) Fail(node, key, "expected a mapping (key: value pairs)");
    Remember(key, node);
    std::set<std::string> seen;
    for (const auto& item : node) {
      if (!item.first.IsScalar()) Fail(item.first, key, "keys must be plain names");
      const std::string name = item.first.as<std::string>();
      const std::string full = key.empty() ? name : key + "." + name;
      if (!seen.insert(name).second) Fail(item.first, full, "duplicate key");
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        std::string best;
        std::size_t best_d = 4;  // suggest keys within three edits
        for (const std::string& a : allowed) {
          const std::size_t d = EditDistance(name, a);
          if (d < best_d) best_d = d, best = a;
        }
        std::string expected;
        for (const std::string& a : allowed)
          expected += (expected.empty() ? "" : ", ") + a;
        Fail(item.first, full,
             "unknown key" + (best.empty() ? "" : " (did you mean '" + best + "'?)") +
                 "; expected one of: " + expected);
      }
      Remember(full, item.second);
    }
  }

  double Number(const YAML::Node& parent, const std::string& parent_key, const std::string& name,
                std::optional<double> fallback) {
    const std::string key = parent_key.empty() ? name : parent_key + "." + name;
    const YAML::Node node = parent[name];
    if (!node) {
      if (!fallback) Fail(parent, key, "missing required key");
      return *fallback;
    }
    if (!node.IsScalar()) Fail(node, key, "expected a number");
    // A quoted scalar ("0", '0') or one tagged !!str is a string, not a number.
    const std::string& tag = node.Tag();
    if (tag != "?" && tag != "tag:yaml.org,2002:float" && tag != "tag:yaml.org,2002:int") {
      Fail(node, key, "expected a number, got the string '" + Shown(node.Scalar()) + "'");
    }
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      Fail(node, key, "expected a number, got '" + Shown(node.Scalar()) + "'");
    }
    if (!std::isfinite(v)) {
      Fail(node, key, "expected a finite number, got '" + Shown(node.Scalar()) + "'");
    }
    return v;
  }

  bool Bool(const YAML::Node& parent, const std::string& parent_key, const std::string& name,
            bool fallback) {
    const std::string key = parent_key + "." + name;
    const YAML::Node node = parent[name];
    if (!node) return fallback;
    try {
      if (node.IsScalar()) return node.as<bool>();
    } catch (const YAML::Exception&) {
    }
    Fail(node, key, "expected true or false");
  }

  // The `plant:` block: every key optional, defaults = the reference condition.
  void ReadPlant(const YAML::Node& plant, PlantOptions& p) {
    RequireMap(plant, "plant",
               {"sway", "sway_omega_rad_per_s", "sway_amplitude", "sway_omega_spread",
                "sway_amplitude_spread", "noise_magnitude", "mismatch_fraction", "start_error_um",
                "start_error_deg", "response_lag_ms", "camera_hz", "camera_latency_ms",
                "position_noise_um", "angle_noise_deg", "actuator_hz"});
    constexpr double um = units::kMetresPerMicrometre;
    constexpr double deg = units::kRadiansPerDegree;
    constexpr double ms = 1e-3;
    const PlantOptions d;
    if (const YAML::Node sway = plant["sway"]) {
      const std::string v = sway.IsScalar() ? sway.Scalar() : "";
      if (v != "paper" && v != "none") {
        Fail(sway, "plant.sway", "expected paper or none, got '" + Shown(v) + "'");
      }
      p.sway = v == "paper";
    }
    p.sway_angular_velocity =
        Number(plant, "plant", "sway_omega_rad_per_s", d.sway_angular_velocity);
    p.sway_amplitude = Number(plant, "plant", "sway_amplitude", d.sway_amplitude);
    p.sway_angular_velocity_spread =
        Number(plant, "plant", "sway_omega_spread", d.sway_angular_velocity_spread);
    p.sway_amplitude_spread =
        Number(plant, "plant", "sway_amplitude_spread", d.sway_amplitude_spread);
    p.noise_magnitude = Number(plant, "plant", "noise_magnitude", d.noise_magnitude);
    p.mismatch_fraction = Number(plant, "plant", "mismatch_fraction", d.mismatch_fraction);
    p.start_error = um * Number(plant, "plant", "start_error_um", d.start_error / um);
    p.start_heading_error =
        deg * Number(plant, "plant", "start_error_deg", d.start_heading_error / deg);
    p.response_lag = ms * Number(plant, "plant", "response_lag_ms", d.response_lag / ms);
    p.camera_rate = Number(plant, "plant", "camera_hz", d.camera_rate);
    p.camera_latency = ms * Number(plant, "plant", "camera_latency_ms", d.camera_latency / ms);
    p.position_noise = um * Number(plant, "plant", "position_noise_um", d.position_noise / um);
    p.angle_noise = deg * Number(plant, "plant", "angle_noise_deg", d.angle_noise / deg);
    p.actuator_rate = Number(plant, "plant", "actuator_hz", d.actuator_rate);
  }

  Scenario Parse(const std::string& text) {
    last_line_ = LastLine(text);
    YAML::Node root;
    try {
      const std::vector<YAML::Node> documents = YAML::LoadAll(text);
      if (documents.size() > 1) {
        Fail(documents[1], "", "a second YAML document ('---'); a scenario file holds one");
      }
      if (!documents.empty()) root = documents.front();
    } catch (const YAML::DeepRecursion& e) {
      Fail(e.mark.is_null() ? -1 : e.mark.line + 1, "",
           "nested too deeply (a scenario is a few levels deep)");
    } catch (const YAML::ParserException& e) {
      Fail(e.mark.is_null() ? -1 : e.mark.line + 1, "", "YAML syntax error: " + Shown(e.msg));
    }
    if (!root || root.IsNull()) Fail(1, "", "empty scenario; expected a mapping with waypoints");
    RequireMap(root, "",
               {"cell", "start", "field", "chamber", "obstacles", "waypoints", "objective",
                "max_duration_s", "plant"});
    Scenario s;
    constexpr double um = units::kMetresPerMicrometre;
    constexpr double deg = units::kRadiansPerDegree;
    constexpr double vcm = units::kVoltsPerMetrePerVoltPerCentimetre;

    if (const YAML::Node cell = root["cell"]) {
      RequireMap(cell, "cell",
                 {"length_um", "width_um", "boundary_offset_um", "viscosity_Pa_s",
                  "density_kg_per_m3", "beta_m_per_V", "f0n_N_per_m", "delta"});
      const CellParameters d;
      s.cell.half_length = 0.5 * um * Number(cell, "cell", "length_um", 2 * d.half_length / um);
      s.cell.half_width = 0.5 * um * Number(cell, "cell", "width_um", 2 * d.half_width / um);
      s.cell.boundary_offset =
          um * Number(cell, "cell", "boundary_offset_um", d.boundary_offset / um);
      s.cell.viscosity = Number(cell, "cell", "viscosity_Pa_s", d.viscosity);
      s.cell.density = Number(cell, "cell", "density_kg_per_m3", d.density);
      s.cell.beta = Number(cell, "cell", "beta_m_per_V", d.beta);
      s.cell.f0n = Number(cell, "cell", "f0n_N_per_m", d.f0n);
      s.cell.delta = Number(cell, "cell", "delta", d.delta);
    }

    const YAML::Node start = root["start"];
    if (!start) Fail(1, "start", "missing required key (start: {x_um, y_um, heading_deg})");
    RequireMap(start, "start", {"x_um", "y_um", "heading_deg", "field_V_per_cm"});
    s.start.x = um * Number(start, "start", "x_um", std::nullopt);
    s.start.y = um * Number(start, "start", "y_um", std::nullopt);
    s.start.heading = deg * Number(start, "start", "heading_deg", std::nullopt);
    if (const YAML::Node field = start["field_V_per_cm"]) {
      if (!field.IsSequence() || field.size() != 2) {
        Fail(field, "start.field_V_per_cm", "expected [Ex, Ey] in V/cm");
      }
      Eigen::Vector2d e;
      for (std::size_t i = 0; i < 2; ++i) {
        const YAML::Node v = field[i];
        double x = 0.0;
        try {
          if (!v.IsScalar()) throw YAML::Exception(v.Mark(), "not a scalar");
          x = v.as<double>();
        } catch (const YAML::Exception&) {
          Fail(v, "start.field_V_per_cm", "expected [Ex, Ey] in V/cm, got a non-number");
        }
        if (!std::isfinite(x)) Fail(v, "start.field_V_per_cm", "expected finite numbers");
        e[static_cast<Eigen::Index>(i)] = vcm * x;
      }
      s.start_field = e;
    }

    if (const YAML::Node field = root["field"]) {
      RequireMap(field, "field",
                 {"max_V_per_cm", "min_V_per_cm", "max_rate_V_per_cm_per_s", "allow_lethal_field"});
      const FieldBounds d;
      s.field.max_magnitude = vcm * Number(field, "field", "max_V_per_cm", d.max_magnitude / vcm);
      s.field.min_magnitude = vcm * Number(field, "field", "min_V_per_cm", d.min_magnitude / vcm);
      s.field.allow_lethal_field = Bool(field, "field", "allow_lethal_field", false);
      if (const YAML::Node rate = field["max_rate_V_per_cm_per_s"]) {
        if (rate.IsScalar() && rate.Scalar() == "unlimited") {
          s.field.max_rate.reset();
        } else {
          try {
            s.field.max_rate =
                vcm * Number(field, "field", "max_rate_V_per_cm_per_s", std::nullopt);
          } catch (const ScenarioError&) {
            Fail(rate, "field.max_rate_V_per_cm_per_s",
                 "expected a positive number (V/cm/s) or 'unlimited', got '" +
                     (rate.IsScalar() ? rate.Scalar() : std::string("a collection")) + "'");
          }
        }
      }
    }

    if (const YAML::Node chamber = root["chamber"]) {
      RequireMap(chamber, "chamber", {"x_min_um", "x_max_um", "y_min_um", "y_max_um"});
      Chamber c;
      c.x_min = um * Number(chamber, "chamber", "x_min_um", std::nullopt);
      c.x_max = um * Number(chamber, "chamber", "x_max_um", std::nullopt);
      c.y_min = um * Number(chamber, "chamber", "y_min_um", std::nullopt);
      c.y_max = um * Number(chamber, "chamber", "y_max_um", std::nullopt);
      s.chamber = c;
    }

    if (const YAML::Node obstacles = root["obstacles"]) {
      if (!obstacles.IsSequence() && !obstacles.IsNull()) {
        Fail(obstacles, "obstacles", "expected a list of {x_um, y_um, radius_um}");
      }
      Remember("obstacles", obstacles);
      for (std::size_t i = 0; obstacles.IsSequence() && i < obstacles.size(); ++i) {
        const std::string key = "obstacles[" + std::to_string(i) + "]";
        const YAML::Node o = obstacles[i];
        RequireMap(o, key, {"x_um", "y_um", "radius_um"});
        Obstacle ob;
        ob.centre = {um * Number(o, key, "x_um", std::nullopt),
                     um * Number(o, key, "y_um", std::nullopt)};
        ob.radius = um * Number(o, key, "radius_um", std::nullopt);
        s.obstacles.push_back(ob);
      }
    }

    const YAML::Node waypoints = root["waypoints"];
    if (!waypoints) Fail(1, "waypoints", "missing required key (a list of waypoints)");
    if (!waypoints.IsSequence()) Fail(waypoints, "waypoints", "expected a list of waypoints");
    Remember("waypoints", waypoints);
    for (std::size_t i = 0; i < waypoints.size(); ++i) {
      const std::string key = "waypoints[" + std::to_string(i) + "]";
      const YAML::Node w = waypoints[i];
      RequireMap(w, key, {"x_um", "y_um", "radius_um", "heading_deg", "heading_tol_deg"});
      Waypoint wp;
      wp.position = {um * Number(w, key, "x_um", std::nullopt),
                     um * Number(w, key, "y_um", std::nullopt)};
      wp.radius = um * Number(w, key, "radius_um", wp.radius / um);
      if (w["heading_deg"]) wp.heading = deg * Number(w, key, "heading_deg", std::nullopt);
      if (w["heading_tol_deg"] && !w["heading_deg"]) {
        Fail(w["heading_tol_deg"], key + ".heading_tol_deg", "given without heading_deg");
      }
      wp.heading_tolerance = deg * Number(w, key, "heading_tol_deg", wp.heading_tolerance / deg);
      s.waypoints.push_back(wp);
    }

    if (const YAML::Node objective = root["objective"]) {
      const std::string v = objective.IsScalar() ? objective.Scalar() : "";
      if (v == "min_time") {
        s.objective = Objective::kMinTime;
      } else if (v == "min_energy") {
        s.objective = Objective::kMinEnergy;
      } else {
        Fail(objective, "objective", "expected min_time or min_energy, got '" + v + "'");
      }
    }
    if (root["max_duration_s"]) s.max_duration = Number(root, "", "max_duration_s", std::nullopt);
    if (const YAML::Node plant = root["plant"]) ReadPlant(plant, s.plant);

    const auto problems = s.Problems();
    if (!problems.empty())
      Fail(LineOf(problems.front().key), problems.front().key, problems.front().message);
    return s;
  }

 private:
  std::string source_;
  std::map<std::string, int> lines_;
  int last_line_ = 0;
};

}  // namespace

Scenario ParseScenario(const std::string& yaml, const std::string& source) {
  try {
    return Reader(source).Parse(yaml);
  } catch (const ScenarioError&) {
    throw;
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source + (e.mark.is_null() ? "" : ":" + std::to_string(e.mark.line + 1)) +
                        ": " + e.msg);
  }
}

Scenario ReadScenarioFile(const std::string& path) {
  const std::string text = ReadTextFile<ScenarioError>(path, "a scenario file (YAML)");
  if (text.size() > 16 * 1024 * 1024) throw ScenarioError(path + ": larger than 16 MiB");
  return ParseScenario(text, path);
}

}  // namespace galvaplan::model
