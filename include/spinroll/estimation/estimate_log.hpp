// Runs the estimator over a whole sensor log in constant memory: the first rows are
// held back (bounded) while the noise survey measures the noise levels, then every
// row, held back or not, goes through the filter in order.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/estimation/estimator_counts.hpp"
#include "spinroll/estimation/noise_survey.hpp"
#include "spinroll/estimation/segments.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/error.hpp"
#include "spinroll/io/estimate_file.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/timing/restamp.hpp"

namespace spinroll {

using io::EstimateRow;

/// Feeds a log row to `estimator` (an AnyEstimator, a RollEstimator, a StreamEstimator):
/// true, and `out` filled with the row's time stamp, when the row held a gyro sample.
template <typename Estimator>
bool estimate_row(Estimator& estimator, const io::LogRow& row, EstimateRow& out) {
  if (!estimator.process(io::samples_of(row), out)) return false;
  out.retimed = row.retimed;
  out.t_text = row.t_text;
  out.t_text_size = row.t_text_size;
  return true;
}

/// Receives the estimate rows in input order.
class EstimateSink {
 public:
  virtual ~EstimateSink() = default;
  /// Called once the log's header is read, before any row.
  virtual void begin(const std::vector<std::string>& unknown_columns) { (void)unknown_columns; }
  virtual void row(const EstimateRow& row) = 0;
  /// Whether the sink can take no more rows (its output failed: a reader that went away):
  /// the run then ends after the row it gave, reading no more input.
  [[nodiscard]] virtual bool stopped() const { return false; }
  /// Called every few ten thousand rows read: how many (in all passes over the input), and
  /// the fraction of the work done (negative when the source does not know its size).
  virtual void progress(std::uint64_t rows_read, double fraction_done) {
    (void)rows_read;
    (void)fraction_done;
  }
  /// An observer of the filter's every step (a smoother's recorder), or nullptr.
  virtual RollFilterObserver<double>* filter_observer() { return nullptr; }
};

struct EstimateSummary {
  NoiseLevels measured;
  Tuning tuning;
  EstimatorCounts counts;
  GyroErrors<double> final_errors;
  double final_roll_sigma_rad{0};
  Eigen::Matrix3d final_covariance{Eigen::Matrix3d::Zero()};
  /// What the body did over the log (estimation/segments.hpp; nothing from a stream), and
  /// the segments found beyond the ones kept.
  std::vector<Segment> segments;
  std::size_t segments_dropped{0};
  /// The magnetometer's calibration was fitted on the spinning segments of the held rows
  /// (the picture over all of them was not a clean circle).
  bool mag_calibrated_on_spin{false};
  /// What the restamper found in each stream (nothing with `timing.restamp = "off"`).
  std::optional<timing::RestampResult> restamp;
  /// A step-by-step run's gyro stamps came in bursts (a host's arrival stamps) and were not
  /// rebuilt (StreamEstimator with `timing.restamp = "auto"`, the Python Estimator): every
  /// estimate after that was found is at best inconsistent.
  bool arrival_stamps_not_rebuilt{false};
  /// When that was found, s.
  double arrival_stamps_found_t_s{0};
};

/// Supplies log rows in time order (a file reader, a simulator, a buffer).
class RowSource {
 public:
  virtual ~RowSource() = default;
  /// The next row, `end` after the last, `error` on invalid input (see error()).
  [[nodiscard]] virtual io::ReadStatus next(io::LogRow& row) = 0;
  [[nodiscard]] virtual io::Error error() const { return {}; }
  /// Whether the source has any magnetometer samples at all (from a header, say).
  [[nodiscard]] virtual bool has_magnetometer() const { return true; }
  /// Whether the source has a column for the channel at all (unknown: true).
  [[nodiscard]] virtual bool has_channel(io::Channel c) const {
    (void)c;
    return true;
  }
  /// The input's bytes read so far and its size, for progress (0: not known).
  [[nodiscard]] virtual std::uint64_t bytes_read() const { return 0; }
  [[nodiscard]] virtual std::uint64_t size_bytes() const { return 0; }
  /// Whether the source can start again at its first row (a regular file, a buffer; not a
  /// pipe), and doing so; rewind() is false when it could not.
  [[nodiscard]] virtual bool can_rewind() const { return false; }
  [[nodiscard]] virtual bool rewind() { return false; }
};

/// Estimates the roll of every gyro row the source supplies, in order, at the instants
/// its samples were taken (rebuilt from arrival stamps as `settings.timing` says). Returns
/// the first error of the input (nothing was passed to the sink after it).
[[nodiscard]] std::optional<io::Error> estimate_rows(RowSource& source,
                                                     const EstimatorSettings& settings,
                                                     EstimateSink& sink, EstimateSummary& summary);

/// estimate_rows() over the sensor log at `path`.
[[nodiscard]] std::optional<io::Error> estimate_log(const std::string& path,
                                                    const EstimatorSettings& settings,
                                                    EstimateSink& sink, EstimateSummary& summary);

}  // namespace spinroll
