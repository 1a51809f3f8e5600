#include "spinroll/sources/magnetometer/fusion.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace spinroll {
namespace {

// One sample in this many goes into the windowed refinement.
constexpr std::uint64_t kRefineStride = 8;

// An innovation whose variance is more than this many times the measurement's is mostly
// the state's uncertainty: not a measure of the sensor's correlation.
constexpr double kOwnVarianceShare = 100.0;

template <typename T, typename U, std::size_t N>
std::array<T, N> cast_array(const std::array<U, N>& a) noexcept {
  std::array<T, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = static_cast<T>(a[i]);
  return out;
}

// 1 / sqrt|det W| of a calibration's soft iron: the normalisation of a fit around it.
template <typename T>
double inverse_root_determinant(const MagCalibration2D<T>& cal) noexcept {
  const auto w = cast_array<double>(cal.soft_iron);
  const double det = w[0] * w[3] - w[1] * w[2];
  return 1.0 / std::sqrt(std::fabs(det));
}

}  // namespace

template <typename T>
MagnetometerFusion<T>::MagnetometerFusion(const EstimatorSettings& settings, const Tuning& tuning,
                                          Role role)
    : settings_(settings.magnetometer),
      reacquire_after_s_(static_cast<T>(settings.gate.reacquire_after_s)),
      role_(role),
      usable_(tuning.mag_usable),
      noise_sigma_(static_cast<T>(tuning.mag_sigma)),
      delay_s_(static_cast<T>(tuning.mag_delay_s)),
      delay_sigma_s_(tuning.mag_delay_sigma_s) {
  typename MagnetometerSource<T>::Settings ms;
  ms.calibration.offset = cast_array<T>(tuning.mag_calibration.offset);
  ms.calibration.soft_iron = cast_array<T>(tuning.mag_calibration.soft_iron);
  ms.variance_scale = static_cast<T>(tuning.mag_variance_scale);
  ms.disturbance_fraction = static_cast<T>(settings.magnetometer.disturbance_fraction);
  ms.noise_sigma = static_cast<T>(tuning.mag_sigma);
  ms.field_strength = static_cast<T>(tuning.mag_field_strength);
  ms.min_field_fraction = static_cast<T>(settings.magnetometer.min_field_fraction);
  mag_ = MagnetometerSource<T>(ms);
}

template <typename T>
void MagnetometerFusion<T>::before_start(const MagSample& sample) {
  ++counts_.mag_samples;
  const auto m = mag_.measure(static_cast<T>(sample.y), static_cast<T>(sample.z));
  if (m.status == MagSampleStatus::ok && usable_) pending_ = m.measurement;
}

template <typename T>
void MagnetometerFusion<T>::start(RollFilter<T>& filter) {
  if (!pending_) return;
  filter.reset_roll(pending_->roll_rad, pending_->variance_rad2);
  absolute_set_ = true;
}

