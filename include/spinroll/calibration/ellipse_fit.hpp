// Two-dimensional magnetometer calibration (the paper's Fig. 6): the transverse
// components of a magnetometer spinning in a homogeneous field trace an ellipse; the
// calibration maps it onto the unit circle, m_cal = W (m_raw - h), with the hard-iron
// offset h at the ellipse's centre and the symmetric soft-iron map W = M^(1/2), where
// (m - h)^T M (m - h) = 1 is the fitted ellipse.
//
// The fit is the direct least-squares ellipse fit of Fitzgibbon, Pilu and Fisher in the
// numerically stable form of Halir and Flusser, on coordinates centred and scaled by a
// fixed normalisation. It keeps only the 6x6 scatter matrix of [x^2, xy, y^2, x, y, 1],
// so it streams in constant memory and can forget old samples exponentially.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace spinroll {

/// A fitted 2-D calibration and its picture.
struct EllipseCalibration {
  std::array<double, 2> offset{0.0, 0.0};               ///< hard iron h, raw units
  std::array<double, 4> soft_iron{1.0, 0.0, 0.0, 1.0};  ///< W, row-major, raw -> unit circle
  double semi_major{1.0};                               ///< ellipse semi-axes, raw units
  double semi_minor{1.0};
  double tilt_deg{0.0};  ///< major axis from +y toward +z
  [[nodiscard]] double axis_ratio() const noexcept { return semi_major / semi_minor; }
  /// Transverse field strength, raw units: the geometric mean of the semi-axes.
  [[nodiscard]] double field_strength() const noexcept;
  /// m_cal = W (m_raw - h).
  [[nodiscard]] std::array<double, 2> apply(double y, double z) const noexcept {
    const double a = y - offset[0], b = z - offset[1];
    return {soft_iron[0] * a + soft_iron[1] * b, soft_iron[2] * a + soft_iron[3] * b};
  }
};

/// Why a fit was not possible.
enum class FitFailure : std::uint8_t {
  too_few_samples,  ///< fewer than the minimum number of samples
  degenerate,       ///< the points lie on a line or at a point: no ellipse through them
  not_an_ellipse,   ///< the best conic is a hyperbola or parabola
};
[[nodiscard]] const char* to_string(FitFailure f) noexcept;

class EllipseFitter {
 public:
  /// Samples needed for a fit.
  static constexpr double kMinSamples = 16.0;

  /// The normalisation: coordinates are (y - centre) / scale. Choose a centre near the
  /// data and a scale of the data's spread (e.g. the first samples' mean and RMS distance).
  void set_normalisation(double centre_y, double centre_z, double scale) noexcept;
  [[nodiscard]] bool normalised() const noexcept { return scale_ > 0.0; }

  void add(double y, double z, double weight = 1.0) noexcept;
  /// Multiplies every accumulated weight by `factor` (exponential forgetting).
  void decay(double factor) noexcept;
  void reset() noexcept;

  /// Weight of the accumulated samples.
  [[nodiscard]] double samples() const noexcept { return scatter_(5, 5); }
  /// Fraction of 36 ten-degree sectors around the normalisation centre that hold samples.
  [[nodiscard]] double coverage() const noexcept;

  struct Result {
    std::optional<EllipseCalibration> calibration;
    FitFailure failure{FitFailure::too_few_samples};
  };
  [[nodiscard]] Result fit() const;

 private:
  double cy_{0.0}, cz_{0.0}, scale_{0.0};
  Eigen::Matrix<double, 6, 6> scatter_{Eigen::Matrix<double, 6, 6>::Zero()};
  std::array<double, 36> sectors_{};
};

/// The adequacy of a magnetometer calibration (the paper's criterion: a calibration
/// picture far from a circle means the magnetometer should not be used).
enum class MagVerdict : std::uint8_t { adequate, degraded, not_usable };
[[nodiscard]] const char* to_string(MagVerdict v) noexcept;

struct MagAdequacy {
  MagVerdict verdict{MagVerdict::not_usable};
  double score{0.0};             ///< 1 perfect ... 0 useless
  double radius_rms{0.0};        ///< RMS of |m_cal| - 1 (the circle's roughness)
  double noise_radius_rms{0.0};  ///< what white noise alone explains of it
  double coverage{0.0};          ///< fraction of sectors covered
  double axis_ratio{1.0};
  /// Field strength relative to the expected one, when that is known.
  std::optional<double> strength_ratio;
  std::string reason;  ///< what decided the verdict
};

struct AdequacyThresholds {
  double max_excess_rms_adequate{0.03};  ///< radius roughness beyond noise, adequate
  double max_excess_rms_degraded{0.10};  ///< ... degraded
  double min_coverage_adequate{0.9};
  double min_coverage_degraded{0.5};
  double max_axis_ratio_adequate{2.0};
  double max_axis_ratio_degraded{4.0};
  double max_strength_error{0.3};  ///< |strength ratio - 1| beyond this: degraded
};

/// The verdict from the calibration picture. `radius_rms` is measured on calibrated
/// samples, `noise_radius_rms` is the part of it white noise explains (noise / field).
[[nodiscard]] MagAdequacy assess(const EllipseCalibration& cal, double radius_rms,
                                 double noise_radius_rms, double coverage,
                                 std::optional<double> expected_strength = std::nullopt,
                                 const AdequacyThresholds& t = {});

}  // namespace spinroll

#include <vector>

namespace spinroll {

/// A calibration with its picture: quality figures measured on the samples it came from.
struct CalibrationPicture {
  std::optional<EllipseCalibration> calibration;  ///< empty when the fit failed
  std::optional<FitFailure> failure;
  MagAdequacy adequacy;
  std::size_t samples{0};
};

/// Fits a calibration to raw transverse samples `[y, z]` (or takes `fixed` instead) and
/// measures its picture: the RMS of |m_cal| - 1 and the coverage of 36 sectors around the
/// fitted centre. `noise_radius_rms` is the white noise relative to the field (the part of
/// the roughness noise explains); `expected_strength` the field expected in raw units.
[[nodiscard]] CalibrationPicture calibrate(const std::vector<std::array<double, 2>>& samples,
                                           double noise_radius_rms,
                                           std::optional<double> expected_strength = std::nullopt,
                                           const EllipseCalibration* fixed = nullptr);

}  // namespace spinroll
