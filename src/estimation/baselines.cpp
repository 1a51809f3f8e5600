#include "spinroll/estimation/baselines.hpp"

namespace spinroll {

template <typename T, bool kEverySample>
BasicBaselineEstimator<T, kEverySample>::BasicBaselineEstimator(const EstimatorSettings& settings,
                                                                const Tuning& tuning)
    : tuning_(tuning),
      // The gyro's samples integrated as they are: no hold carried by other sources.
      line_(settings, tuning, false),
      magnetometer_(settings.magnetometer.enabled),
      mag_(settings, tuning,
           kEverySample ? MagnetometerRole::every_sample : MagnetometerRole::first_fix) {}

template <typename T, bool kEverySample>
bool BasicBaselineEstimator<T, kEverySample>::process(const SampleRow& row, RollEstimate& out) {
  const bool has_mag = magnetometer_ && row.has_mag;
  if (!advance_from_magnetometer(line_, mag_, row, has_mag)) return false;
  if (has_mag) {
    line_.magnetometer_sample();
    line_.record(mag_.update(row.mag(), line_.view(row), reference_), kSourceMagnetometer,
                 &RollEstimate::mag);
  }
  if (!row.has_gyro) return false;
  line_.estimate(row, out);
  if constexpr (kEverySample) {
    // The magnetometer's roll of its latest sample, and the gyro's rate as it is.
    out.roll_rad = static_cast<double>(mag_.baseline_roll().wrapped());
    out.roll_unwrapped_rad = mag_.baseline_roll().unwrapped();
    out.rate_rad_s = row.gyro_rad_s;
    out.roll_sigma_rad = static_cast<double>(mag_.baseline_sigma_rad());
  }
  return true;
}

template <typename T, bool kEverySample>
Tuning BasicBaselineEstimator<T, kEverySample>::tuning() const {
  Tuning t = tuning_;
  line_.gyro().report(t);
  mag_.report(t);
  return t;
}

template <typename T, bool kEverySample>
EstimatorCounts BasicBaselineEstimator<T, kEverySample>::counts() const {
  EstimatorCounts c;
  static_cast<TimeLineCounts&>(c) = line_.counts();
  static_cast<MagnetometerCounts&>(c) = mag_.counts();
  return c;
}

template class BasicBaselineEstimator<float, false>;
template class BasicBaselineEstimator<double, false>;
template class BasicBaselineEstimator<float, true>;
template class BasicBaselineEstimator<double, true>;

}  // namespace spinroll
