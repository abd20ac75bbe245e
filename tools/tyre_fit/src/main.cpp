// velest-tyre-fit: identifies the tyre parameters of the single-track MKF from drives with a reference
// (ground truth, or a team's optical/GNSS reference imported with velest-import), and checks the fit on
// drives it did not fit.
//
//   velest-tyre-fit [--config car.toml] [--reference truth|target] [--out tyre.toml]
//                   --fit A.vfeat [B.vfeat ...] [--check C.vfeat ...]
//
// The feature files are velest-features' (every signal, and truth.* or target.* columns of vx, vy, yaw
// rate, ax, ay). The model is the MKF's own (estimation/tyre_model.hpp, wheel_loads, the SR map):
//   - lateral: the tyres' car-frame lateral force and yaw moment at the reference state, against m ay and
//     I_z rdot (rdot: central difference of the reference yaw rate over +-20 ms);
//   - longitudinal: each wheel's slip ratio omega R / v_wheel - 1 at the reference state, against the SR
//     map's slip ratio for its torque.
// Fitted: the lateral Magic Formula's B and D and the SR map's B and D, shared by all drives, and one
// grip g per drive (the MKF's surface scaling: D g, B sqrt g; it estimates g online). The grips are
// normalised so that their median is 1: the car file describes the fitting drives' median surface.
// Levenberg-Marquardt on the weighted residuals (100 N, 100 N m, 0.01 of slip ratio).
//
// --check drives: only their grips are fitted (as the MKF would), and the residuals are reported for the
// car file's parameters and for the fitted ones. --out writes the [tyre] keys to paste into the car file.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "velest/app/app_config.hpp"
#include "velest/estimation/mkf_model.hpp"
#include "velest/estimation/tyre_model.hpp"
#include "velest/nn/feature_file.hpp"
#include "velest/nn/features.hpp"

namespace {

namespace es = velest::estimation;
namespace nn = velest::nn;

struct Row {
  double vx, vy, r, ax, ay, rdot, delta;
  std::array<double, es::kNumWheels> torque, omega;
};

struct Drive {
  std::string path;
  std::vector<Row> rows;
};

/// The shared parameters: the lateral Magic Formula's B and D, the SR map's B and D. The shape factors C
/// and E stay the car file's: drives at the limit of grip rarely cover enough of the curve beyond its peak
/// to tell them apart from B and D (fitted freely they wander far from any real tyre's).
constexpr int kShared = 4;
using Shared = Eigen::Matrix<double, kShared, 1>;

struct Model {
  es::MkfTyreConfig tyre;
  es::SlipMapConfig slip;
  es::VehicleGeometry geo;
};

Model with(const Model& base, const Shared& p) {
  Model m = base;
  m.tyre.mf_b = p(0);
  m.tyre.mf_d = p(1);
  m.slip.mf_b = p(2);
  m.slip.mf_d = p(3);
  return m;
}

Shared shared_of(const Model& m) {
  Shared p;
  p << m.tyre.mf_b, m.tyre.mf_d, m.slip.mf_b, m.slip.mf_d;
  return p;
}

constexpr double kForceScale = 100.0;   // N
constexpr double kMomentScale = 100.0;  // N m
constexpr double kSlipScale = 0.01;

/// Appends the weighted residuals of one row; slip residuals only where the SR map is defined.
void residuals(const Model& m, double grip, const Row& w, std::vector<double>& out) {
  const es::MkfTyreConfig t = es::tyre_on_surface(m.tyre, grip);
  const es::SlipMapConfig s = es::slip_map_on_surface(m.slip, grip);
  const std::array<double, es::kNumWheels> fz =
      es::wheel_loads(s, m.geo.lf_m(), m.geo.lr_m(), m.geo.track_m(), w.vx, w.ax, w.ay);
  const es::TyreBalance b = es::tyre_balance(t, m.geo, w.vx, w.vy, w.r, w.delta, w.torque, fz);
  out.push_back((s.mass_kg * w.ay - b.fy_n) / kForceScale);
  out.push_back((t.yaw_inertia_kg_m2 * w.rdot - b.mz_nm) / kMomentScale);
  for (std::size_t i = 0; i < es::kNumWheels; ++i) {
    const es::Vec2& p = m.geo.wheel_m[i];
    const double d = es::is_front(i) ? w.delta : 0.0;
    const double v = (w.vx - w.r * p.y) * std::cos(d) + (w.vy + w.r * p.x) * std::sin(d);
    const double sr_pred = es::slip_ratio_from_torque(s, w.torque[i], m.geo.wheel_radius_m[i], fz[i]);
    const double sr = w.omega[i] * m.geo.wheel_radius_m[i] / v - 1.0;
    // A fixed set of residuals per row (0 where undefined), so that the Jacobian's rows line up.
    const bool usable = std::isfinite(sr_pred) && std::fabs(sr) < 0.15;
    out.push_back(usable ? (sr - sr_pred) / kSlipScale : 0.0);
  }
}

constexpr int kPerRow = 2 + static_cast<int>(es::kNumWheels);

std::vector<double> all_residuals(const Model& m, const std::vector<Drive>& drives, const std::vector<double>& grips) {
  std::vector<double> out;
  for (std::size_t k = 0; k < drives.size(); ++k) {
    for (const Row& w : drives[k].rows) {
      residuals(m, grips[k], w, out);
    }
  }
  return out;
}

double rms(const std::vector<double>& r, int component) {
  double ss = 0.0;
  std::size_t n = 0;
  for (std::size_t i = static_cast<std::size_t>(component); i < r.size(); i += kPerRow) {
    ss += r[i] * r[i];
    ++n;
  }
  return n > 0 ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
}

double rms_slip(const std::vector<double>& r) {
  double ss = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (static_cast<int>(i % kPerRow) >= 2 && r[i] != 0.0) {
      ss += r[i] * r[i];
      ++n;
    }
  }
  return n > 0 ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
}

