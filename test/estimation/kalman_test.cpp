// The generic KF and UKF updates: closed forms, the UKF's reduction to the KF
// on linear measurements, the UKF's moments against Monte Carlo, gating, the update of measured states
// against the general update.
#include "velest/estimation/kalman.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>

#include <array>
#include <cmath>
#include <cstddef>
#include <random>

namespace ve = velest::estimation;
using ve::Mat;
using ve::Vec;

namespace {

Mat<4, 4> random_spd(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Mat<4, 4> A;
  for (int i = 0; i < 16; ++i) {
    A(i) = n(rng);
  }
  return A * A.transpose() + 0.5 * Mat<4, 4>::Identity();
}

}  // namespace

TEST(KfUpdate, MatchesClosedFormScalarCase) {
  Vec<1> x;
  x << 1.0;
  Mat<1, 1> P;
  P << 4.0;
  Mat<1, 1> H;
  H << 1.0;
  Vec<1> z;
  z << 3.0;
  Mat<1, 1> R;
  R << 1.0;
  const ve::UpdateResult r = ve::kf_update<1, 1>(x, P, H, z, R, 0.0);
  ASSERT_TRUE(r.applied());
  EXPECT_NEAR(x(0), 1.0 + 4.0 / 5.0 * 2.0, 1e-12);
  EXPECT_NEAR(P(0, 0), 4.0 * 1.0 / 5.0, 1e-12);
  EXPECT_NEAR(r.nis, 4.0 / 5.0, 1e-12);
}

TEST(UkfUpdate, ReducesToKfOnLinearMeasurement) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Vec<4> x0;
    Mat<2, 4> H;
    Vec<2> z;
    for (int i = 0; i < 4; ++i) {
      x0(i) = n(rng);
    }
    for (int i = 0; i < 8; ++i) {
      H(i) = n(rng);
    }
    z << n(rng), n(rng);
    const Mat<4, 4> P0 = random_spd(rng);
    Mat<2, 2> R;
    R << 0.5, 0.1, 0.1, 0.3;

    Vec<4> xk = x0;
    Mat<4, 4> Pk = P0;
    ASSERT_TRUE((ve::kf_update<4, 2>(xk, Pk, H, z, R, 0.0).applied()));

    Vec<4> xu = x0;
    Mat<4, 4> Pu = P0;
    const Mat<0, 0> Q0;
    auto h = [&H](const Vec<4>& xs, const Vec<0>&) noexcept -> Vec<2> { return H * xs; };
    for (const double alpha : {1.0, 0.5, 1e-3}) {
      xu = x0;
      Pu = P0;
      const ve::UpdateResult r =
          ve::ukf_update<4, 0, 2>(xu, Pu, Q0, z, R, h, ve::UnscentedParams{alpha, 2.0, 0.0}, 0.0);
      ASSERT_TRUE(r.applied());
      EXPECT_LT((xu - xk).norm(), 1e-8 * (1.0 + xk.norm())) << "alpha " << alpha;
      EXPECT_LT((Pu - Pk).norm(), 1e-8 * (1.0 + Pk.norm())) << "alpha " << alpha;
    }

    // Noise entering linearly, z = H x + G n: the UKF equals a KF with R + G Qn G'.
    Mat<2, 3> G;
    for (int i = 0; i < 6; ++i) {
      G(i) = n(rng);
    }
    Mat<3, 3> Qn = Mat<3, 3>::Identity() * 0.2;
    Qn(0, 1) = Qn(1, 0) = 0.05;
    auto hn = [&H, &G](const Vec<4>& xs, const Vec<3>& ns) noexcept -> Vec<2> { return H * xs + G * ns; };
    xu = x0;
    Pu = P0;
    ASSERT_TRUE((ve::ukf_update<4, 3, 2>(xu, Pu, Qn, z, R, hn, ve::UnscentedParams{}, 0.0).applied()));
    xk = x0;
    Pk = P0;
    const Mat<2, 2> Rg = R + G * Qn * G.transpose();
    ASSERT_TRUE((ve::kf_update<4, 2>(xk, Pk, H, z, Rg, 0.0).applied()));
    EXPECT_LT((xu - xk).norm(), 1e-8 * (1.0 + xk.norm()));
    EXPECT_LT((Pu - Pk).norm(), 1e-8 * (1.0 + Pk.norm()));
  }
}

