// The data behind the figures of `spinroll plot`: the signals of a sensor log (the seed
// paper's Fig. 2) and an estimate against the truth (its Fig. 3). Files are read in
// streaming passes (the time span first, then the curves), so memory stays constant
// whatever the log length apart from the curves themselves: whole-run curves are
// decimated to a point budget, zoom-window curves keep full resolution up to a larger one.
// Plain values only; the report library draws them (report/figures.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/core/health.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::eval {

/// A closed time interval [begin_s, end_s].
struct TimeWindow {
  double begin_s{0};
  double end_s{0};

  [[nodiscard]] double length_s() const noexcept { return end_s - begin_s; }
  [[nodiscard]] bool contains(double t_s) const noexcept { return t_s >= begin_s && t_s <= end_s; }
  [[nodiscard]] bool overlaps(const TimeWindow& other) const noexcept {
    return begin_s <= other.end_s && other.begin_s <= end_s;
  }
};

/// One curve: samples in time order.
struct Series {
  std::vector<double> t_s;
  std::vector<double> value;

  [[nodiscard]] std::size_t size() const noexcept { return t_s.size(); }
  [[nodiscard]] bool empty() const noexcept { return t_s.empty(); }
};

/// Reduces a curve streamed in time order to at most `max_points` points. The window is
/// cut into max_points / 2 equal time bins and each bin keeps its smallest and its largest
/// sample, in time order: every extreme survives and a line through the points traces the
/// curve's envelope (a min/max decimation). A bin with one or two samples keeps them, so a
/// curve with no more samples than bins comes out unchanged. Samples outside the window
/// are dropped. Memory: the output only.
class EnvelopeDecimator {
 public:
  EnvelopeDecimator(TimeWindow window, std::size_t max_points) noexcept;

  /// Adds a sample; `t_s` must not decrease from one call to the next.
  void add(double t_s, double value);
  /// The decimated curve; the decimator starts empty again afterwards.
  [[nodiscard]] Series finish();

 private:
  void flush_bin();

  TimeWindow window_;
  std::size_t bins_;
  double bins_per_s_;
  Series out_;
  std::size_t bin_{0};
  std::size_t count_{0};  // samples in the current bin
  double min_t_{0}, min_v_{0}, max_t_{0}, max_v_{0};
};

/// What the figures read and how much of it they keep.
struct PlotOptions {
  std::size_t max_points{4000};        ///< per whole-run curve
  std::size_t max_zoom_points{20000};  ///< per zoom-window curve (full resolution below this)
  /// The zoom window; without it, `zoom_revolutions` at the median spin rate (|rate_true|,
  /// else |gyro_x|), from `zoom_start_s` after the log's first time stamp (the start of the
  /// log when the run is shorter), or 0.1 s when the log has no rate.
  std::optional<TimeWindow> zoom;
  double zoom_revolutions{3.0};
  double zoom_start_s{1.0};  ///< signals figure; the estimate figure starts at `settle_s`
  /// Estimate figure: errors are summarised from the log's first time stamp plus this on,
  /// as `spinroll evaluate --settle` scores them.
  double settle_s{10.0};
  /// Encoder counts per revolution (the complex-sensor figure's encoder edges).
  int encoder_counts_per_rev{24};
};

/// The default zoom window of PlotOptions::zoom: `revolutions` at `rate_rad_s` (0.1 s
/// when there is no usable rate), from `start_s` after the run's start, inside the run.
[[nodiscard]] TimeWindow default_zoom(const TimeWindow& run, double start_s,
                                      std::optional<double> rate_rad_s, double revolutions);

/// The seed paper's Fig. 2: a sensor log's signals. A curve is empty when the log has no
/// such column (or no sample of it in the window).
struct SignalsFigure {
  TimeWindow run;   ///< the log's first to last time stamp
  TimeWindow zoom;  ///< the window of the zoomed curves
  std::optional<double> median_rate_rad_s;
  std::size_t rows{0};
  std::vector<std::string> unknown_columns;  ///< header names that are not contract columns

  // Whole run, decimated (rad/s).
  Series gyro_x_rad_s, rate_true_rad_s;
  // Zoom window, in the log's units.
  Series mag_x, mag_y, mag_z;
  Series acc_y_m_s2, acc_z_m_s2;
  Series light_1, light_2;
  Series encoder_counts;
};

/// Reads `log_path` (docs/formats.md section 2) for the signals figure. A log with none of the
/// columns the figure shows is invalid data.
[[nodiscard]] std::optional<io::Error> read_signals_figure(const std::string& log_path,
                                                           const PlotOptions& options,
                                                           SignalsFigure& figure);

/// Roll error after the settling time (estimate minus truth, wrapped, not offset-removed:
/// `raw_rms_deg` and `raw_max_deg` of `spinroll evaluate`).
struct ErrorSummary {
  std::size_t samples{0};
  double rms_deg{0};
  double max_abs_deg{0};
};

/// The seed paper's Fig. 3: an estimate (docs/formats.md section 3) against the log it was
/// made from. Without `roll_true` in the log the truth and error curves stay empty.
/// A stretch of an estimate whose rows were not all `ok`: the worst state of its rows.
struct HealthSpan {
  double begin_s{0};
  double end_s{0};
  Health state{Health::ok};
};

/// The estimate's health over the run as at most `bins` spans of equal length, each the
/// worst state of the rows in it, neighbours of one state joined; only the spans that are
/// not `ok`.
class HealthBands {
 public:
  HealthBands(const TimeWindow& run, std::size_t bins);
  void add(double t_s, Health h);
  [[nodiscard]] std::vector<HealthSpan> finish() const;

