// Properties of the filter core: F and Q against independent numerical computations,
// the Joseph update keeps P symmetric positive definite, gating and guards.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "spinroll/core/roll_filter.hpp"
#include "spinroll/sim/random.hpp"

namespace spinroll {
namespace {

// Continuous error dynamics of docs/filter.md: d_alpha' = (omega dk + db + nu) / (1 + k).
Eigen::Matrix3d continuous_A(double omega, double k) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  A(0, 1) = omega / (1.0 + k);
  A(0, 2) = 1.0 / (1.0 + k);
  return A;
}

Eigen::Matrix3d continuous_noise(const RollFilterSettings<double>& s, double k) {
  const double c = 1.0 / (1.0 + k);
  return Eigen::Vector3d(c * c * s.gyro_noise_psd, s.scale_rw_psd, s.bias_rw_psd).asDiagonal();
}

RollFilterSettings<double> strong_noise() {
  RollFilterSettings<double> s;
  s.gyro_noise_psd = 1e-3;
  s.scale_rw_psd = 1e-4;
  s.bias_rw_psd = 1e-3;
  return s;
}

TEST(RollFilterModel, TransitionIsTheMatrixExponential) {
  for (const double omega : {0.0, 150.0, -80.0, 175.0}) {
    for (const double k : {0.0, -0.05, 0.2}) {
      for (const double dt : {1e-4, 1e-3, 0.02, 0.5}) {
        RollFilter<double> f(strong_noise());
        f.initialise(0.0, GyroErrors<double>{k, 0.01}, 0.0);
        const Eigen::Matrix3d F = f.transition(omega, dt);
        const Eigen::Matrix3d expected = (continuous_A(omega, k) * dt).exp();
        EXPECT_LT((F - expected).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + std::fabs(omega) * dt))
            << "omega " << omega << " k " << k << " dt " << dt;
      }
    }
  }
}

TEST(RollFilterModel, ProcessNoiseMatchesVanLoan) {
  // Van Loan (1978): exp([[-A, Qc], [0, A^T]] dt) = [[., M12], [0, M22]], F = M22^T,
  // Q = F M12: an independent computation of the integral in docs/model.md eq. (10).
  const RollFilterSettings<double> s = strong_noise();
  for (const double omega : {0.0, 150.0, -120.0}) {
    for (const double k : {0.0, -0.05}) {
      for (const double dt : {1e-3, 0.01, 0.3}) {
        RollFilter<double> f(s);
        f.initialise(0.0, GyroErrors<double>{k, 0.0}, 0.0);
        Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
        const Eigen::Matrix3d A = continuous_A(omega, k);
        M.topLeftCorner<3, 3>() = -A * dt;
        M.topRightCorner<3, 3>() = continuous_noise(s, k) * dt;
        M.bottomRightCorner<3, 3>() = A.transpose() * dt;
        const Eigen::Matrix<double, 6, 6> E = M.exp();
        const Eigen::Matrix3d F = E.bottomRightCorner<3, 3>().transpose();
        const Eigen::Matrix3d Q_ref = F * E.topRightCorner<3, 3>();
        const Eigen::Matrix3d Q = f.process_noise(omega, dt);
        const double scale = Q_ref.cwiseAbs().maxCoeff();
        EXPECT_LT((Q - Q_ref).cwiseAbs().maxCoeff(), 1e-9 * scale)
            << "omega " << omega << " dt " << dt << "\nQ\n"
            << Q << "\nVan Loan\n"
            << Q_ref;
        EXPECT_LT((Q - Q.transpose()).cwiseAbs().maxCoeff(), 1e-15 * scale);
      }
    }
  }
}

TEST(RollFilterModel, PredictIntegratesTheCorrectedRateWithTheTrapezoidRule) {
  RollFilter<double> f;
  const GyroErrors<double> e{-0.05, 0.01};
  f.initialise(0.0, e, apply_errors(100.0, e));
  // Rate ramps linearly from 100 to 110 rad/s over 1 s in 1000 irregular steps:
  // the trapezoid rule is exact for a linear rate.
  double t = 0.0;
  sim::Random rng(3);
  while (t < 1.0) {
    const double dt = std::min(1.0 - t, 0.5e-3 + 1e-3 * rng.uniform());
    t += dt;
    f.predict(apply_errors(100.0 + 10.0 * t, e), dt);
  }
  EXPECT_NEAR(f.roll_unwrapped(), 105.0, 1e-9);
  EXPECT_NEAR(f.rate(), 110.0, 1e-12);
}

