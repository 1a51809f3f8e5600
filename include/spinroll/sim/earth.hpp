// Earth models for the simulator: the main geomagnetic field (a World Magnetic Model
// coefficient file), WGS84 normal gravity, and the rotation from the local level frame
// to the simulation reference frame of docs/formats.md section 1.
//
// Local frames are at a geodetic position on the WGS84 ellipsoid: NED (north, east,
// down along the ellipsoid normal) and ENU (east, north, up). The maths is done by
// GeographicLib (spherical-harmonic sums, geodetic <-> geocentric conversion, normal
// gravity); this header does not expose it.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "spinroll/io/error.hpp"

namespace spinroll::sim {

/// A point given by geodetic coordinates on the WGS84 ellipsoid.
struct GeodeticPosition {
  double latitude_deg{0.0};   ///< geodetic latitude, [-90, 90], north positive
  double longitude_deg{0.0};  ///< east positive
  double height_m{0.0};       ///< height above the WGS84 ellipsoid
};

/// The magnetic field at a point and its secular variation (rate of change per year),
/// in the names of NOAA's WMM reports: X north, Y east, Z down.
struct MagneticField {
  double x_nT{0.0};             ///< X, north component
  double y_nT{0.0};             ///< Y, east component
  double z_nT{0.0};             ///< Z, down component
  double h_nT{0.0};             ///< H, horizontal intensity sqrt(X^2 + Y^2)
  double f_nT{0.0};             ///< F, total intensity
  double inclination_deg{0.0};  ///< I, dip: atan2(Z, H), positive down
  double declination_deg{0.0};  ///< D, atan2(Y, X), positive east of true north

  double x_dot_nT_yr{0.0};
  double y_dot_nT_yr{0.0};
  double z_dot_nT_yr{0.0};
  double h_dot_nT_yr{0.0};
  double f_dot_nT_yr{0.0};
  double inclination_dot_deg_yr{0.0};
  double declination_dot_deg_yr{0.0};

  /// (X, Y, Z): the field in local NED.
  [[nodiscard]] Eigen::Vector3d ned_nT() const noexcept { return {x_nT, y_nT, z_nT}; }
  /// (Xdot, Ydot, Zdot): the secular variation in local NED.
  [[nodiscard]] Eigen::Vector3d ned_dot_nT_yr() const noexcept {
    return {x_dot_nT_yr, y_dot_nT_yr, z_dot_nT_yr};
  }
};

/// A spherical-harmonic model of the Earth's main magnetic field, loaded from a NOAA
/// ".COF" coefficient file (WMM, WMMHR and IGRF-style single-epoch files):
///
///     epoch  model-name  release-date          (header line, e.g. "2025.0 WMM-2025 11/13/2024")
///     n  m  g  h  g_dot  h_dot                 (one row per degree n >= 1, order 0 <= m <= n)
///     999999999999999999999999999999999999     (a row of 9s ends the coefficients)
///
/// Gauss coefficients g, h in nT, their rates in nT/year, Schmidt semi-normalised; every
/// (n, m) up to the largest degree must appear exactly once. The coefficients at decimal
/// year t are g + (t - epoch) g_dot (linear secular variation). The potential is
/// V = a sum_n (a/r)^(n+1) sum_m (g cos(m lon) + h sin(m lon)) P_nm(sin(geocentric lat))
/// with a = 6371200 m, and the field is B = -grad V, rotated into local NED at the
/// geodetic position.
///
/// NOAA declares a WMM valid for five years from its epoch; `field` evaluates any date
/// (extrapolating linearly) and leaves that check to the caller.
///
/// A loaded model is immutable; copies are cheap and share the coefficients. A default
/// constructed model is empty and its `field` is NaN throughout.
class MagneticFieldModel {
 public:
  /// Reference radius of the WMM/IGRF spherical-harmonic expansion.
  static constexpr double kReferenceRadius_m = 6371200.0;
  /// Largest degree accepted from a file (WMMHR has 133).
  static constexpr int kMaxDegree = 1000;

  MagneticFieldModel() = default;

