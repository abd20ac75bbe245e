#pragma once
/// @file
/// Fixed-size Kalman filter building blocks: the linear KF update (Joseph
/// form) and the unscented (UKF) update with non-additive measurement noise,
/// both with chi-square innovation gating. Header-only templates on Eigen
/// fixed-size matrices: no allocation, no exceptions.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "velest/platform/realtime.hpp"

namespace velest::estimation {

template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
template <int R, int C>
using Mat = Eigen::Matrix<double, R, C>;

/// Chi-square quantile at probability 0.999 for 1 and 2 degrees of freedom.
inline constexpr double kChi2_999_1dof = 10.828;
inline constexpr double kChi2_999_2dof = 13.816;

/// What an update did.
enum class UpdateOutcome : std::uint8_t {
  kApplied = 0,
  kGated,     ///< innovation failed the chi-square gate; state untouched
  kSingular,  ///< innovation covariance not positive definite or non-finite; state untouched
};

struct UpdateResult {
  UpdateOutcome outcome{UpdateOutcome::kSingular};
  double nis{0.0};  ///< normalised innovation squared, nu' S^-1 nu
  [[nodiscard]] bool applied() const noexcept { return outcome == UpdateOutcome::kApplied; }
};

/// Makes P exactly symmetric: 0.5 (P + P') element by element. The diagonal is left as it is (0.5 (p + p)
/// is p for every finite p) and each pair of off-diagonal elements gets one mean (+ commutes in IEEE).
template <int N>
VELEST_RT inline void symmetrize(Mat<N, N>& P) noexcept {
  for (int j = 1; j < N; ++j) {
    for (int i = 0; i < j; ++i) {
      const double m = 0.5 * (P(i, j) + P(j, i));
      P(i, j) = m;
      P(j, i) = m;
    }
  }
}

/// The lower Cholesky factor L (A = L L') of a small symmetric positive definite A, in place: A's lower
/// triangle becomes L, its strict upper triangle is left as it was (and never read). The arithmetic is
/// Eigen 3.4's unblocked LLT (LLT.h, the one it runs below 32 x 32): for each column k, the diagonal less the
/// squared norm of row k's first k elements summed left to right, its square root, then each element below
/// less its row's zero-started dot product with row k, divided by that root. So L is Eigen::LLT's bit for
/// bit (test Cholesky.IsEigensLltBitForBit), without the LLT object, its L1 norm and its run-time blocks
/// (the UKF's 5 x 5 factor in 150 instructions instead of 650). False where Eigen reports a numerical
/// issue (a pivot <= 0); A is then partly overwritten.
template <int N>
VELEST_RT inline bool cholesky_in_place(Mat<N, N>& A) noexcept {
  for (int k = 0; k < N; ++k) {
    double x = A(k, k);
    if (k > 0) {
      double s = A(k, 0) * A(k, 0);
      for (int j = 1; j < k; ++j) {
        s += A(k, j) * A(k, j);
      }
      x -= s;
    }
    if (x <= 0.0) {
      return false;
    }
    x = std::sqrt(x);
    A(k, k) = x;
    for (int i = k + 1; i < N; ++i) {
      if (k > 0) {
        double d = 0.0;
        for (int j = 0; j < k; ++j) {
          d += A(i, j) * A(k, j);
        }
        A(i, k) -= d;
      }
      A(i, k) /= x;
    }
  }
  return true;
}

/// The Cholesky factor of an innovation covariance S and the solves with it, S^-1 b and S^-1 B: for a 1 x 1 or
/// 2 x 2 S the operations Eigen 3.4's LLT does (cholesky_in_place; for a vector the forward and backward
/// substitution of its unrolled triangular solver, dividing by each diagonal element; for a matrix those of
/// triangular_solve_matrix, multiplying by each one's reciprocal), so the results are Eigen::LLT's bit for bit
/// (test InnovationFactor.SolvesAreEigensLltBitForBit), without the LLT object, its L1 norm, and the blocking
/// and packing of the matrix solve (a third of a KF update's instructions). A larger S: Eigen::LLT itself.
template <int Nz>
class InnovationFactor {
 public:
  explicit InnovationFactor(const Mat<Nz, Nz>& S) noexcept {
    if constexpr (kSmall) {
      L_ = S;
      ok_ = cholesky_in_place<Nz>(L_);
    } else {
      llt_.compute(S);
      ok_ = llt_.info() == Eigen::Success;
    }
  }
  /// False where S is not positive definite (Eigen's NumericalIssue).
  [[nodiscard]] bool ok() const noexcept { return ok_; }