TEST(UkfUpdate, InnovationMomentsMatchMonteCarloOnNonlinearMeasurement) {
  // h(x, n) = [x0 cos(x1 + n0), x0 sin(x1 + n0)] * (1 + n1): the shape of the wheel measurement.
  Vec<2> x;
  x << 10.0, 0.3;
  Mat<2, 2> P;
  P << 0.04, 0.001, 0.001, 0.0025;
  Mat<2, 2> Qn = Mat<2, 2>::Zero();
  Qn(0, 0) = 0.01 * 0.01;
  Qn(1, 1) = 0.02 * 0.02;
  auto h = [](const Vec<2>& xs, const Vec<2>& ns) noexcept -> Vec<2> {
    Vec<2> y;
    y << xs(0) * std::cos(xs(1) + ns(0)) * (1.0 + ns(1)), xs(0) * std::sin(xs(1) + ns(0)) * (1.0 + ns(1));
    return y;
  };
  // Monte Carlo moments of y.
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::LLT<Mat<2, 2>> L(P);
  const Mat<2, 2> Lm = L.matrixL();
  constexpr int kN = 400000;
  Vec<2> mean = Vec<2>::Zero();
  Mat<2, 2> cov = Mat<2, 2>::Zero();
  Mat<2, 2> cross = Mat<2, 2>::Zero();
  std::vector<Vec<2>> ys(kN), xs(kN);
  for (int i = 0; i < kN; ++i) {
    Vec<2> e;
    e << n(rng), n(rng);
    xs[static_cast<std::size_t>(i)] = x + Lm * e;
    Vec<2> ns;
    ns << 0.01 * n(rng), 0.02 * n(rng);
    ys[static_cast<std::size_t>(i)] = h(xs[static_cast<std::size_t>(i)], ns);
    mean += ys[static_cast<std::size_t>(i)];
  }
  mean /= kN;
  for (int i = 0; i < kN; ++i) {
    const Vec<2> dy = ys[static_cast<std::size_t>(i)] - mean;
    cov += dy * dy.transpose();
    cross += (xs[static_cast<std::size_t>(i)] - x) * dy.transpose();
  }
  cov /= kN;
  cross /= kN;
  // The UKF's gain and posterior from those moments: K = Pxy Pyy^-1 (R = small).
  Mat<2, 2> R = Mat<2, 2>::Identity() * 1e-4;
  const Mat<2, 2> S = cov + R;
  const Mat<2, 2> K = S.llt().solve(cross.transpose()).transpose();
  Vec<2> z;
  z << 9.7, 3.4;
  const Vec<2> x_mc = x + K * (z - mean);
  const Mat<2, 2> P_mc = P - K * S * K.transpose();

  Vec<2> xu = x;
  Mat<2, 2> Pu = P;
  ASSERT_TRUE((ve::ukf_update<2, 2, 2>(xu, Pu, Qn, z, R, h, ve::UnscentedParams{}, 0.0).applied()));
  EXPECT_NEAR(xu(0), x_mc(0), 0.01);
  EXPECT_NEAR(xu(1), x_mc(1), 0.002);
  EXPECT_NEAR(Pu(0, 0), P_mc(0, 0), 0.05 * P_mc(0, 0));
  EXPECT_NEAR(Pu(1, 1), P_mc(1, 1), 0.05 * P_mc(1, 1) + 1e-7);
}

TEST(Gating, RejectsOutlierWithoutTouchingState) {
  Vec<2> x;
  x << 1.0, 2.0;
  Mat<2, 2> P = Mat<2, 2>::Identity() * 0.01;
  Mat<1, 2> H;
  H << 1.0, 0.0;
  Vec<1> z;
  z << 5.0;
  Mat<1, 1> R;
  R << 0.01;
  const Vec<2> x0 = x;
  const Mat<2, 2> P0 = P;
  const ve::UpdateResult r = ve::kf_update<2, 1>(x, P, H, z, R, ve::kChi2_999_1dof);
  EXPECT_EQ(r.outcome, ve::UpdateOutcome::kGated);
  EXPECT_NEAR(r.nis, 16.0 / 0.02, 1e-9);
  EXPECT_EQ(x, x0);
  EXPECT_EQ(P, P0);

  auto h = [](const Vec<2>& xs, const Vec<0>&) noexcept -> Vec<1> { return xs.head<1>(); };
  const ve::UpdateResult u =
      ve::ukf_update<2, 0, 1>(x, P, Mat<0, 0>{}, z, R, h, ve::UnscentedParams{}, ve::kChi2_999_1dof);
  EXPECT_EQ(u.outcome, ve::UpdateOutcome::kGated);
  EXPECT_EQ(x, x0);
}