  /// Reads the COF file at `path`. On success fills `out` and returns nothing; otherwise
  /// returns the error (Kind::io when the file cannot be read, Kind::data with the
  /// 1-based line, and the field as column, when its content is invalid) and leaves `out`
  /// unchanged. Never throws, never prints.
  [[nodiscard]] static std::optional<io::Error> load_cof(const std::string& path,
                                                         MagneticFieldModel& out) noexcept;
  /// The same for COF text already in memory; `file_name` is used in error messages.
  [[nodiscard]] static std::optional<io::Error> parse_cof(std::string_view text,
                                                          const std::string& file_name,
                                                          MagneticFieldModel& out) noexcept;

  [[nodiscard]] bool empty() const noexcept { return impl_ == nullptr; }
  /// Name from the header line, e.g. "WMM-2025".
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  /// Release date from the header line as written, e.g. "11/13/2024" (may be empty).
  [[nodiscard]] const std::string& release_date() const noexcept { return release_date_; }
  /// Epoch of the coefficients, decimal year.
  [[nodiscard]] double epoch_year() const noexcept { return epoch_year_; }
  /// Largest degree n of the expansion (12 for WMM).
  [[nodiscard]] int max_degree() const noexcept { return max_degree_; }

  /// The field at `decimal_year` (e.g. 2027.5) and `position`, with its secular
  /// variation. Non-finite or out-of-range input (|latitude| > 90) gives NaN.
  [[nodiscard]] MagneticField field(double decimal_year, const GeodeticPosition& position) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
  std::string name_;
  std::string release_date_;
  double epoch_year_{0.0};
  int max_degree_{0};
};

/// WGS84 normal gravity in local NED, m/s^2: the acceleration of a body at rest relative
/// to the rotating Earth, i.e. gravitation of the WGS84 level ellipsoid plus the
/// centrifugal acceleration (what an accelerometer at rest reads, with opposite sign).
/// About 9.780 m/s^2 down at the equator and 9.832 m/s^2 at the poles on the ellipsoid,
/// decreasing by about 3.086e-6 s^-2 per metre of height. The east component is zero by
/// symmetry; the north component is zero on the ellipsoid and tiny above it (at most
/// about 8e-7 of g per km of height, at 45 deg latitude: the plumb line of normal gravity
/// leans that much off the ellipsoid normal). Longitude is not used.
[[nodiscard]] Eigen::Vector3d normal_gravity_ned_m_s2(const GeodeticPosition& position) noexcept;
/// The same vector in local ENU.
[[nodiscard]] Eigen::Vector3d normal_gravity_enu_m_s2(const GeodeticPosition& position) noexcept;

/// Unit vector along the spin axis in local NED for an axis pointing at `azimuth_deg`
/// (clockwise from north, seen from above) and `elevation_deg` (up from the horizon):
/// (cos el cos az, cos el sin az, -sin el).
[[nodiscard]] Eigen::Vector3d spin_axis_ned(double azimuth_deg, double elevation_deg) noexcept;

/// Rotation R from local NED to the simulation reference frame (docs/formats.md section 1):
/// v_reference = R * v_ned, with reference x along the spin axis, z opposite to the
/// projection of gravity on the plane transverse to the axis ("up"), y = z x x. The rows
/// of R are the reference axes written in NED. Gravity is taken along local down (the
/// ellipsoid normal), which is also what the elevation is measured from; above the
/// ellipsoid normal gravity leans off it by < 1e-5 rad below 10 km (see above).
///
/// Elevation is meant to lie in [-90, 90]. Closed form: x = spin_axis_ned(az, el),
/// z = cos(el) up - sin(el) h, where h is the horizontal unit vector at the azimuth;
/// this is the normalised projection of "up" for |el| < 90 (values outside [-90, 90]
/// are folded so that z still points up).
///
/// Vertical axis (el = +-90): the projection of gravity vanishes and z is not defined by
/// gravity. Convention: z is the limit of the formula above at the given azimuth, so the
/// frame is continuous in elevation: at el = +90 z points horizontally opposite to the
/// azimuth (az = 0: z south), at el = -90 toward it (az = 0: z north). The azimuth
/// thus names the direction the axis leans toward as it comes off the vertical; a
/// caller that wants z north for an upward axis passes az = 180.
[[nodiscard]] Eigen::Matrix3d ned_to_reference(double azimuth_deg, double elevation_deg) noexcept;
/// The same rotation for vectors given in local ENU: v_reference = R * v_enu.
[[nodiscard]] Eigen::Matrix3d enu_to_reference(double azimuth_deg, double elevation_deg) noexcept;

}  // namespace spinroll::sim