/// Levenberg-Marquardt over the shared parameters (if fit_shared) and every drive's grip.
void fit(Model& m, const std::vector<Drive>& drives, std::vector<double>& grips, bool fit_shared) {
  const int ns = fit_shared ? kShared : 0;
  const int np = ns + static_cast<int>(drives.size());
  auto unpack = [&](const Eigen::VectorXd& q, Model& mm, std::vector<double>& g) {
    if (fit_shared) {
      mm = with(m, q.head<kShared>());
    } else {
      mm = m;
    }
    for (std::size_t k = 0; k < drives.size(); ++k) {
      g[k] = std::clamp(q(ns + static_cast<int>(k)), 0.2, 2.0);
    }
  };
  Eigen::VectorXd q(np);
  if (fit_shared) {
    q.head<kShared>() = shared_of(m);
  }
  for (std::size_t k = 0; k < drives.size(); ++k) {
    q(ns + static_cast<int>(k)) = grips[k];
  }
  Model mm = m;
  std::vector<double> g = grips;
  unpack(q, mm, g);
  std::vector<double> r0 = all_residuals(mm, drives, g);
  auto cost = [](const std::vector<double>& r) {
    double c = 0.0;
    for (const double v : r) {
      c += v * v;
    }
    return c;
  };
  double c0 = cost(r0);
  double lambda = 1e-2;
  bool converged = false;
  for (int it = 0; it < 40 && !converged; ++it) {
    const auto nr = static_cast<Eigen::Index>(r0.size());
    Eigen::MatrixXd J(nr, np);
    for (int j = 0; j < np; ++j) {
      Eigen::VectorXd qj = q;
      const double h = 1e-4 * std::max(1.0, std::fabs(q(j)));
      qj(j) += h;
      Model mj = m;
      std::vector<double> gj = grips;
      unpack(qj, mj, gj);
      const std::vector<double> rj = all_residuals(mj, drives, gj);
      for (Eigen::Index i = 0; i < nr; ++i) {
        J(i, j) = (rj[static_cast<std::size_t>(i)] - r0[static_cast<std::size_t>(i)]) / h;
      }
    }
    const Eigen::Map<const Eigen::VectorXd> rv(r0.data(), nr);
    const Eigen::MatrixXd A = J.transpose() * J;
    const Eigen::VectorXd gvec = J.transpose() * rv;
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::MatrixXd Ad = A;
      Ad.diagonal() += lambda * A.diagonal().cwiseMax(1e-9);
      const Eigen::VectorXd step = Ad.ldlt().solve(-gvec);
      const Eigen::VectorXd qn = q + step;
      Model mn = m;
      std::vector<double> gn = grips;
      unpack(qn, mn, gn);
      const std::vector<double> rn = all_residuals(mn, drives, gn);
      const double cn = cost(rn);
      if (cn < c0) {
        q = qn;
        r0 = rn;
        improved = true;
        converged = (c0 - cn) < 1e-7 * c0;
        c0 = cn;
        lambda = std::max(lambda * 0.3, 1e-7);
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) {
      break;
    }
  }
  unpack(q, mm, g);
  m = mm;
  grips = g;
}

