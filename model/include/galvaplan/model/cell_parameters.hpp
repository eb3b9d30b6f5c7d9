// Physical parameters of one Paramecium cell and the derived mechanical coefficients.
//
// Ogawa et al. (2006), Table 1 and Sec. 2.5. All quantities are SI.
//
//   semi-axes            L (half length), R (half width), cell ellipse x²/L² + y²/R² = 1   (Eq. 1)
//   boundary offset      l, distance of the boundary plane from the centre, 0 < l < R < L
//   ciliary force        f n = (1 + β|E|) f0 n per unit length of edge            (Sec. 2.2.3)
//   translational drag   D  = 6 π μ R                  (Stokes' law for a sphere of radius R, Eq.
//   7) mass                 M  = ρ V,  V = 4 π L R² / 3                                   (Eq. 8)
//   rotational drag      D' = δ π μ L³                                                 (Eq. 9)
//   moment of inertia    I  = π M (R² + L²) / 5           (as printed under Eq. 9; see
//   docs/model.md) regular speed        v0 = 2 f0n l / D  ⇔  f0n = 3 π μ R v0 / l (Eqs. 11–12)
//
// Valid parameters: all finite; 0 < l < R < L; μ, ρ, f0n, δ > 0; β ≥ 0.
#pragma once

#include <string>

namespace galvaplan::model {

struct CellParameters {
  double half_length = 50.0e-6;      ///< L [m]; Table 1: 2L = 100 µm.
  double half_width = 12.5e-6;       ///< R [m]; Table 1: 2R = 25 µm.
  double boundary_offset = 10.0e-6;  ///< l [m]; Table 1: 10 µm.
  double viscosity = 1.00e-3;        ///< μ [Pa·s]; water at 20 °C.
  double density = 1000.0;           ///< ρ [kg/m³]; same as water.
  double beta = 2.00e-3;             ///< β [m/V]: beat frequency grows as (1 + β|E|).
  double f0n = 4.71e-6;              ///< f0·n [N/m]: regular ciliary force per unit edge length.
  double delta = 7.5;                ///< δ [-]: rotational drag coefficient, fitted (Sec. 3.1).

  /// Table 1 of the paper (the defaults above).
  static CellParameters TableOne() { return {}; }

  /// Empty when valid; otherwise a message naming the first offending parameter and what was
  /// expected, e.g. "boundary_offset (l) = 1.3e-05 m must be smaller than half_width (R) = ...".
  [[nodiscard]] std::string ValidationError() const;
  [[nodiscard]] bool IsValid() const { return ValidationError().empty(); }
  /// Throws std::invalid_argument with ValidationError() when invalid.
  void Validate() const;

  // Derived coefficients (Sec. 2.5).
  [[nodiscard]] double Volume() const;             ///< V = 4πLR²/3 [m³]
  [[nodiscard]] double Mass() const;               ///< M = ρV [kg]
  [[nodiscard]] double TranslationalDrag() const;  ///< D = 6πμR [N·s/m]
  [[nodiscard]] double MomentOfInertia() const;    ///< I = πM(R²+L²)/5 [kg·m²]
  [[nodiscard]] double RotationalDrag() const;     ///< D' = δπμL³ [N·m·s]
  [[nodiscard]] double TranslationalRelaxationTime() const { return Mass() / TranslationalDrag(); }
  [[nodiscard]] double RotationalRelaxationTime() const {
    return MomentOfInertia() / RotationalDrag();
  }
  /// v0 = 2 f0n l / D [m/s]: swimming speed in the regular state (no field), Eq. 11.
  [[nodiscard]] double RegularSpeed() const;
};

/// f0n [N/m] that gives the measured regular swimming speed v0 [m/s] (Eq. 12):
/// f0n = 3πμR v0 / l. 400 µm/s with Table 1 gives 4.71e-6 N/m. Throws std::invalid_argument if
/// the geometry/viscosity in `shape` is invalid or v0 is not finite and positive.
double F0nFromRegularSpeed(double regular_speed, const CellParameters& shape);

}  // namespace galvaplan::model