TEST(KfUpdate, NonFiniteMeasurementIsRefused) {
  Vec<2> x = Vec<2>::Zero();
  Mat<2, 2> P = Mat<2, 2>::Identity();
  Mat<1, 2> H;
  H << 1.0, 0.0;
  Vec<1> z;
  z << std::nan("");
  Mat<1, 1> R;
  R << 1.0;
  EXPECT_EQ((ve::kf_update<2, 1>(x, P, H, z, R, 0.0).outcome), ve::UpdateOutcome::kSingular);
  EXPECT_TRUE(x.allFinite());
  EXPECT_TRUE(P.allFinite());
}

namespace {

// kf_update_states() on the states idx against kf_update() with H's unit rows, on random (x, P, z, R):
// every bit of x, P and the NIS equal, and the same outcome (some innovations gated).
template <int Nz>
void expect_state_update_is_general_update(const std::array<int, static_cast<std::size_t>(Nz)>& idx, int seed) {
  std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    Mat<5, 5> A;
    for (int i = 0; i < 25; ++i) {
      A(i) = n(rng);
    }
    const Mat<5, 5> P0 = A * A.transpose() + 0.1 * Mat<5, 5>::Identity();
    Vec<5> x0;
    for (int i = 0; i < 5; ++i) {
      x0(i) = 10.0 * n(rng);
    }
    Mat<Nz, 5> H = Mat<Nz, 5>::Zero();
    Vec<Nz> z;
    Mat<Nz, Nz> R = Mat<Nz, Nz>::Zero();
    for (int k = 0; k < Nz; ++k) {
      const int i = idx[static_cast<std::size_t>(k)];
      H(k, i) = 1.0;
      z(k) = x0(i) + 3.0 * n(rng);
      R(k, k) = std::exp(n(rng));
    }
    const double gate = trial % 2 == 0 ? 0.0 : 6.0;
    Vec<5> xg = x0;
    Mat<5, 5> Pg = P0;
    Vec<5> xs = x0;
    Mat<5, 5> Ps = P0;
    const ve::UpdateResult rg = ve::kf_update<5, Nz>(xg, Pg, H, z, R, gate);
    const ve::UpdateResult rs = ve::kf_update_states<5, Nz>(xs, Ps, idx, z, R, gate);
    ASSERT_EQ(rg.outcome, rs.outcome) << "trial " << trial;
    ASSERT_EQ(rg.nis, rs.nis) << "trial " << trial;
    for (int i = 0; i < 5; ++i) {
      ASSERT_EQ(xg(i), xs(i)) << "trial " << trial << " x(" << i << ")";
    }
    for (int i = 0; i < 25; ++i) {
      ASSERT_EQ(Pg(i), Ps(i)) << "trial " << trial << " P(" << i << ")";
    }
  }
}

}  // namespace

TEST(KfUpdate, StateUpdateIsTheGeneralUpdateBitForBit) {
  expect_state_update_is_general_update<1>({2}, 1);
  expect_state_update_is_general_update<1>({1}, 2);
  expect_state_update_is_general_update<2>({3, 4}, 3);
  expect_state_update_is_general_update<2>({0, 1}, 4);
  expect_state_update_is_general_update<3>({2, 3, 4}, 5);
}

TEST(Symmetrize, EachPairGetsItsMeanAndTheDiagonalStays) {
  Mat<3, 3> P;
  P << 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0;
  ve::symmetrize<3>(P);
  Mat<3, 3> want;
  want << 1.0, 3.0, 5.0, 3.0, 5.0, 7.0, 5.0, 7.0, 9.0;
  EXPECT_EQ(P, want);
}

namespace {

// A random symmetric positive definite N x N matrix with eigenvalues spread over `decades` decades.
template <int N>
Mat<N, N> random_spd_n(std::mt19937& rng, double decades) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-decades, 0.0);
  Mat<N, N> G;
  for (int i = 0; i < N * N; ++i) {
    G(i) = n(rng);
  }
  const Eigen::HouseholderQR<Mat<N, N>> qr(G);
  const Mat<N, N> Q = qr.householderQ();
  Vec<N> d;
  for (int i = 0; i < N; ++i) {
    d(i) = std::pow(10.0, u(rng));
  }
  return Q * d.asDiagonal() * Q.transpose();
}

