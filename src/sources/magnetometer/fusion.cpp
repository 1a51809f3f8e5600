#include "spinroll/sources/magnetometer/fusion.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {
namespace {

// One sample in this many goes into the windowed refinement.
constexpr std::uint64_t kRefineStride = 8;

}  // namespace

MagnetometerFusion::MagnetometerFusion(const EstimatorSettings& settings, const Tuning& tuning,
                                       Role role)
    : settings_(settings.magnetometer),
      reacquire_after_s_(settings.gate.reacquire_after_s),
      role_(role),
      usable_(tuning.mag_usable),
      noise_sigma_(tuning.mag_sigma),
      delay_s_(tuning.mag_delay_s),
      delay_sigma_s_(tuning.mag_delay_sigma_s) {
  MagnetometerSource<double>::Settings ms;
  ms.calibration = tuning.mag_calibration;
  ms.variance_scale = tuning.mag_variance_scale;
  ms.disturbance_fraction = settings.magnetometer.disturbance_fraction;
  ms.noise_sigma = tuning.mag_sigma;
  ms.field_strength = tuning.mag_field_strength;
  ms.min_field_fraction = settings.magnetometer.min_field_fraction;
  mag_ = MagnetometerSource<double>(ms);
}

void MagnetometerFusion::before_start(const MagSample& sample) {
  ++counts_.mag_samples;
  const auto m = mag_.measure(sample.y, sample.z);
  if (m.status == MagSampleStatus::ok && usable_) pending_ = m.measurement;
}

void MagnetometerFusion::start(RollFilter<double>& filter) {
  if (!pending_) return;
  filter.reset_roll(pending_->roll_rad, pending_->variance_rad2);
  absolute_set_ = true;
}

SourceUpdate MagnetometerFusion::update(const MagSample& sample, const FusionView& view,
                                        RollReference& reference) {
  ++counts_.mag_samples;
  if (!usable_) return {};  // the calibration picture said: do not use it
  const auto measured = mag_.measure(sample.y, sample.z);
  if (measured.status != MagSampleStatus::ok) {
    // A weak or disturbed field: the gyro, with the latest bias and scale factor,
    // carries the roll until the field is steady again.
    ++(measured.status == MagSampleStatus::weak ? counts_.mag_weak : counts_.mag_disturbed);
    reacquisition_.clear();
    if (measured.status == MagSampleStatus::disturbed) follow_disturbance(sample);
    return {};
  }
  disturbed_ = false;
  refine_calibration(sample);
  RollMeasurement<double> m = measured.measurement;
  m.roll_rad = wrap_pi(m.roll_rad + zero_rad_);
  RollFilter<double>& filter = view.filter;
  if (aligning_ > 0) {
    // After a fresh calibration: the new zero is where the filter's roll is.
    const double d = wrap_pi(view.roll_at(view.offset_s(delay_s_)) - m.roll_rad);
    align_.add(d);
    if (--aligning_ == 0) zero_rad_ = wrap_pi(zero_rad_ + align_.mean_rad());
    return {};
  }
  switch (role_) {
    case Role::first_fix:
      if (!absolute_set_) {
        filter.reset_roll(m.roll_rad, m.variance_rad2);
        absolute_set_ = true;
      }
      return {};
    case Role::every_sample:
      // The filter, reset to every sample, carries the gyro's prediction between
      // samples; that follows the magnetometer roll across revolutions.
      filter.reset_roll(m.roll_rad, m.variance_rad2);
      roll_ = filter.roll_angle();
      return {};
    case Role::correct:
      break;
  }
  // The sample's roll brought to the state's instant (its delay and its row's offset).
  const double at_state = wrap_pi(m.roll_rad - filter.rate() * view.offset_s(delay_s_));
  reference.absolute_sample(sample.t_s, at_state, filter.roll());
  if (reference.optical_holds(sample.t_s))
    refine_delay(sample.t_s, wrap_pi(view.roll_at(view.ahead_s) - m.roll_rad), filter.rate());
  const auto d =
      view.delayed_roll_update(m.roll_rad, m.variance_rad2 * correlation_.scale(), delay_s_);
  if (std::isfinite(d.innovation) && d.innovation_variance > 0.0) correlation_.add(d);
  if (d.accepted()) {
    ++counts_.mag_accepted;
    reference.magnetometer_corrected();
    reacquisition_.clear();
    return {d, true};
  }
  ++counts_.mag_rejected;
  if (d.status != UpdateStatus::rejected_gate || !(reacquire_after_s_ > 0.0)) return {d, false};
  // Lost lock, or a field turned for good? Re-acquire when the magnetometer has disagreed
  // with the filter for a while, steadily (a disturbance makes the disagreement wander).
  if (reacquisition_.rejected(sample.t_s, d.innovation, m.variance_rad2, reacquire_after_s_)) {
    filter.reset_roll(wrap_pi(m.roll_rad - filter.rate() * view.offset_s(delay_s_)),
                      m.variance_rad2);
    ++counts_.reacquisitions;
  }
  return {d, false};
}

