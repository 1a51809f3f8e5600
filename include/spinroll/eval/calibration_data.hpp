// The magnetometer calibration of a sensor log (the seed paper's Fig. 6): the transverse
// samples [mag_y, mag_z] of the whole log, fitted with an ellipse (calibration/ellipse_fit.hpp)
// and judged by the picture they make once calibrated. Shared by `spinroll plot calibration`
// (which draws it) and `spinroll calibrate` (which reports it). Plain values only.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/calibration/ellipse_fit.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::eval {

/// Samples fed to the fit by default: enough for a fit far below the noise, small enough
/// to keep in memory whatever the log length.
inline constexpr std::size_t kCalibrationSamples = 200000;
/// Raw samples kept for a scatter plot by default.
inline constexpr std::size_t kCalibrationPlotPoints = 5000;

struct MagnetometerCalibrationResult {
  /// The calibration and its adequacy, measured on the samples the fit used (their count
  /// is picture.samples). Without a calibration (picture.failure says why) the adequacy
  /// is "not usable".
  CalibrationPicture picture;
  /// Raw samples [mag_y, mag_z] in log units, taken evenly over the log, at most the point
  /// budget of them: for plotting.
  std::vector<std::array<double, 2>> raw_points;
  /// Rows of the log with both mag_y and mag_z (finite), of which the fit used an even
  /// subsample of at most `max_samples` (picture.samples).
  std::size_t samples{0};
  /// White noise of the calibrated radius |W (m - h)|, relative to the field: RobustNoise
  /// on the fit's samples in time order (0 when there is no calibration or too few samples).
  double noise_radius_rms{0.0};
};

/// Reads the log at `log_path` (docs/formats.md section 2) in two streaming passes (count the
/// rows with mag_y and mag_z, then take min(count, max_samples) of them evenly spread over
/// the log, at least one) and calibrates:
///   1. calibrate(samples, 0) fits the ellipse;
///   2. the radial white noise is measured on |W (m - h)| of those samples in time order;
///   3. calibrate(samples, noise, no expected strength, the fit as `fixed`) judges the
///      picture with the roughness the noise explains taken out.
/// A fit that fails (fewer than 16 samples, points on a line) is no error: the result then
/// has raw_points and picture.failure. Errors: the file cannot be read (io), it is not a
/// valid log, it has no mag_y or no mag_z column ("the log has no mag_y/mag_z") or no row
/// with both (data).
/// With a subsample (a log of more than `max_samples` rows) the noise is measured on the
/// subsample; a smooth residual of the calibrated radius then looks rougher to it.
[[nodiscard]] std::optional<io::Error> magnetometer_calibration(
    const std::string& log_path, std::size_t max_samples, MagnetometerCalibrationResult& result);

/// The same, keeping at most `max_plot_points` raw points (magnetometer_calibration keeps
/// kCalibrationPlotPoints).
[[nodiscard]] std::optional<io::Error> magnetometer_calibration(
    const std::string& log_path, std::size_t max_samples, std::size_t max_plot_points,
    MagnetometerCalibrationResult& result);

}  // namespace spinroll::eval
