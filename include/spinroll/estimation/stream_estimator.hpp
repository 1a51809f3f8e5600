// The roll estimator for a stream: every row goes through the filter as it arrives, with
// nothing held back for a noise survey and no second pass over the input. The noise levels
// are the configured ones or the defaults; what the estimator refines as it runs (the
// magnetometer's calibration, its delay against the optical roll) it refines here too.
// Behind `spinroll estimate --stream` and the Python package's step-by-step Estimator.
#pragma once

#include <array>
#include <cstddef>
#include <optional>

#include "spinroll/estimation/any_estimator.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/settings.hpp"

namespace spinroll {

/// The tuning a stream starts with: the configured noise levels or the defaults, the
/// configured magnetometer calibration (identity when none) and delay. Nothing measured.
[[nodiscard]] Tuning stream_tuning(const EstimatorSettings& settings);

/// Whether a stream's gyro stamps are a host's arrival stamps, decided online by the
/// restamper's rule (timing/restamp.hpp) over the first `detect_s` of the stream: most
/// steps shorter than a quarter of the mean step and some longer than twice it. At most
/// kMaxSteps steps are kept (the window is shorter at rates above kMaxSteps / detect_s).
class BurstCheck {
 public:
  static constexpr std::size_t kMaxSteps = 4096;
  explicit BurstCheck(double detect_s = 2.0) : detect_s_(detect_s) {}
  /// A gyro row's stamp; true once, when the stream is found bursty.
  bool add(double t_s);
  [[nodiscard]] bool decided() const noexcept { return decided_; }
  [[nodiscard]] bool bursty() const noexcept { return bursty_; }

 private:
  void decide();
  double detect_s_;
  bool started_{false}, decided_{false}, bursty_{false};
  double first_t_{0}, last_t_{0};
  std::array<float, kMaxSteps> steps_{};
  std::size_t n_{0};
};

class StreamEstimator {
 public:
  explicit StreamEstimator(const EstimatorSettings& settings) : settings_(settings) {}

  /// Feeds one row of samples in time order; true and `out` filled when the row holds a
  /// gyro sample (estimate_row() feeds a log row).
  /// The filter is made at the first row: without a configured field strength, the
  /// magnetometer's expected field is that of its first sample (when the first row has one).
  bool process(const SampleRow& row, RollEstimate& out);

  /// Whether the first row has been processed: the estimator is made then (the one of
  /// the settings' mode and scalar, AnyEstimator).
  [[nodiscard]] bool started() const noexcept { return estimator_.has_value(); }
  /// The tuning, with what the sources measured so far (RollEstimator::tuning()).
  [[nodiscard]] Tuning tuning() const;
  [[nodiscard]] const EstimatorSettings& settings() const noexcept { return settings_; }
  /// The summary so far (the counts and final values of the rows processed).
  [[nodiscard]] EstimateSummary summary() const;

 private:
  EstimatorSettings settings_;
  Tuning tuning_{stream_tuning(settings_)};
  std::optional<AnyEstimator> estimator_;
  // Arrival stamps, when the settings leave the instants to be decided ("auto").
  BurstCheck bursts_{settings_.timing.detect_s};
  bool arrival_stamps_{false};
  double arrival_found_t_s_{0};
};

/// Estimates every gyro row of the source as soon as it is read, in order (see
/// StreamEstimator). Returns the first error of the input (nothing was passed to the sink
/// for the row with the error; the rows before it were).
[[nodiscard]] std::optional<io::Error> estimate_stream(RowSource& source,
                                                       const EstimatorSettings& settings,
                                                       EstimateSink& sink,
                                                       EstimateSummary& summary);

/// estimate_stream() over the sensor log at `path` (a file, a FIFO, /dev/stdin).
[[nodiscard]] std::optional<io::Error> estimate_log_stream(const std::string& path,
                                                           const EstimatorSettings& settings,
                                                           EstimateSink& sink,
                                                           EstimateSummary& summary);

}  // namespace spinroll
