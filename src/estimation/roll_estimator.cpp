#include "spinroll/estimation/roll_estimator.hpp"

namespace spinroll {
namespace {

// The roll's variance growth while the body is handled (rad^2/s): a radian in a second, so
// that the roll is "lost" (sigma over pi / 3) after about a second without the spin.
constexpr double kHandlingRollPsd = 1.0;

}  // namespace

template <typename T>
BasicRollEstimator<T>::BasicRollEstimator(const EstimatorSettings& settings, const Tuning& tuning)
    : tuning_(tuning),
      line_(settings, tuning, true),
      magnetometer_(settings.magnetometer.enabled),
      optical_(settings.optical.enabled),
      // With a configured radius only (docs/formats.md section 4): without it the
      // centripetal term cannot be told from gravity.
      accelerometers_(settings.accelerometer.enabled &&
                      settings.geometry.accelerometer_radius_m > 0.0),
      mag_(settings, tuning, MagnetometerRole::correct),
      light_(settings, tuning),
      acc_(settings, tuning),
      reference_(accelerometers_) {}

template <typename T>
bool BasicRollEstimator<T>::process(const SampleRow& row, RollEstimate& out) {
  if (tuning_.mag_while_spinning && row.has_gyro) {
    Segment closed;
    (void)blocks_.add(row.t_s, row.gyro_rad_s, closed);
  }
  const bool spinning = blocks_.last_kind() == SegmentKind::spinning;
  const bool has_mag = magnetometer_ && row.has_mag && (!tuning_.mag_while_spinning || spinning);
  if (magnetometer_ && row.has_mag && !has_mag) ++mag_outside_spin_;
  if (!advance_from_magnetometer(line_, mag_, row, has_mag)) return false;
  // Handled or at rest, the body may turn about any axis: the gyro's axial rate is then no
  // measure of the roll (the twist about the spin axis), and nothing else corrects it.
  if (tuning_.mag_while_spinning && !spinning && row.has_gyro && line_.step_s() > T(0))
    line_.filter().add_roll_variance(
        static_cast<T>(kHandlingRollPsd * static_cast<double>(line_.step_s())));
  const FusionView<T> view = line_.view(row);
  if (has_mag) {
    line_.magnetometer_sample();
    line_.record(mag_.update(row.mag(), view, reference_), kSourceMagnetometer, &RollEstimate::mag);
  }
  if (optical_ && row.has_any_light())
    line_.record(light_.update(row.light_sample(), view, reference_, line_.gyro()), kSourceOptical,
                 &RollEstimate::optical);
  if (accelerometers_ && row.has_gyro && line_.step_s() > T(0))
    acc_.gyro_step(line_.filter(), line_.step_s());
  if (accelerometers_ && row.has_acc)
    line_.record(acc_.update(row.acc(), view, reference_), kSourceAccelerometer);

  if (!row.has_gyro) return false;
  line_.estimate(row, out);
  return true;
}

template <typename T>
Tuning BasicRollEstimator<T>::tuning() const {
  Tuning t = tuning_;
  line_.gyro().report(t);
  mag_.report(t);
  acc_.report(t);
  return t;
}

template <typename T>
EstimatorCounts BasicRollEstimator<T>::counts() const {
  EstimatorCounts c;
  static_cast<TimeLineCounts&>(c) = line_.counts();
  static_cast<MagnetometerCounts&>(c) = mag_.counts();
  c.mag_outside_spin = mag_outside_spin_;
  static_cast<OpticalCounts&>(c) = light_.counts();
  static_cast<AccelerometerCounts&>(c) = acc_.counts();
  return c;
}

template class BasicRollEstimator<float>;
template class BasicRollEstimator<double>;

}  // namespace spinroll
