#pragma once
/// @file
/// Pacejka Magic Formula tyre with load sensitivity, temperature and combined slip.

#include "velest/sim/car.hpp"

namespace velest::sim {

/// Magic Formula y(x) / D and its derivative dy/dx / D.
struct MfValue {
  double y;
  double dy_dx;
};
MfValue magic_formula(const MagicFormula& mf, double B, double x);

struct TyreForces {
  double fx_N;        ///< longitudinal, wheel frame
  double fy_N;        ///< lateral, wheel frame
  double dfx_dkappa;  ///< d fx / d kappa at the operating point [N]
};

/// Forces of one tyre at load `fz_N`, slip ratio `kappa` and slip angle `alpha_rad`
/// (positive alpha gives positive lateral force). `grip` multiplies D (surface,
/// temperature), `stiffness` multiplies B (surface).
TyreForces tyre_forces(const TyreParams& p, double fz_N, double kappa, double alpha_rad, double grip, double stiffness);

}  // namespace velest::sim