void MagnetometerFusion::refine_delay(double t_s, double residual_rad, double rate_rad_s) {
  // With the filter's roll held by the optical source (light sensors see the source
  // without an anti-alias filter), the magnetometer's residual against it is its delay
  // times the rate plus a constant: r = roll - roll_mag = w d + c. The slope of r on w
  // over a window measures d; the filter, pulled a little by the magnetometer itself,
  // makes each measurement fall short by that pull, and the next one, made with the
  // delay compensated, closes the gap (a fixed-point iteration).
  // The tracker's residual is the sensor's minus the reference's: -r.
  if (!delay_tracker_.add_sample(t_s, rate_rad_s, -residual_rad)) return;
  if (!settings_.delay_s) {
    if (const auto e = delay_tracker_.delay()) {
      delay_s_ = e->delay_s;
      delay_sigma_s_ = e->sigma_s;
      delay_refined_ = true;
      ++counts_.mag_delay_refinements;
    }
  }
  // What is left at the mean rate is the magnetometer zero's offset from the optical
  // roll's. The light source is fixed where the field is not always (a motor's field
  // moves the magnetometer's zero with its current, a calibration refit moves it a
  // little): while the optical source corrects the filter the magnetometer follows its
  // zero, and adds what it knows of the roll between the optical corrections and of
  // the rate. The window's residuals move with the zero, so the next solution does not
  // count the same offset again.
  const double c = -delay_tracker_.mean_residual() - delay_s_ * delay_tracker_.mean_rate();
  zero_rad_ = wrap_pi(zero_rad_ + c);
  delay_tracker_.shift_residuals(-c);
}

void MagnetometerFusion::refine_calibration(const MagSample& sample) {
  if (settings_.calibration != MagnetometerSettings::Calibration::automatic ||
      !(settings_.refine_every_s > 0.0))
    return;
  const auto& cal = mag_.settings().calibration;
  if (!refine_started_) {
    refine_started_ = true;
    const double det = cal.soft_iron[0] * cal.soft_iron[3] - cal.soft_iron[1] * cal.soft_iron[2];
    refinement_.set_normalisation(cal.offset[0], cal.offset[1], 1.0 / std::sqrt(std::fabs(det)));
    refine_last_t_ = sample.t_s;
    refine_next_t_ = sample.t_s + settings_.refine_every_s;
  }
  // An exponential window of refine_window_s over the samples' times, of one sample in
  // kRefineStride: plenty for a fit, and a small cost per row.
  if (++refine_count_ % kRefineStride == 0) {
    refinement_.decay(std::exp(-(sample.t_s - refine_last_t_) / settings_.refine_window_s));
    refine_last_t_ = sample.t_s;
    refinement_.add(sample.y, sample.z);
  }
  if (sample.t_s < refine_next_t_) return;
  refine_next_t_ = sample.t_s + settings_.refine_every_s;
  const auto fit = refinement_.fit();
  if (!fit.calibration || refinement_.coverage() < 0.9 || fit.calibration->axis_ratio() > 2.0)
    return;
  auto s = mag_.settings();
  s.calibration.offset = fit.calibration->offset;
  s.calibration.soft_iron = fit.calibration->soft_iron;
  s.field_strength = mag_.field_strength();
  mag_ = MagnetometerSource<double>(s);
  ++counts_.mag_refinements;
}

void MagnetometerFusion::follow_disturbance(const MagSample& sample) {
  const double after = settings_.recalibrate_after_s;
  if (!(after > 0.0)) return;
  const auto& cal = mag_.settings().calibration;
  if (!disturbed_) {
    disturbed_ = true;
    disturbed_since_ = sample.t_s;
    // Normalise around the old centre with the old field strength (raw units).
    const double det = cal.soft_iron[0] * cal.soft_iron[3] - cal.soft_iron[1] * cal.soft_iron[2];
    recalibration_.set_normalisation(cal.offset[0], cal.offset[1], 1.0 / std::sqrt(std::fabs(det)));
  }
  // Keep the most recent samples only: the field may have settled after a transition.
  recalibration_.decay(1.0 - 1.0 / 4096.0);
  recalibration_.add(sample.y, sample.z);
  if (sample.t_s - disturbed_since_ < after) return;
  const auto fit = recalibration_.fit();
  if (!fit.calibration || recalibration_.coverage() < 0.9) return;
  // The field changed for good: calibrate afresh and align the new zero.
  auto ms = mag_.settings();
  ms.calibration.offset = fit.calibration->offset;
  ms.calibration.soft_iron = fit.calibration->soft_iron;
  ms.field_strength = 1.0;
  mag_ = MagnetometerSource<double>(ms);
  ++counts_.mag_recalibrations;
  refine_started_ = false;
  disturbed_ = false;
  aligning_ = 256;
  align_ = {};
  zero_rad_ = 0.0;
}

void MagnetometerFusion::report(Tuning& tuning) const {
  if (!delay_refined_) return;
  tuning.mag_delay_s = delay_s_;
  tuning.mag_delay_sigma_s = delay_sigma_s_;
  tuning.mag_delay_source = TuningSource::measured;
  tuning.mag_delay_refined = true;
}

}  // namespace spinroll