template <typename T>
SourceUpdate<T> MagnetometerFusion<T>::update(const MagSample& sample, const FusionView<T>& view,
                                              RollReference& reference) {
  ++counts_.mag_samples;
  if (!usable_) return {};  // the calibration picture said: do not use it
  // The same sample several times in a row (both axes to the bit): a stuck sensor or a
  // logger repeating its last value; noise never does that.
  repeats_ = sample.y == last_y_ && sample.z == last_z_ ? repeats_ + 1 : 0;
  if (repeats_ == 0) repeat_since_t_ = sample.t_s;
  last_y_ = sample.y;
  last_z_ = sample.z;
  if (repeats_ >= kStuckRun &&
      std::fabs(static_cast<double>(view.filter.rate())) * (sample.t_s - repeat_since_t_) >
          kStuckTurnRad) {
    ++counts_.mag_stuck;
    reacquisition_.clear();
    return {};
  }
  const auto measured = mag_.measure(static_cast<T>(sample.y), static_cast<T>(sample.z));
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
  RollMeasurement<T> m = measured.measurement;
  m.roll_rad = wrap_pi(m.roll_rad + zero_rad_);
  RollFilter<T>& filter = view.filter;
  if (aligning_ > 0) {
    // After a fresh calibration: the new zero is where the filter's roll is.
    const T d = wrap_pi(view.roll_at(view.offset_s(delay_s_)) - m.roll_rad);
    align_.add(static_cast<double>(d));
    if (--aligning_ == 0) zero_rad_ = wrap_pi(zero_rad_ + static_cast<T>(align_.mean_rad()));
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
  const T at_state = wrap_pi(m.roll_rad - filter.rate() * view.offset_s(delay_s_));
  reference.absolute_sample(sample.t_s, static_cast<double>(at_state),
                            static_cast<double>(filter.roll()));
  if (reference.optical_holds(sample.t_s))
    refine_delay(sample.t_s, wrap_pi(view.roll_at(view.ahead_s) - m.roll_rad), filter.rate());
  const T variance = m.variance_rad2 * correlation_.scale();
  const auto d = view.delayed_roll_update(m.roll_rad, variance, delay_s_);
  // The innovations' correlation is the sensor's: not of one inside a gyro gap (the rate's
  // unknown course over it), nor, after a gap, of one whose variance is mostly the roll's
  // own (the roll just taken back), which measure the state's error rather than the
  // sensor's. (The start of a run, whose innovations are the prior's too, is left as it
  // always was: its blocks are soon forgotten.)
  if (std::isfinite(d.innovation) && d.innovation_variance > T(0) &&
      view.extrapolation_variance == T(0) &&
      !(view.after_gyro_gap &&
        d.innovation_variance > static_cast<T>(kOwnVarianceShare) * variance))
    correlation_.add(d);
  if (d.accepted()) {
    ++counts_.mag_accepted;
    reference.magnetometer_corrected();
    reacquisition_.clear();
    return {d, true};
  }
  ++counts_.mag_rejected;
  if (d.status != UpdateStatus::rejected_gate || !(reacquire_after_s_ > T(0))) return {d, false};
  // Lost lock, or a field turned for good? Re-acquire when the magnetometer has disagreed
  // with the filter for a while, steadily (a disturbance makes the disagreement wander).
  if (reacquisition_.rejected(sample.t_s, d.innovation, m.variance_rad2, reacquire_after_s_)) {
    filter.reset_roll(wrap_pi(m.roll_rad - filter.rate() * view.offset_s(delay_s_)),
                      m.variance_rad2);
    ++counts_.reacquisitions;
  }
  return {d, false};
}

template <typename T>
void MagnetometerFusion<T>::refine_delay(double t_s, T residual_rad, T rate_rad_s) {
  // With the filter's roll held by the optical source (light sensors see the source
  // without an anti-alias filter), the magnetometer's residual against it is its delay
  // times the rate plus a constant: r = roll - roll_mag = w d + c. The slope of r on w
  // over a window measures d; the filter, pulled a little by the magnetometer itself,
  // makes each measurement fall short by that pull, and the next one, made with the
  // delay compensated, closes the gap (a fixed-point iteration).
  // The tracker's residual is the sensor's minus the reference's: -r.
  if (!delay_tracker_.add_sample(t_s, static_cast<double>(rate_rad_s),
                                 -static_cast<double>(residual_rad)))
    return;
  if (!settings_.delay_s) {
    if (const auto e = delay_tracker_.delay()) {
      delay_s_ = static_cast<T>(e->delay_s);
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
  const double c =
      -delay_tracker_.mean_residual() - static_cast<double>(delay_s_) * delay_tracker_.mean_rate();
  zero_rad_ = static_cast<T>(wrap_pi(static_cast<double>(zero_rad_) + c));
  delay_tracker_.shift_residuals(-c);
}

template <typename T>
void MagnetometerFusion<T>::refine_calibration(const MagSample& sample) {
  if (settings_.calibration != MagnetometerSettings::Calibration::automatic ||
      !(settings_.refine_every_s > 0.0))
    return;
  const auto& cal = mag_.settings().calibration;
  if (!refine_started_) {
    refine_started_ = true;
    refinement_.set_normalisation(static_cast<double>(cal.offset[0]),
                                  static_cast<double>(cal.offset[1]),
                                  inverse_root_determinant(cal));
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
  s.calibration.offset = cast_array<T>(fit.calibration->offset);
  s.calibration.soft_iron = cast_array<T>(fit.calibration->soft_iron);
  s.field_strength = mag_.field_strength();
  mag_ = MagnetometerSource<T>(s);
  ++counts_.mag_refinements;
}

template <typename T>
void MagnetometerFusion<T>::follow_disturbance(const MagSample& sample) {
  const double after = settings_.recalibrate_after_s;
  if (!(after > 0.0)) return;
  const auto& cal = mag_.settings().calibration;
  if (!disturbed_) {
    disturbed_ = true;
    disturbed_since_ = sample.t_s;
    // Normalise around the old centre with the old field strength (raw units).
    recalibration_.set_normalisation(static_cast<double>(cal.offset[0]),
                                     static_cast<double>(cal.offset[1]),
                                     inverse_root_determinant(cal));
  }
  // Keep the most recent samples only: the field may have settled after a transition.
  recalibration_.decay(1.0 - 1.0 / 4096.0);
  recalibration_.add(sample.y, sample.z);
  if (sample.t_s - disturbed_since_ < after) return;
  const auto fit = recalibration_.fit();
  if (!fit.calibration || recalibration_.coverage() < 0.9) return;
  // The field changed for good: calibrate afresh and align the new zero.
  auto ms = mag_.settings();
  ms.calibration.offset = cast_array<T>(fit.calibration->offset);
  ms.calibration.soft_iron = cast_array<T>(fit.calibration->soft_iron);
  ms.field_strength = T(1);
  mag_ = MagnetometerSource<T>(ms);
  ++counts_.mag_recalibrations;
  refine_started_ = false;
  disturbed_ = false;
  aligning_ = 256;
  align_ = {};
  zero_rad_ = T(0);
}

template <typename T>
void MagnetometerFusion<T>::report(Tuning& tuning) const {
  if (!delay_refined_) return;
  tuning.mag_delay_s = static_cast<double>(delay_s_);
  tuning.mag_delay_sigma_s = delay_sigma_s_;
  tuning.mag_delay_source = TuningSource::measured;
  tuning.mag_delay_refined = true;
}

template class MagnetometerFusion<float>;
template class MagnetometerFusion<double>;

}  // namespace spinroll