bool load(const std::string& path, const std::string& reference, Drive& d, std::string& err) {
  nn::FeatureTable t;
  if (const auto e = nn::read_feature_file(path, t)) {
    err = e->message;
    return false;
  }
  auto col = [&](const std::string& name) -> long {
    const auto c = t.column(name);
    return c ? static_cast<long>(*c) : -1;
  };
  const std::string ref = reference.empty() ? (col("truth.vy") >= 0 ? "truth" : "target") : reference;
  const long cvx = col(ref + ".vx"), cvy = col(ref + ".vy"), cr = col(ref + ".yaw_rate"), cax = col(ref + ".ax"),
             cay = col(ref + ".ay"), cd = col("steering_angle");
  std::array<long, 4> ct{};
  std::array<long, 4> cw{};
  for (std::size_t w = 0; w < 4; ++w) {
    ct[w] = col(std::string{nn::name(nn::kWheelTorqueSignals[w])});
    cw[w] = col(std::string{nn::name(nn::kWheelSpeedSignals[w])});
  }
  for (const long c : {cvx, cvy, cr, cax, cay, cd, ct[0], ct[1], ct[2], ct[3], cw[0], cw[1], cw[2], cw[3]}) {
    if (c < 0) {
      err = path;
      err += ": needs ";
      err += ref;
      err += ".{vx,vy,yaw_rate,ax,ay}, steering_angle, torque_*, wheel_speed_* columns";
      return false;
    }
  }
  d.path = path;
  const auto n = static_cast<long>(t.rows());
  const long half = std::max(1L, std::lround(0.02 * t.sample_rate_hz));
  const long every = std::max(1L, std::lround(t.sample_rate_hz / 50.0));  // 50 rows per second
  for (long i = half; i + half < n; i += every) {
    auto at = [&](long row, long c) {
      return static_cast<double>(t.at(static_cast<std::size_t>(row), static_cast<std::size_t>(c)));
    };
    Row w{};
    w.vx = at(i, cvx);
    w.vy = at(i, cvy);
    w.r = at(i, cr);
    w.ax = at(i, cax);
    w.ay = at(i, cay);
    w.rdot = (at(i + half, cr) - at(i - half, cr)) / (2.0 * static_cast<double>(half) / t.sample_rate_hz);
    w.delta = at(i, cd);
    bool finite = std::isfinite(w.vx + w.vy + w.r + w.ax + w.ay + w.rdot + w.delta);
    for (std::size_t k = 0; k < 4; ++k) {
      w.torque[k] = at(i, ct[k]);
      w.omega[k] = at(i, cw[k]);
      finite = finite && std::isfinite(w.torque[k] + w.omega[k]);
    }
    if (finite && w.vx > 5.0) {
      d.rows.push_back(w);
    }
  }
  return true;
}

void report(const char* what, const Model& m, const std::vector<Drive>& drives, const std::vector<double>& grips) {
  const std::vector<double> r = all_residuals(m, drives, grips);
  std::printf("  %-28s lateral force %6.1f N, yaw moment %6.1f N m, slip ratio %.4f RMS\n", what,
              rms(r, 0) * kForceScale, rms(r, 1) * kMomentScale, rms_slip(r) * kSlipScale);
}