  /// S^-1 b.
  [[nodiscard]] Vec<Nz> solve(const Vec<Nz>& b) const noexcept {
    if constexpr (Nz == 1) {
      return Vec<1>{(b(0) / L_(0, 0)) / L_(0, 0)};
    } else if constexpr (Nz == 2) {
      const double y0 = b(0) / L_(0, 0);  // L y = b
      const double y1 = (b(1) - L_(1, 0) * y0) / L_(1, 1);
      const double x1 = y1 / L_(1, 1);  // L' x = y
      return Vec<2>{(y0 - L_(1, 0) * x1) / L_(0, 0), x1};
    } else {
      return llt_.solve(b);
    }
  }

  /// S^-1 B for C columns.
  template <int C>
  [[nodiscard]] Mat<Nz, C> solve(const Mat<Nz, C>& B) const noexcept {
    if constexpr (Nz == 1) {
      const double a = 1.0 / L_(0, 0);
      Mat<1, C> X;
      for (int c = 0; c < C; ++c) {
        X(0, c) = (B(0, c) * a) * a;
      }
      return X;
    } else if constexpr (Nz == 2) {
      const double a0 = 1.0 / L_(0, 0);
      const double a1 = 1.0 / L_(1, 1);
      const double l10 = L_(1, 0);
      Mat<2, C> X;
      for (int c = 0; c < C; ++c) {
        const double y0 = B(0, c) * a0;  // L y = b
        double y1 = B(1, c);
        y1 -= y0 * l10;
        y1 *= a1;
        const double x1 = (y1 - 0.0) * a1;  // L' x = y, with Eigen's zero-started dot products
        double d = 0.0;
        d += l10 * x1;
        X(1, c) = x1;
        X(0, c) = (y0 - d) * a0;
      }
      return X;
    } else {
      return llt_.solve(B);
    }
  }