 private:
  TimeWindow run_;
  std::vector<std::uint8_t> worst_;  // per bin, 0xff: no row
};

struct EstimateFigure {
  TimeWindow run;           ///< first to last time stamp of the log and the estimate
  TimeWindow zoom;          ///< the window of the roll curves
  double settle_time_s{0};  ///< the log's first time stamp plus PlotOptions::settle_s
  std::optional<double> median_rate_rad_s;
  bool has_truth{false};                     ///< the log has roll_true
  bool has_baseline{false};                  ///< a baseline was given and scored against the truth
  std::vector<std::string> unknown_columns;  ///< of the log

  // Zoom window, degrees wrapped to (-180, 180].
  Series roll_true_deg;  ///< truth
  Series roll_mag_deg;   ///< atan2(-mag_z, mag_y) from the log (docs/formats.md section 1)
  Series roll_deg;       ///< the estimate
  // Whole run, decimated.
  Series roll_error_deg;           ///< wrap(roll - roll_true)
  Series roll_3sigma_deg;          ///< 3 roll_sigma
  Series baseline_roll_error_deg;  ///< the same for the baseline estimate
  Series gyro_bias_rad_s, gyro_bias_true_rad_s;
  Series gyro_scale_error, gyro_scale_error_true;

  ErrorSummary error;                 ///< of the estimate, after settling
  ErrorSummary baseline_error;        ///< of the baseline, after settling
  double roll_3sigma_max_deg{0};      ///< largest 3 roll_sigma after settling
  std::vector<HealthSpan> unhealthy;  ///< where the estimate was not `ok` (its health column)
};

/// Reads the estimate, the log and (when `baseline_path` is not empty) a second estimate
/// to compare with. With `roll_true` in the log every estimate row must have a log row
/// with the same time stamp, as for `spinroll evaluate`.
[[nodiscard]] std::optional<io::Error> read_estimate_figure(const std::string& estimate_path,
                                                            const std::string& log_path,
                                                            const std::string& baseline_path,
                                                            const PlotOptions& options,
                                                            EstimateFigure& figure);

/// An estimate's roll error against one reference after the settling time, scored as
/// `spinroll evaluate` scores it (docs/formats.md section 5): the constant offset (circular
/// mean of the error) and the RMS and largest absolute error with that offset removed.
struct ReferenceScore {
  std::size_t samples{0};
  double offset_deg{0};
  double rms_deg{0};
  double max_deg{0};
};

/// One estimate's curves in the complex-sensor figure.
struct ComplexCurves {
  Series roll_deg;         ///< zoom window, wrapped to (-180, 180]
  Series truth_error_deg;  ///< whole run, decimated: wrap(roll - roll_true - offset)
  Series edge_error_deg;   ///< whole run, decimated: at each encoder edge (below), offset removed
  std::optional<ReferenceScore> truth;    ///< when the log has roll_true
  std::optional<ReferenceScore> encoder;  ///< when the log has encoder counts
};

/// The seed paper's Fig. 7: the roll measured by the magnetometer alone and by the complex
/// sensor (the full filter) against the reference, the truth (`roll_true`) and/or the
/// encoder. Each estimate's error against a reference is drawn with its own constant
/// offset removed (the references have zeros of their own); at an encoder edge the
/// estimate is interpolated to the edge's time and compared with the edge's angle, the
/// edges and their counts (missed and doubled counts corrected) found as `spinroll
/// evaluate` finds them (eval/encoder_edges.hpp, docs/formats.md section 5.2), so the
/// figure's edge errors are evaluate's.
struct ComplexFigure {
  TimeWindow run;           ///< first to last time stamp of the log and the estimates
  TimeWindow zoom;          ///< the window of the roll curves
  double settle_time_s{0};  ///< the log's first time stamp plus PlotOptions::settle_s
  std::optional<double> median_rate_rad_s;
  bool has_truth{false};                     ///< the log has roll_true
  bool has_encoder{false};                   ///< the log has encoder counts
  std::size_t encoder_edges{0};              ///< edges inside the complex sensor's estimate
  std::size_t encoder_anomalies{0};          ///< missed + doubled counts (as evaluate's)
  std::vector<std::string> unknown_columns;  ///< of the log

  // Zoom window, degrees wrapped to (-180, 180], moved onto the complex sensor's zero by
  // its offset against that reference, so that the curves lie on each other.
  Series roll_true_deg;                       ///< wrap(roll_true + offset)
  Series encoder_deg;                         ///< each edge's angle + offset, at the edge's time
  ComplexCurves complex;                      ///< the full filter
  std::optional<ComplexCurves> magnetometer;  ///< the magnetometer alone, when given
  std::optional<ComplexCurves> smoothed;      ///< the full filter smoothed offline, when given
};

/// Reads the complex sensor's estimate, the magnetometer-alone estimate (none when
/// `magnetometer_path` is empty) and the log they were made from. A log with neither
/// roll_true nor encoder is invalid data; with roll_true every estimate row must have a
/// log row with the same time stamp, as for `spinroll evaluate`.
[[nodiscard]] std::optional<io::Error> read_complex_figure(const std::string& complex_path,
                                                           const std::string& magnetometer_path,
                                                           const std::string& log_path,
                                                           const PlotOptions& options,
                                                           ComplexFigure& figure);
/// The same with the smoothed estimate (`estimate --smooth`) too, when `smoothed_path` is
/// not empty.
[[nodiscard]] std::optional<io::Error> read_complex_figure(const std::string& complex_path,
                                                           const std::string& magnetometer_path,
                                                           const std::string& smoothed_path,
                                                           const std::string& log_path,
                                                           const PlotOptions& options,
                                                           ComplexFigure& figure);

}  // namespace spinroll::eval