int usage() {
  std::fputs(
      "usage: velest-tyre-fit [--config car.toml] [--reference truth|target] [--out tyre.toml]\n"
      "                       --fit A.vfeat [B.vfeat ...] [--check C.vfeat ...]\n",
      stderr);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config = std::string(VELEST_SOURCE_DIR) + "/app/config/fs-car.toml";
  std::string reference;
  std::string out_path;
  std::vector<std::string> fit_paths, check_paths;
  std::vector<std::string>* list = nullptr;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(
          "velest-tyre-fit: see the comment at the top of tools/tyre_fit/src/main.cpp and tools/tyre_fit/README.md\n",
          stdout);
      return 0;
    }
    if (a == "--config" || a == "--reference" || a == "--out") {
      if (i + 1 >= argc) {
        return usage();
      }
      (a == "--config" ? config : a == "--reference" ? reference : out_path) = argv[++i];
      list = nullptr;
    } else if (a == "--fit") {
      list = &fit_paths;
    } else if (a == "--check") {
      list = &check_paths;
    } else if (list != nullptr && (a.empty() || a[0] != '-')) {
      list->push_back(a);
    } else {
      return usage();
    }
  }
  if (fit_paths.empty() || (!reference.empty() && reference != "truth" && reference != "target")) {
    return usage();
  }
  std::vector<std::string> errors;
  const velest::app::AppConfig car = velest::app::load_app_config(config, errors);
  if (!errors.empty()) {
    std::fprintf(stderr, "velest-tyre-fit: %s\n", errors.front().c_str());
    return 1;
  }
  Model m{car.mkf.tyre, es::single_track_slip_map(car.mkf), car.car.geometry};
  auto load_all = [&](const std::vector<std::string>& paths, std::vector<Drive>& out) {
    for (const std::string& p : paths) {
      Drive d;
      std::string err;
      if (!load(p, reference, d, err)) {
        std::fprintf(stderr, "velest-tyre-fit: %s\n", err.c_str());
        return false;
      }
      if (d.rows.empty()) {
        std::fprintf(stderr, "velest-tyre-fit: %s: no row above 5 m/s, left out\n", p.c_str());
        continue;
      }
      out.push_back(std::move(d));
    }
    return true;
  };
  std::vector<Drive> fit_drives, check_drives;
  if (!load_all(fit_paths, fit_drives) || !load_all(check_paths, check_drives) || fit_drives.empty()) {
    return 1;
  }
  std::size_t rows = 0;
  for (const Drive& d : fit_drives) {
    rows += d.rows.size();
  }
  std::printf("velest-tyre-fit: %zu fitting drives (%zu rows at 50 Hz), %zu check drives\n", fit_drives.size(), rows,
              check_drives.size());

  const Model before = m;
  std::vector<double> g_fit(fit_drives.size(), 1.0);
  std::vector<double> g_before = g_fit;
  Model b = before;
  fit(b, fit_drives, g_before, false);
  fit(m, fit_drives, g_fit, true);
  // Normalise: the car file describes the median fitting surface.
  std::vector<double> sorted = g_fit;
  std::sort(sorted.begin(), sorted.end());
  const double med = sorted[sorted.size() / 2];
  m.tyre = es::tyre_on_surface(m.tyre, med);
  m.slip = es::slip_map_on_surface(m.slip, med);
  for (double& g : g_fit) {
    g /= med;
  }
  std::printf("fitting drives:\n");
  report("car file, grip per drive", before, fit_drives, g_before);
  report("fitted, grip per drive", m, fit_drives, g_fit);
  for (std::size_t k = 0; k < fit_drives.size(); ++k) {
    std::printf("    grip %.3f  %s\n", g_fit[k], fit_drives[k].path.c_str());
  }
  if (!check_drives.empty()) {
    std::vector<double> gb(check_drives.size(), 1.0), gf(check_drives.size(), 1.0);
    Model cb = before, cf = m;
    fit(cb, check_drives, gb, false);
    fit(cf, check_drives, gf, false);
    std::printf("check drives (not fitted; only their grip is, as the MKF estimates it):\n");
    report("car file", before, check_drives, gb);
    report("fitted", m, check_drives, gf);
    for (std::size_t k = 0; k < check_drives.size(); ++k) {
      std::printf("    grip %.3f  %s\n", gf[k], check_drives[k].path.c_str());
    }
  }
  std::printf(
      "\n[tyre]\nmf_b = %.4g\nmf_c = %.4g\nmf_d = %.4g\nmf_e = %.4g\nlong_mf_b = %.4g\nlong_mf_c = %.4g\n"
      "long_mf_d = %.4g\n",
      m.tyre.mf_b, m.tyre.mf_c, m.tyre.mf_d, m.tyre.mf_e, m.slip.mf_b, m.slip.mf_c, m.slip.mf_d);
  if (!out_path.empty()) {
    std::FILE* f = std::fopen(out_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "velest-tyre-fit: %s: cannot create\n", out_path.c_str());
      return 1;
    }
    std::fprintf(f,
                 "# velest-tyre-fit from %zu drives; these keys go into the car file's [tyre] table\n[tyre]\n"
                 "mf_b = %.4g\nmf_c = %.4g\nmf_d = %.4g\nmf_e = %.4g\nlong_mf_b = %.4g\nlong_mf_c = %.4g\n"
                 "long_mf_d = %.4g\n",
                 fit_drives.size(), m.tyre.mf_b, m.tyre.mf_c, m.tyre.mf_d, m.tyre.mf_e, m.slip.mf_b, m.slip.mf_c,
                 m.slip.mf_d);
    std::fclose(f);
  }
  return 0;
}