 private:
  static constexpr bool kSmall = Nz <= 2;
  struct None {};
  [[no_unique_address]] std::conditional_t<kSmall, Mat<Nz, Nz>, None> L_{};
  [[no_unique_address]] std::conditional_t<kSmall, None, Eigen::LLT<Mat<Nz, Nz>>> llt_{};
  bool ok_{};
};

namespace detail {
/// The KF update once its innovation nu, innovation covariance S = H P H' + R and H P are known;
/// `times_ht(A)` gives A H' for an Nx x Nx A. kf_update() and kf_update_states() differ only in how they
/// form these.
template <int Nx, int Nz, class TimesHt>
VELEST_RT UpdateResult kf_finish(Vec<Nx>& x, Mat<Nx, Nx>& P, const Vec<Nz>& nu, Mat<Nz, Nz> S, const Mat<Nz, Nx>& HP,
                                 const Mat<Nz, Nz>& R, double gate, const TimesHt& times_ht) noexcept {
  UpdateResult res;
  symmetrize<Nz>(S);
  const InnovationFactor<Nz> chol(S);
  if (!chol.ok() || !nu.allFinite()) {
    return res;
  }
  res.nis = nu.dot(chol.solve(nu));
  if (!std::isfinite(res.nis)) {
    return res;
  }
  if (gate > 0.0 && res.nis > gate) {
    res.outcome = UpdateOutcome::kGated;
    return res;
  }
  // K = P H' S^-1, computed as (S^-1 H P)' since S and P are symmetric.
  const Mat<Nx, Nz> K = chol.solve(HP).transpose();
  x += K * nu;
  // Joseph form (I - K H) P (I - K H)' + K R K', with the product taken through the rank-Nz structure of
  // K H instead of forming I - K H: A P = P - K (H P), then (A P) A' = A P - ((A P) H') K'. The same
  // product (not the expanded P - K S K'), so it keeps the Joseph form's tolerance of a rounded gain, in
  // 100 Nz multiplications instead of the dense products' 250 + 25 Nz for Nx = 5.
  const Mat<Nx, Nx> AP = P - K * HP;
  const Mat<Nx, Nz> APHt = times_ht(AP);
  P = AP - APHt * K.transpose() + K * R * K.transpose();
  symmetrize<Nx>(P);
  res.outcome = UpdateOutcome::kApplied;
  return res;
}
}  // namespace detail

/// Linear KF update of (x, P) with z = H x + v, v ~ N(0, R). `gate` is the
/// chi-square threshold on the NIS (<= 0: no gating). Joseph form keeps P
/// positive semi-definite.
template <int Nx, int Nz>
VELEST_RT UpdateResult kf_update(Vec<Nx>& x, Mat<Nx, Nx>& P, const Mat<Nz, Nx>& H, const Vec<Nz>& z,
                                 const Mat<Nz, Nz>& R, double gate) noexcept {
  const Vec<Nz> nu = z - H * x;
  const Mat<Nz, Nz> S = H * P * H.transpose() + R;
  const Mat<Nz, Nx> HP = H * P;
  return detail::kf_finish<Nx, Nz>(x, P, nu, S, HP, R, gate,
                                   [&H](const Mat<Nx, Nx>& A) noexcept -> Mat<Nx, Nz> { return A * H.transpose(); });
}

/// kf_update() for a measurement of Nz of the states themselves, z = x(idx) + v (H's row k the unit row
/// of state idx[k]; the indices distinct and in [0, Nx)). H x, H P H' and P H' are then selections of x and
/// P: the values kf_update() computes as products with H's zeros (each a sum of one term and exact zeros,
/// for finite x and P), without the multiplications by H (test: KfUpdate.StateUpdateIsTheGeneralUpdateBitForBit).
template <int Nx, int Nz>
VELEST_RT UpdateResult kf_update_states(Vec<Nx>& x, Mat<Nx, Nx>& P,
                                        const std::array<int, static_cast<std::size_t>(Nz)>& idx, const Vec<Nz>& z,
                                        const Mat<Nz, Nz>& R, double gate) noexcept {
  Vec<Nz> nu;
  Mat<Nz, Nz> S;
  Mat<Nz, Nx> HP;
  for (int a = 0; a < Nz; ++a) {
    const int ia = idx[static_cast<std::size_t>(a)];
    nu(a) = z(a) - x(ia);
    HP.row(a) = P.row(ia);
    for (int b = 0; b < Nz; ++b) {
      S(a, b) = P(ia, idx[static_cast<std::size_t>(b)]) + R(a, b);
    }
  }
  return detail::kf_finish<Nx, Nz>(x, P, nu, S, HP, R, gate, [&idx](const Mat<Nx, Nx>& A) noexcept {
    Mat<Nx, Nz> APHt;
    for (int b = 0; b < Nz; ++b) {
      APHt.col(b) = A.col(idx[static_cast<std::size_t>(b)]);
    }
    return APHt;
  });
}

/// Scaled unscented transform parameters (Wan and van der Merwe).
struct UnscentedParams {
  double alpha{1.0};
  double beta{2.0};
  double kappa{0.0};
};

/// A measurement for ukf_update() that evaluates all sigma points in one call,
/// `void fn(const Mat<Nx + Nn, 2 (Nx + Nn) + 1>& X, Mat<Nz, 2 (Nx + Nn) + 1>& Z)` (column i of Z the
/// measurement of column i of X, noexcept), for a measurement whose points can share or overlap work.
template <class F>
struct SigmaBatch {
  F fn;
};
template <class F>
SigmaBatch(F) -> SigmaBatch<F>;
template <class T>
inline constexpr bool kIsSigmaBatch = false;
template <class F>
inline constexpr bool kIsSigmaBatch<SigmaBatch<F>> = true;

/// UKF update with a measurement z = h(x, n) + v, where n ~ N(0, Qn) is
/// non-additive measurement noise (entering h non-linearly) and v ~ N(0, R)
/// additive noise. Sigma points are drawn over the augmented vector [x; n]
/// (dimension Nx + Nn, 2 (Nx + Nn) + 1 points). Nn may be 0.
/// `h` is callable as `Vec<Nz> h(const Vec<Nx>& x, const Vec<Nn>& n)`, or is a SigmaBatch (all sigma points
/// in one call); it must be noexcept.
template <int Nx, int Nn, int Nz, class MeasFn>
VELEST_RT UpdateResult ukf_update(Vec<Nx>& x, Mat<Nx, Nx>& P, const Mat<Nn, Nn>& Qn, const Vec<Nz>& z,
                                  const Mat<Nz, Nz>& R, MeasFn&& h, const UnscentedParams& up, double gate) noexcept {
  constexpr int Na = Nx + Nn;
  constexpr int Ns = 2 * Na + 1;
  UpdateResult res;

  const double n = static_cast<double>(Na);
  const double lambda = up.alpha * up.alpha * (n + up.kappa) - n;
  const double c = n + lambda;
  if (!(c > 0.0)) {
    return res;
  }
  // The augmented covariance c [P 0; 0 Qn] has the Cholesky factor [chol(c P) 0; 0 chol(c Qn)]: two
  // factorisations of Nx and Nn instead of one of Na (a third of the operations for 5 + 3), the same
  // factor (the zero blocks are exact zeros in either).
  Mat<Nx, Nx> chol_x = c * P;
  if (!cholesky_in_place<Nx>(chol_x)) {
    return res;
  }
  Mat<Na, Na> L = Mat<Na, Na>::Zero();
  L.template topLeftCorner<Nx, Nx>() = chol_x.template triangularView<Eigen::Lower>();
  if constexpr (Nn > 0) {
    Mat<Nn, Nn> chol_n = c * Qn;
    if (!cholesky_in_place<Nn>(chol_n)) {
      return res;
    }
    L.template bottomRightCorner<Nn, Nn>() = chol_n.template triangularView<Eigen::Lower>();
  }
  const double wm0 = lambda / c;
  const double wc0 = wm0 + (1.0 - up.alpha * up.alpha + up.beta);
  const double wi = 0.5 / c;

  Vec<Na> xa = Vec<Na>::Zero();
  xa.template head<Nx>() = x;
  Mat<Na, Ns> X;
  X.col(0) = xa;
  for (int i = 0; i < Na; ++i) {
    X.col(1 + i) = xa + L.col(i);
    X.col(1 + Na + i) = xa - L.col(i);
  }
  Mat<Nz, Ns> Z;
  if constexpr (kIsSigmaBatch<std::remove_cvref_t<MeasFn>>) {
    h.fn(std::as_const(X), Z);  // all sigma points at once
  } else {
    for (int i = 0; i < Ns; ++i) {
      const Vec<Nx> xs = X.col(i).template head<Nx>();
      Vec<Nn> ns;
      if constexpr (Nn > 0) {
        ns = X.col(i).template tail<Nn>();
      }
      Z.col(i) = h(xs, ns);
    }
  }
  if (!Z.allFinite()) {
    return res;
  }
  Vec<Nz> zhat = wm0 * Z.col(0);
  for (int i = 1; i < Ns; ++i) {
    zhat += wi * Z.col(i);
  }
  Mat<Nz, Nz> S = R;
  Mat<Nx, Nz> Pxz = Mat<Nx, Nz>::Zero();
  for (int i = 0; i < Ns; ++i) {
    const double w = (i == 0) ? wc0 : wi;
    const Vec<Nz> dz = Z.col(i) - zhat;
    const Vec<Nx> dx = X.col(i).template head<Nx>() - x;
    S += w * dz * dz.transpose();
    Pxz += w * dx * dz.transpose();
  }
  symmetrize<Nz>(S);
  const InnovationFactor<Nz> chol(S);
  const Vec<Nz> nu = z - zhat;
  if (!chol.ok() || !nu.allFinite()) {
    return res;
  }
  res.nis = nu.dot(chol.solve(nu));
  if (!std::isfinite(res.nis)) {
    return res;
  }
  if (gate > 0.0 && res.nis > gate) {
    res.outcome = UpdateOutcome::kGated;
    return res;
  }
  const Mat<Nz, Nx> PzxT = Pxz.transpose();
  const Mat<Nx, Nz> K = chol.solve(PzxT).transpose();
  x += K * nu;
  P -= K * S * K.transpose();
  symmetrize<Nx>(P);
  res.outcome = UpdateOutcome::kApplied;
  return res;
}

}  // namespace velest::estimation
