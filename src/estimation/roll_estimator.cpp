#include "spinroll/estimation/roll_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {

using io::Channel;

namespace {

MagnetometerFusion::Role magnetometer_role(EstimatorMode mode) {
  switch (mode) {
    case EstimatorMode::gyro_only:
      return MagnetometerFusion::Role::first_fix;
    case EstimatorMode::magnetometer_only:
      return MagnetometerFusion::Role::every_sample;
    case EstimatorMode::filter:
      break;
  }
  return MagnetometerFusion::Role::correct;
}

}  // namespace

RollEstimator::RollEstimator(const EstimatorSettings& settings, const Tuning& tuning)
    : settings_(settings),
      tuning_(tuning),
      filter_(tuning.filter),
      magnetometer_(settings.magnetometer.enabled),
      // The baselines use the gyro and the magnetometer alone.
      optical_(settings.optical.enabled && settings.mode == EstimatorMode::filter),
      // With a configured radius only (docs/formats.md section 4): without it the
      // centripetal term cannot be told from gravity.
      accelerometers_(settings.accelerometer.enabled && settings.mode == EstimatorMode::filter &&
                      settings.geometry.accelerometer_radius_m > 0.0),
      gyro_(settings, tuning),
      mag_(settings, tuning, magnetometer_role(settings.mode)),
      light_(settings, tuning),
      acc_(settings, tuning),
      reference_(accelerometers_) {}

bool RollEstimator::process(const io::LogRow& row, EstimateRow& out) {
  ++rows_;
  const bool has_gyro = row.has(Channel::gyro_x);
  const bool has_mag = magnetometer_ && row.has(Channel::mag_y) && row.has(Channel::mag_z);
  double dt = 0.0;

  if (!started_) {
    if (!has_gyro) {
      // Before the first gyro sample only an absolute roll can be kept for the start.
      if (has_mag) mag_.before_start({row.t_s, row[Channel::mag_y], row[Channel::mag_z]});
      return false;
    }
    const GyroErrors<double> e0{settings_.gyro.initial_scale_error,
                                settings_.gyro.initial_bias_rad_s};
    filter_.initialise(0.0, e0, row[Channel::gyro_x]);
    mag_.start(filter_);
    started_ = true;
    last_t_ = row.t_s;
  } else if (has_gyro) {
    // The state moves on gyro rows only; a correction on a row of its own is referred to
    // the state's instant (offset_s), so the gyro is never held over part of its interval.
    dt = row.t_s - last_t_;
    if (gyro_.predict(filter_, {row.t_s, row[Channel::gyro_x]}, dt))
      row_.sources |= io::kGyroSaturated;
    last_t_ = row.t_s;
  }
  ahead_s_ = row.t_s - last_t_ + gyro_.delay_s();
  const FusionView view{filter_, row.t_s, last_t_, ahead_s_, gyro_.psi_rad(), settings_.gate.sigma};

  if (has_mag) {
    row_.mag_sample = true;
    const SourceUpdate u =
        mag_.update({row.t_s, row[Channel::mag_y], row[Channel::mag_z]}, view, reference_);
    if (u.diagnostics) row_.mag = *u.diagnostics;
    if (u.corrected) row_.sources |= io::kSourceMagnetometer;
  }
  if (optical_ && (row.has(Channel::light_1) || row.has(Channel::light_2))) {
    LightSample s;
    s.t_s = row.t_s;
    s.present = {row.has(Channel::light_1), row.has(Channel::light_2)};
    s.value = {s.present[0] ? row[Channel::light_1] : 0.0,
               s.present[1] ? row[Channel::light_2] : 0.0};
    const SourceUpdate u = light_.update(s, view, reference_, gyro_);
    if (u.diagnostics) row_.optical = *u.diagnostics;
    if (u.corrected) row_.sources |= io::kSourceOptical;
  }
  if (accelerometers_ && has_gyro && dt > 0.0) acc_.gyro_step(filter_, dt);
  if (accelerometers_ && row.has(Channel::acc_y) && row.has(Channel::acc_z)) {
    const SourceUpdate u =
        acc_.update({row.t_s, row[Channel::acc_y], row[Channel::acc_z]}, view, reference_);
    if (u.corrected) row_.sources |= io::kSourceAccelerometer;
  }

  if (!has_gyro) return false;
  ++gyro_rows_;
  // The row's estimate: the corrections since the last gyro row, and the state, which is
  // of the gyro's delay before the row's stamp, brought to the stamp by the rate.
  out.t_s = row.t_s;
  out.retimed = row.retimed;
  out.t_text = row.t_text;
  out.t_text_size = row.t_text_size;
  out.sources = row_.sources;
  out.mag_sample = row_.mag_sample;
  out.mag = row_.mag;
  out.optical = row_.optical;
  row_.sources = 0;
  row_.mag_sample = false;
  row_.mag = {};
  row_.optical = {};
  const auto& e = filter_.errors();
  out.rate_rad_s = filter_.rate();
  out.gyro_bias_rad_s = e.bias_rad_s;
  out.gyro_scale_error = e.scale_error;
  const auto& P = filter_.covariance();
  out.gyro_bias_sigma_rad_s =
      std::sqrt(std::max(P(RollFilter<double>::kBias, RollFilter<double>::kBias), 0.0));
  out.gyro_scale_error_sigma =
      std::sqrt(std::max(P(RollFilter<double>::kScale, RollFilter<double>::kScale), 0.0));
  const double gyro_delay_s = gyro_.delay_s();
  if (settings_.mode == EstimatorMode::magnetometer_only) {
    out.roll_rad = mag_.baseline_roll().wrapped();
    out.roll_unwrapped_rad = mag_.baseline_roll().unwrapped();
    out.rate_rad_s = row[Channel::gyro_x];
    out.roll_sigma_rad = mag_.baseline_sigma_rad();
  } else if (gyro_delay_s != 0.0) {
    const double ahead = filter_.rate() * gyro_delay_s;
    out.roll_rad = wrap_pi(filter_.roll() + ahead);
    out.roll_unwrapped_rad = filter_.roll_unwrapped() + ahead;
    out.roll_sigma_rad = std::sqrt(filter_.roll_row_at(gyro_delay_s) * filter_.covariance() *
                                   filter_.roll_row_at(gyro_delay_s).transpose());
  } else {
    out.roll_rad = filter_.roll();
    out.roll_unwrapped_rad = filter_.roll_unwrapped();
    out.roll_sigma_rad = filter_.roll_sigma();
  }
  return true;
}

Tuning RollEstimator::tuning() const {
  Tuning t = tuning_;
  gyro_.report(t);
  mag_.report(t);
  acc_.report(t);
  return t;
}

EstimatorCounts RollEstimator::counts() const {
  EstimatorCounts c;
  static_cast<MagnetometerFusion::Counts&>(c) = mag_.counts();
  static_cast<OpticalFusion::Counts&>(c) = light_.counts();
  static_cast<AccelerometerFusion::Counts&>(c) = acc_.counts();
  static_cast<GyroFusion::Counts&>(c) = gyro_.counts();
  c.rows = rows_;
  c.gyro_rows = gyro_rows_;
  return c;
}

}  // namespace spinroll
