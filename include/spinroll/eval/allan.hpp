// The gyro's Allan deviation (IEEE Std 952, the overlapping estimator): from rate samples
// at a uniform rate, the deviation of averages over a cluster time tau against the next
// one's, on a logarithmic grid of tau. On a log-log plot white rate noise (angle random
// walk, ARW) falls with slope -1/2, sigma(tau) = N / sqrt(tau), and is read as N at
// tau = 1 s; the flat minimum gives the bias instability B = min sigma / sqrt(2 ln 2 / pi);
// a rate random walk K rises with slope +1/2, sigma(tau) = K sqrt(tau / 3).
//
// A spinning log is not still: the spin's own slow variation is no sensor noise. The
// log's gyro is therefore cut into blocks and the longest run of blocks in which the rate
// shows no significant trend (a line fit's slope within 5 of its standard errors) is
// used; a log that is steady throughout is used whole. Library code: no printing.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/io/error.hpp"

namespace spinroll::eval {

/// One point of the curve.
struct AllanPoint {
  double tau_s{0};
  double adev_rad_s{0};
  std::size_t cluster{0};  ///< samples per cluster, m
  /// The estimate's relative 1-sigma uncertainty, 1 / sqrt(2 edf), with the equivalent
  /// degrees of freedom of white rate noise (Howe, Allan and Barnes 1981).
  double relative_sigma{0};
};

/// Overlapping Allan deviation of `rate` (rad/s) sampled at `rate_hz`: cluster sizes from 1
/// to a third of the samples, `points_per_decade` of them a decade (whole numbers, each
/// once). Empty for fewer than 8 samples.
[[nodiscard]] std::vector<AllanPoint> overlapping_allan(const std::vector<double>& rate,
                                                        double rate_hz, int points_per_decade = 10);

/// The noise terms read off a curve.
struct AllanNoise {
  /// Angle random walk, rad/s/sqrt(Hz) (= rad/sqrt(s)): the -1/2 slope line through the
  /// points before the minimum whose local slope is near -1/2 (a precision-weighted mean
  /// of sigma sqrt(tau)), read at tau = 1 s.
  double arw_rad_sqrt_s{0};
  /// Bias instability, rad/s: the curve's minimum over sqrt(2 ln 2 / pi) = 0.664.
  double bias_instability_rad_s{0};
  double min_tau_s{0};  ///< where the minimum lies
  double min_adev_rad_s{0};
  /// The minimum is the curve's last point: the log is too short to show the floor, the
  /// bias instability is at most this.
  bool min_at_end{false};
};

/// The ARW and bias instability of a curve; nothing for an empty curve.
[[nodiscard]] std::optional<AllanNoise> read_noise(const std::vector<AllanPoint>& curve);

/// The steady part of a log's gyro and its Allan deviation.
struct GyroAllan {
  double begin_s{0};  ///< the part of the log used
  double end_s{0};
  bool whole_log{false};       ///< the gyro was steady throughout
  std::size_t samples{0};      ///< gyro samples in the part
  std::size_t log_samples{0};  ///< gyro samples in the log
  double rate_hz{0};           ///< the sample rate used: 1 / the median step
  double mean_rate_rad_s{0};   ///< the part's mean rate (removed; the deviation ignores it)
  std::vector<AllanPoint> curve;
  AllanNoise noise;
};

struct GyroAllanOptions {
  double block_s{0.5};           ///< blocks tested for a trend: this long, at least 64 samples
  std::size_t min_samples{256};  ///< the steady part needs at least this many samples
  int points_per_decade{10};
};

/// Finds the steady part of a gyro's samples (times `t_s`, rates `rate`, in time order) and
/// computes its Allan deviation. Nothing when no steady part has `min_samples`.
[[nodiscard]] std::optional<GyroAllan> gyro_allan(const std::vector<double>& t_s,
                                                  const std::vector<double>& rate,
                                                  const GyroAllanOptions& options = {});

/// Which part of the log the deviation was computed from, for titles and pages: "the
/// whole log (steady throughout), 60 s, 30000 samples at 500 Hz" or "the steady part
/// 12.5-40 s (13750 of the log's 30000 gyro samples at 500 Hz)".
[[nodiscard]] std::string part_text(const GyroAllan& a);
/// "ARW 0.0123 deg/sqrt(h) (3.58e-05 rad/sqrt(s))", in UTF-8 symbols.
[[nodiscard]] std::string arw_text(const AllanNoise& n);
/// "bias instability 4.2 deg/h (2.04e-05 rad/s) at tau = 12 s" ("at most ..., the curve's
/// end" when the minimum is the curve's last point), in UTF-8 symbols.
[[nodiscard]] std::string bias_instability_text(const AllanNoise& n);

/// Reads the gyro_x samples of the log at `log_path` (docs/formats.md section 2) and runs
/// gyro_allan(). `result` is empty when the log's gyro has no steady part long enough.
/// Errors: the log's (invalid data, io), a log without gyro_x (data).
[[nodiscard]] std::optional<io::Error> log_gyro_allan(const std::string& log_path,
                                                      const GyroAllanOptions& options,
                                                      std::optional<GyroAllan>& result);

}  // namespace spinroll::eval
