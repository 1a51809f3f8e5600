// The data of `spinroll report` and its HTML page. For each sensor log: the estimates of
// the magnetometer alone, the gyro alone and the full filter, each scored against the truth
// (`roll_true`) and the encoder edges; the effective estimator settings with the noise
// levels the estimator measured itself; the magnetometer calibration picture and its
// verdict. The page is plain HTML written by hand, every text escaped, with the figures
// (PNG images, figures.hpp) embedded as data URIs so that it works alone. runner.hpp makes
// a whole report of these. Library code: it writes the files it is handed and returns
// errors, it never prints.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/eval/allan.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/evaluate.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::report {

/// The estimators a report compares, in the order of its table.
enum class ReportSource : std::uint8_t {
  magnetometer_only,  ///< the magnetometer roll alone (EstimatorMode::magnetometer_only)
  gyro_only,          ///< raw gyro integration (EstimatorMode::gyro_only)
  filter,             ///< the full filter, the complex sensor (EstimatorMode::filter)
  smoothed,           ///< the full filter smoothed over the whole log (offline, --smooth)
};
/// "magnetometer alone", "gyro alone", "full filter", "full filter, smoothed".
[[nodiscard]] const char* to_string(ReportSource s) noexcept;
/// A short name for file names: "magnetometer", "gyro", "filter", "smoothed".
[[nodiscard]] const char* file_stem(ReportSource s) noexcept;

/// One estimator's scores on a log: `spinroll evaluate` against each reference the log
/// has (docs/formats.md section 5): after the settling time, the constant offset (circular
/// mean of the error) and the RMS and largest error with it removed; against the truth
/// also the final bias and scale-factor errors.
struct SourceScores {
  ReportSource source{ReportSource::filter};
  std::string estimate_path;                ///< the estimate written for it (in the work directory)
  std::optional<eval::Evaluation> truth;    ///< against roll_true
  std::optional<eval::Evaluation> encoder;  ///< against the encoder edges
};

struct ReportOptions {
  double settle_s{10.0};  ///< as `spinroll evaluate --settle`
  /// Also the full filter smoothed over the whole log (`estimate --smooth`), scored
  /// beside the forward one.
  bool smooth{false};
  /// Told how far each estimator run is: its name and the fraction of the log done
  /// (negative when not known). Optional.
  std::function<void(const char* estimator, double fraction)> progress;
};

/// Everything the report says about one log.
struct LogReport {
  std::string log_path;
  std::string label;  ///< the log's name in the page
  bool has_truth{false};
  bool has_encoder{false};
  bool has_magnetometer{false};              ///< mag_y and mag_z, and the magnetometer enabled
  std::vector<std::string> unknown_columns;  ///< header names that are not contract columns
  EstimatorSettings settings;                ///< what the estimators ran with
  EstimateSummary summary;                   ///< of the full filter: tuning, counts, final state
  std::vector<SourceScores> sources;         ///< the estimators that apply, in table order

  [[nodiscard]] const SourceScores* find(ReportSource s) const noexcept;
};

/// Runs the estimators over the log at `log_path` with `settings` (the mode set per
/// estimator), writes their estimates into `work_dir` (an existing directory the caller
/// owns and removes; the smoother's scratch file goes there too) and scores them, the
/// smoothed filter after the others when `options.smooth`. The magnetometer alone is left out when
/// the log has no magnetometer (or it is disabled). Errors: the log's (invalid data with file, line
/// and column, or io), a log with neither roll_true nor encoder (data), a reference with
/// nothing to score after the settling time (data), the work directory not writable (io).
[[nodiscard]] std::optional<io::Error> build_log_report(const std::string& log_path,
                                                        const EstimatorSettings& settings,
                                                        const ReportOptions& options,
                                                        const std::string& work_dir,
                                                        LogReport& report);

/// One line of the effective configuration: a key of the estimator configuration (README,
/// docs/formats.md section 4) with its value as a TOML literal and where the value came from:
/// "configured" (differs from the default), "default", or for what the estimator
/// determines from the log when it is not configured: "measured" or "fallback".
struct SettingLine {
  std::string section;
  std::string key;
  std::string value;
  std::string origin;
};

/// The effective settings: every key of `settings`, with the noise levels, the
/// magnetometer calibration and delay that were not configured taken from `tuning` (what
/// the estimator measured). In the order of the README's configuration section.
[[nodiscard]] std::vector<SettingLine> effective_settings(const EstimatorSettings& settings,
                                                          const Tuning& tuning);
/// The lines as an estimator configuration (TOML) that `--config` takes, each with its
/// origin as a comment.
[[nodiscard]] std::string settings_toml(const std::vector<SettingLine>& lines);

// ---------------------------------------------------------------------------------------
// The page

/// A figure of the page: a PNG image (its bytes), also written as `file` beside the page.
struct ReportFigure {
  std::string file;     ///< file name in the report directory
  std::string caption;  ///< plain text
  std::string alt;      ///< plain text for the image's alt attribute
  std::string png;      ///< the image's bytes
};

/// One log's section of the page.
struct LogSection {
  const LogReport* log{nullptr};
  /// The whole-log magnetometer calibration (calibration_data.hpp), when the log has a
  /// magnetometer.
  std::optional<eval::MagnetometerCalibrationResult> calibration;
  /// The gyro's Allan deviation from the log's steady part (allan.hpp); empty when the
  /// gyro has no steady part long enough.
  std::optional<eval::GyroAllan> allan;
  std::vector<ReportFigure> figures;
};

struct ReportPage {
  std::string title;
  std::string command;  ///< the command line that made the page, shown as it was
  std::string version;  ///< spinroll's version
  double settle_s{10.0};
  std::vector<LogSection> logs;
};

/// Escapes text for HTML element content and quoted attribute values: & < > " ' become
/// character references; control characters other than tab and line feed, and bytes that
/// are not valid UTF-8, become U+FFFD, so that any file name makes a valid page.
[[nodiscard]] std::string html_escape(std::string_view text);
/// Standard base64 (RFC 4648, with padding), for data URIs.
[[nodiscard]] std::string base64_encode(std::string_view bytes);
/// The whole page: a self-contained HTML5 document (inline style, images as data URIs,
/// no script, nothing loaded from elsewhere).
[[nodiscard]] std::string report_html(const ReportPage& page);

}  // namespace spinroll::report