template <typename T>
class JosephTest : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(JosephTest, Scalars);

// 10^6 predict + update cycles with realistic magnitudes, irregular dt, occasional
// outliers and sparse updates: P stays symmetric and positive definite throughout.
TYPED_TEST(JosephTest, CovarianceStaysSymmetricPositiveDefinite) {
  using T = TypeParam;
  using Mat3 = typename RollFilter<T>::Mat3;
  RollFilterSettings<T> s;
  s.gyro_noise_psd = T(1e-6);
  s.scale_rw_psd = T(1e-12);
  s.bias_rw_psd = T(1e-10);
  RollFilter<T> f(s);
  f.initialise(T(0), GyroErrors<T>{}, T(150));
  sim::Random rng(11);
  double roll_true = 0.0;
  int accepted = 0;
  for (int i = 0; i < 1000000; ++i) {
    const double dt = 1e-3 * (0.5 + rng.uniform());
    const double omega = 150.0 + 25.0 * std::sin(2e-4 * i);
    roll_true += omega * dt;
    f.predict(static_cast<T>(0.95 * omega + 0.01 + 0.03 * rng.gaussian()), static_cast<T>(dt));
    if (i % 3 == 0) {
      const double noise = (i % 9973 == 9972) ? 2.0 : 0.01 * rng.gaussian();  // rare outliers
      const auto d = f.update_roll(static_cast<T>(wrap_pi(roll_true + noise)), T(1e-4), T(5));
      accepted += d.accepted() ? 1 : 0;
    }
    if (i % 997 == 0 || i == 999999) {
      const Mat3& P = f.covariance();
      ASSERT_TRUE(P.allFinite()) << "step " << i;
      ASSERT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), T(0)) << "step " << i;
      // Positive definite: a Cholesky factorisation of P exists (done in double, so that
      // the check itself adds no float rounding).
      const Eigen::Matrix3d Pd = P.template cast<double>();
      Eigen::LLT<Eigen::Matrix3d> llt(Pd);
      ASSERT_EQ(llt.info(), Eigen::Success) << "step " << i << "\n" << Pd;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Pd);
      ASSERT_GT(eig.eigenvalues().minCoeff(), 0.0) << "step " << i << "\n" << Pd;
    }
  }
  EXPECT_GT(accepted, 330000);
  // The filter tracks: the roll error is of the order of its own sigma.
  EXPECT_LT(std::fabs(wrap_pi(static_cast<double>(f.roll()) - wrap_pi(roll_true))),
            6.0 * static_cast<double>(f.roll_sigma()));
  EXPECT_NEAR(static_cast<double>(f.errors().scale_error), -0.05, 2e-3);
}

TEST(RollFilterUpdate, InnovationIsWrappedAcrossPi) {
  RollFilter<double> f;
  f.initialise(0.0, {}, 0.0);
  f.reset_roll(3.1, 1e-4);
  const auto d = f.update_roll(-3.1, 1e-4, 0.0);  // 0.083 rad away across the cut
  ASSERT_TRUE(d.accepted());
  // z = nominal - measured = 3.1 - (-3.1) = 6.2, wrapped: 6.2 - 2 pi.
  EXPECT_NEAR(d.innovation, 6.2 - 2.0 * kPi<double>, 1e-12);
  EXPECT_NEAR(std::fabs(f.roll()), kPi<double>, 0.01);  // halfway, at the cut
}

TEST(RollFilterUpdate, GateRejectsOutliersAndReportsTheRatio) {
  RollFilter<double> f;
  f.initialise(0.0, {}, 0.0);
  f.reset_roll(0.0, 1e-4);
  const auto d = f.update_roll(0.5, 1e-4, 5.0);  // 0.5 rad against sigma 0.014: 35 sigma
  EXPECT_EQ(d.status, UpdateStatus::rejected_gate);
  EXPECT_NEAR(d.innovation_variance, 2e-4, 1e-15);
  EXPECT_NEAR(d.test_ratio, 0.25 / (25.0 * 2e-4), 1e-9);
  EXPECT_EQ(f.roll(), 0.0);  // nothing changed
  const auto ok = f.update_roll(0.01, 1e-4, 5.0);
  EXPECT_EQ(ok.status, UpdateStatus::accepted);
  EXPECT_NEAR(ok.nis(), 1e-4 / 2e-4, 1e-9);
}

