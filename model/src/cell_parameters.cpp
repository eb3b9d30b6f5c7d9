#include "galvaplan/model/cell_parameters.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace galvaplan::model {
namespace {

constexpr double kPi = std::numbers::pi;

std::string Describe(const char* name, double value, const char* unit) {
  std::ostringstream os;
  os.precision(6);
  os << name << " = " << value << (unit[0] != '\0' ? " " : "") << unit;
  return os.str();
}

}  // namespace

std::string CellParameters::ValidationError() const {
  struct Field {
    const char* name;
    double value;
    const char* unit;
    bool allow_zero;
  };
  const Field fields[] = {
      {"half_length (L)", half_length, "m", false},
      {"half_width (R)", half_width, "m", false},
      {"boundary_offset (l)", boundary_offset, "m", false},
      {"viscosity (mu)", viscosity, "Pa*s", false},
      {"density (rho)", density, "kg/m^3", false},
      {"beta", beta, "m/V", true},
      {"f0n", f0n, "N/m", false},
      {"delta", delta, "", false},
  };
  for (const Field& f : fields) {
    if (!std::isfinite(f.value)) {
      return Describe(f.name, f.value, f.unit) + ": expected a finite number";
    }
    if (f.allow_zero ? f.value < 0.0 : f.value <= 0.0) {
      return Describe(f.name, f.value, f.unit) +
             (f.allow_zero ? ": expected a value >= 0" : ": expected a positive value");
    }
  }
  if (!(boundary_offset < half_width)) {
    return Describe("boundary_offset (l)", boundary_offset, "m") + " must be smaller than " +
           Describe("half_width (R)", half_width, "m") + " (the model needs 0 < l < R < L)";
  }
  if (!(half_width < half_length)) {
    return Describe("half_width (R)", half_width, "m") + " must be smaller than " +
           Describe("half_length (L)", half_length, "m") + " (the model needs 0 < l < R < L)";
  }
  return {};
}

void CellParameters::Validate() const {
  if (std::string error = ValidationError(); !error.empty()) {
    throw std::invalid_argument("invalid cell parameters: " + error);
  }
}

double CellParameters::Volume() const {
  return 4.0 * kPi * half_length * half_width * half_width / 3.0;
}
double CellParameters::Mass() const {
  return density * Volume();
}
double CellParameters::TranslationalDrag() const {
  return 6.0 * kPi * viscosity * half_width;
}
double CellParameters::MomentOfInertia() const {
  return kPi * Mass() * (half_width * half_width + half_length * half_length) / 5.0;
}
double CellParameters::RotationalDrag() const {
  return delta * kPi * viscosity * half_length * half_length * half_length;
}
double CellParameters::RegularSpeed() const {
  return 2.0 * f0n * boundary_offset / TranslationalDrag();
}

double F0nFromRegularSpeed(double regular_speed, const CellParameters& shape) {
  shape.Validate();
  if (!std::isfinite(regular_speed) || regular_speed <= 0.0) {
    throw std::invalid_argument(Describe("regular_speed", regular_speed, "m/s") +
                                ": expected a finite positive speed");
  }
  return 3.0 * kPi * shape.viscosity * shape.half_width * regular_speed / shape.boundary_offset;
}

}  // namespace galvaplan::model
