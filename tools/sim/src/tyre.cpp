#include "velest/sim/tyre.hpp"

#include <algorithm>
#include <cmath>

namespace velest::sim {

MfValue magic_formula(const MagicFormula& mf, double B, double x) {
  const double bx = B * x;
  const double atan_bx = std::atan(bx);
  const double phi = bx - mf.E * (bx - atan_bx);
  const double dphi = B - mf.E * (B - B / (1.0 + bx * bx));
  const double c_atan = mf.C * std::atan(phi);
  return {std::sin(c_atan), std::cos(c_atan) * mf.C / (1.0 + phi * phi) * dphi};
}

TyreForces tyre_forces(const TyreParams& p, double fz_N, double kappa, double alpha_rad, double grip,
                       double stiffness) {
  if (fz_N <= 0.0) {
    return {0.0, 0.0, 0.0};
  }
  const double dfz = (fz_N - p.nominal_load_N) / p.nominal_load_N;
  const double load = std::max(0.3, 1.0 + p.load_sensitivity * dfz);
  const double mu_x = p.longitudinal.D * grip * load;
  const double mu_y = p.lateral.D * grip * load;
  const MfValue x = magic_formula(p.longitudinal, p.longitudinal.B * stiffness, kappa);
  const MfValue y = magic_formula(p.lateral, p.lateral.B * stiffness, alpha_rad);
  const double gxa = std::cos(p.Cxa * std::atan(p.Bxa * alpha_rad));
  const double gyk = std::cos(p.Cyk * std::atan(p.Byk * kappa));
  const double fx = mu_x * fz_N * x.y * gxa;
  const double fy = mu_y * fz_N * y.y * gyk;
  return {fx, fy, std::max(0.0, mu_x * fz_N * x.dy_dx * gxa)};
}

}  // namespace velest::sim
