// The measurement rows the sources build (a roll of another instant than the state's: the
// delayed roll and the optical event; the centripetal rate), checked by perturbation: the
// row times an error state must be the measurement's error computed from the gyro model
// with those errors, to first order.
#include <gtest/gtest.h>

#include <cmath>

#include "spinroll/core/gyro_model.hpp"
#include "spinroll/core/measurements.hpp"
#include "spinroll/core/roll_filter.hpp"

namespace spinroll {
namespace {

using Filter = RollFilter<double>;

struct ErrorState {
  double d_alpha, dk, db;  // estimate minus truth for the roll, truth minus estimate for k, b
};

// A filter that has estimated the errors `estimated` on a gyro reading `gyro_rad_s`.
Filter filter_at(double roll_rad, const GyroErrors<double>& estimated, double gyro_rad_s) {
  RollFilterSettings<double> s;
  s.gyro_noise_psd = 1e-6;
  Filter f(s);
  f.initialise(roll_rad, estimated, gyro_rad_s);
  return f;
}

GyroErrors<double> truth_of(const GyroErrors<double>& estimated, const ErrorState& x) {
  return {estimated.scale_error + x.dk, estimated.bias_rad_s + x.db};
}

// Estimated minus true roll at `offset_s` from the state's instant, both propagated over
// the offset by their own corrected rates of the same gyro reading.
double roll_error_at(const Filter& f, double gyro_rad_s, const ErrorState& x, double offset_s) {
  const double rate_true = correct_rate(gyro_rad_s, truth_of(f.errors(), x));
  const double roll_true = f.roll() - x.d_alpha;
  return (f.roll() + f.rate() * offset_s) - (roll_true + rate_true * offset_s);
}

double rate_error(const Filter& f, double gyro_rad_s, const ErrorState& x) {
  return f.rate() - correct_rate(gyro_rad_s, truth_of(f.errors(), x));
}

double times(const Filter::Row3& H, const ErrorState& x) {
  return H(0) * x.d_alpha + H(1) * x.dk + H(2) * x.db;
}

// The first-order residual of a row shrinks with the square of the perturbation: halving
// the error state quarters it. `error(x)` is the measurement's exact error, `row` its H.
template <typename Error>
void expect_first_order(const Filter::Row3& H, Error error, const ErrorState& x, const char* what) {
  const auto scaled = [&](double s) { return ErrorState{s * x.d_alpha, s * x.dk, s * x.db}; };
  const double r1 = std::fabs(error(scaled(1.0)) - times(H, scaled(1.0)));
  const double r2 = std::fabs(error(scaled(0.5)) - times(H, scaled(0.5)));
  const double magnitude = std::fabs(times(H, x));
  ASSERT_GT(magnitude, 0.0) << what;
  // Linear to a part in 100 at this size of error ...
  EXPECT_LT(r1, 1e-2 * magnitude) << what;
  // ... and what is left is of second order (a row off by a constant factor would leave
  // a first-order residual, halving with the state, not quartering).
  if (r1 > 1e-15) {
    EXPECT_NEAR(r2 / r1, 0.25, 0.02) << what;
  }
}

TEST(MeasurementRows, RollOfAnotherInstantByPerturbation) {
  const ErrorState x{1e-3, 2e-4, 3e-4};
  for (const double gyro : {150.0, -120.0, 40.0}) {
    for (const GyroErrors<double> e :
         {GyroErrors<double>{0.0, 0.0}, GyroErrors<double>{-0.05, 0.3}, {0.2, -0.1}}) {
      const Filter f = filter_at(0.4, e, gyro);
      // After the state (a correction on a row of its own between gyro rows) and before
      // it (a delayed sensor, an optical peak located in the past).
      for (const double offset : {2e-3, -1.5e-3, -0.02, 0.0}) {
        const auto error = [&](const ErrorState& s) { return roll_error_at(f, gyro, s, offset); };
        expect_first_order(f.roll_row_at(offset), error, x, "roll_row_at");
      }
    }
  }
}

TEST(MeasurementRows, RateByPerturbation) {
  const ErrorState x{1e-3, 2e-4, 3e-4};
  for (const double gyro : {150.0, -120.0, 40.0}) {
    for (const GyroErrors<double> e : {GyroErrors<double>{0.0, 0.0}, {-0.05, 0.3}, {0.2, -0.1}}) {
      const Filter f = filter_at(0.0, e, gyro);
      const auto error = [&](const ErrorState& s) { return rate_error(f, gyro, s); };
      expect_first_order(f.rate_row(f.rate()), error, x, "rate_row");
      // The roll does not enter a rate measurement.
      EXPECT_EQ(f.rate_row(f.rate())(0), 0.0);
    }
  }
}

TEST(MeasurementRows, DelayedRollUpdateUsesTheRowOfItsInstant) {
  // A measurement of the instant offset_s from the state, equal to the filter's own roll
  // there, has no innovation; the update's innovation variance is H P H' + R with the
  // row of that instant and R grown by the gyro noise over the offset.
  for (const double offset : {-3e-3, 4e-3}) {
    Filter f = filter_at(0.2, {-0.02, 0.05}, 150.0);
    const Filter::Row3 H = f.roll_row_at(offset);
    const double HPHt = H * f.covariance() * H.transpose();
    const double c = 1.0 / (1.0 + f.errors().scale_error);
    const double R = 1e-4 + f.settings().gyro_noise_psd * c * c * std::fabs(offset);
    const double measured = roll_at(f, offset);
    const auto d = delayed_roll_update(f, offset, measured, 1e-4, 0.0);
    EXPECT_NEAR(d.innovation, 0.0, 1e-12);
    EXPECT_NEAR(d.innovation_variance, HPHt + R, 1e-12 * (HPHt + R));
  }
}

}  // namespace
}  // namespace spinroll