template <int N>
void expect_cholesky_is_eigen_llt(std::mt19937& rng, double decades) {
  const Mat<N, N> A = random_spd_n<N>(rng, decades);
  const Eigen::LLT<Mat<N, N>> llt(A);
  Mat<N, N> L = A;
  ASSERT_EQ(ve::cholesky_in_place<N>(L), llt.info() == Eigen::Success);
  const Mat<N, N> got = L.template triangularView<Eigen::Lower>();
  const Mat<N, N> want = llt.matrixL();
  for (int i = 0; i < N * N; ++i) {
    ASSERT_EQ(std::signbit(got(i)), std::signbit(want(i))) << "N = " << N << ", element " << i;
    ASSERT_EQ(got(i), want(i)) << "N = " << N << ", element " << i;
  }
  for (int j = 1; j < N; ++j) {  // the strict upper triangle is left as it was
    for (int i = 0; i < j; ++i) {
      ASSERT_EQ(L(i, j), A(i, j));
    }
  }
}

}  // namespace

// The UKF's factorisations are Eigen::LLT's, bit for bit, on well and badly conditioned matrices of every
// size the filters use; a matrix that is not positive definite fails as Eigen's does.
TEST(Cholesky, IsEigensLltBitForBit) {
  std::mt19937 rng(20261223);
  for (int t = 0; t < 2000; ++t) {
    const double decades = t % 4 == 0 ? 12.0 : 3.0;
    expect_cholesky_is_eigen_llt<1>(rng, decades);
    expect_cholesky_is_eigen_llt<2>(rng, decades);
    expect_cholesky_is_eigen_llt<3>(rng, decades);
    expect_cholesky_is_eigen_llt<4>(rng, decades);
    expect_cholesky_is_eigen_llt<5>(rng, decades);
  }
  Mat<3, 3> indefinite;
  indefinite << 1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0;
  const Eigen::LLT<Mat<3, 3>> eigen_llt(indefinite);
  EXPECT_EQ(eigen_llt.info(), Eigen::NumericalIssue);
  EXPECT_FALSE(ve::cholesky_in_place<3>(indefinite));
  Mat<2, 2> zero = Mat<2, 2>::Zero();
  EXPECT_FALSE(ve::cholesky_in_place<2>(zero));
}

namespace {

template <int Nz, int C>
void expect_factor_is_eigen_llt(std::mt19937& rng, double decades) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Mat<Nz, Nz> S = random_spd_n<Nz>(rng, decades);
  Vec<Nz> b;
  Mat<Nz, C> B;
  for (int i = 0; i < Nz; ++i) {
    b(i) = n(rng);
  }
  for (int i = 0; i < Nz * C; ++i) {
    B(i) = n(rng);
  }
  const Eigen::LLT<Mat<Nz, Nz>> llt(S);
  const ve::InnovationFactor<Nz> chol(S);
  ASSERT_EQ(chol.ok(), llt.info() == Eigen::Success);
  const Vec<Nz> x = chol.solve(b);
  const Vec<Nz> want_x = llt.solve(b);
  const Mat<Nz, C> X = chol.solve(B);
  const Mat<Nz, C> want_X = llt.solve(B);
  for (int i = 0; i < Nz; ++i) {
    ASSERT_EQ(x(i), want_x(i)) << "Nz = " << Nz << ", vector element " << i;
  }
  for (int i = 0; i < Nz * C; ++i) {
    ASSERT_EQ(X(i), want_X(i)) << "Nz = " << Nz << ", matrix element " << i;
  }
  ASSERT_EQ(b.dot(x), b.dot(want_x));
}

}  // namespace

// The KF and UKF updates' innovation solves (the NIS's S^-1 nu, the gain's S^-1 H P) are Eigen::LLT's bit
// for bit, for every size of S, well or badly conditioned; a singular S fails as Eigen's does.
TEST(InnovationFactor, SolvesAreEigensLltBitForBit) {
  std::mt19937 rng(1223);
  for (int t = 0; t < 3000; ++t) {
    const double decades = t % 3 == 0 ? 10.0 : 2.0;
    expect_factor_is_eigen_llt<1, 5>(rng, decades);
    expect_factor_is_eigen_llt<2, 5>(rng, decades);
    expect_factor_is_eigen_llt<2, 1>(rng, decades);
    expect_factor_is_eigen_llt<3, 5>(rng, decades);
  }
  EXPECT_FALSE(ve::InnovationFactor<1>(Mat<1, 1>::Zero()).ok());
  EXPECT_FALSE(ve::InnovationFactor<2>(Mat<2, 2>::Zero()).ok());
  EXPECT_FALSE(ve::InnovationFactor<3>(Mat<3, 3>::Zero()).ok());
  EXPECT_TRUE(ve::InnovationFactor<2>(Mat<2, 2>::Identity()).ok());
}