TEST(RollFilterUpdate, GuardsNonFiniteInput) {
  RollFilter<double> f;
  f.initialise(0.0, {}, 0.0);
  const auto before = f.covariance();
  EXPECT_EQ(f.update_roll(std::nan(""), 1e-4, 5.0).status, UpdateStatus::rejected_non_finite);
  EXPECT_EQ(f.update_roll(0.1, -1.0, 5.0).status, UpdateStatus::rejected_non_finite);
  EXPECT_EQ(f.update_roll(0.1, INFINITY, 5.0).status, UpdateStatus::rejected_non_finite);
  f.predict(std::nan(""), 1e-3);
  f.predict(100.0, -1e-3);
  EXPECT_EQ(f.covariance(), before);
  EXPECT_EQ(f.roll(), 0.0);
}

TEST(RollFilterUpdate, JosephFormEqualsTheStandardFormForTheOptimalGain) {
  RollFilter<double> f(strong_noise());
  f.initialise(0.2, {}, 150.0);
  for (int i = 0; i < 50; ++i) f.predict(150.0, 1e-3);
  const Eigen::Matrix3d P = f.covariance();
  const double R = 1e-4;
  const Eigen::Vector3d K = P.col(0) / (P(0, 0) + R);
  const Eigen::Matrix3d expected = P - K * P.row(0);  // (I - K H) P
  (void)f.update_roll(0.2, R, 0.0);
  EXPECT_LT((f.covariance() - expected).cwiseAbs().maxCoeff(), 1e-12 * P.cwiseAbs().maxCoeff());
}

TEST(RollFilterSettings, ValidateNamesTheBadValue) {
  RollFilterSettings<double> s;
  EXPECT_FALSE(s.validate());
  s.gyro_noise_psd = -1.0;
  ASSERT_TRUE(s.validate());
  EXPECT_NE(s.validate()->find("gyro_noise_psd"), std::string_view::npos);
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

TEST(RollFilterModel, PredictEqualsTheDenseCovarianceProduct) {
  // predict() uses the structure of F; it must equal F P F^T + Q computed densely.
  RollFilter<double> f(strong_noise());
  f.initialise(0.3, GyroErrors<double>{-0.05, 0.01}, 150.0);
  // A full, correlated P from a few updates.
  for (int i = 0; i < 20; ++i) {
    f.predict(150.0 + i, 1e-3);
    (void)f.update_roll(0.3, 1e-4, 0.0);
  }
  for (const double dt : {1e-4, 1e-3, 0.05}) {
    const Eigen::Matrix3d P = f.covariance();
    const double rate_mid = 0.5 * (f.rate() + correct_rate(160.0, f.errors()));
    const Eigen::Matrix3d F = f.transition(rate_mid, dt);
    const Eigen::Matrix3d expected = F * P * F.transpose() + f.process_noise(rate_mid, dt);
    f.predict(160.0, dt);
    EXPECT_LT((f.covariance() - expected).cwiseAbs().maxCoeff(),
              1e-14 * expected.cwiseAbs().maxCoeff());
    EXPECT_EQ(f.covariance(), f.covariance().transpose());
  }
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

TEST(RollFilterUpdate, StructuredJosephEqualsTheDenseProducts) {
  // update_roll() forms the Joseph products without H's zeros; a generic H = [1, 0, 0]
  // given with a tiny non-zero entry takes the dense path: the two must agree.
  RollFilter<double> a(strong_noise()), b(strong_noise());
  for (auto* f : {&a, &b}) {
    f->initialise(0.2, GyroErrors<double>{-0.05, 0.01}, 150.0);
    for (int i = 0; i < 30; ++i) f->predict(150.0 + i, 1e-3);
  }
  (void)a.update_roll(0.25, 1e-4, 0.0);
  const double z = wrap_pi(b.roll() - 0.25);
  (void)b.update(RollFilter<double>::Row3(1.0, 1e-300, 0.0), z, 1e-4, 0.0);
  EXPECT_LT((a.covariance() - b.covariance()).cwiseAbs().maxCoeff(),
            1e-15 * b.covariance().cwiseAbs().maxCoeff());
  EXPECT_NEAR(a.roll(), b.roll(), 1e-15);
}

}  // namespace
}  // namespace spinroll
