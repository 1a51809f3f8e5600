#include "spinroll/sim/earth.hpp"

#include <Eigen/Geometry>

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Math.hpp>
#include <GeographicLib/NormalGravity.hpp>
#include <GeographicLib/SphericalHarmonic.hpp>
#include <GeographicLib/SphericalHarmonic1.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace spinroll::sim {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// One coefficient row of a COF file.
struct CofRow {
  int n{0};
  int m{0};
  double g{0}, h{0}, g_dot{0}, h_dot{0};
  std::size_t line{0};
};

// Index of (n, m) in GeographicLib's column-major C layout for maximum degree N
// (SphericalHarmonic's documentation); the S layout omits the m = 0 column.
std::size_t c_index(int n, int m, int N) {
  return static_cast<std::size_t>(m * N - m * (m - 1) / 2 + n);
}
std::size_t s_index(int n, int m, int N) {
  return c_index(n, m, N) - static_cast<std::size_t>(N + 1);
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

bool parse_double(std::string_view s, double& v) {
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v, std::chars_format::general);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(v);
}

bool parse_int(std::string_view s, int& v) {
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  return r.ec == std::errc() && r.ptr == end;
}

// NOAA ends the coefficients with lines of 9s.
bool is_terminator(std::string_view fields0) {
  return fields0.size() >= 4 && fields0.find_first_not_of('9') == std::string_view::npos;
}

}  // namespace

// The coefficient arrays and the GeographicLib sums that point into them; it lives on
// the heap behind a shared_ptr and is never copied or moved, so the pointers stay valid.
struct MagneticFieldModel::Impl {
  Impl(const std::vector<CofRow>& rows, int N, double epoch)
      : epoch_year(epoch),
        C(static_cast<std::size_t>((N + 1) * (N + 2) / 2), 0.0),
        S(static_cast<std::size_t>(N * (N + 1) / 2), 0.0),
        C_dot(C.size(), 0.0),
        S_dot(S.size(), 0.0) {
    for (const CofRow& r : rows) {
      C[c_index(r.n, r.m, N)] = r.g;
      C_dot[c_index(r.n, r.m, N)] = r.g_dot;
      if (r.m > 0) {
        S[s_index(r.n, r.m, N)] = r.h;
        S_dot[s_index(r.n, r.m, N)] = r.h_dot;
      }
    }
    // Field at time t: coefficients C + tau C_dot with tau = t - epoch (in years).
    field = GeographicLib::SphericalHarmonic1(C, S, N, C_dot, S_dot, N, kReferenceRadius_m,
                                              GeographicLib::SphericalHarmonic1::SCHMIDT);
    rate = GeographicLib::SphericalHarmonic(C_dot, S_dot, N, kReferenceRadius_m,
                                            GeographicLib::SphericalHarmonic::SCHMIDT);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  double epoch_year;
  std::vector<double> C, S, C_dot, S_dot;
  GeographicLib::SphericalHarmonic1 field;
  GeographicLib::SphericalHarmonic rate;
};

std::optional<io::Error> MagneticFieldModel::load_cof(const std::string& path,
                                                      MagneticFieldModel& out) noexcept {
  try {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
      return io::Error{io::Error::Kind::io, path, 0, 0, {}, "is a directory, not a COF file"};
    std::ifstream in(path, std::ios::binary);
    if (!in) return io::Error{io::Error::Kind::io, path, 0, 0, {}, "cannot open the file"};
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) return io::Error{io::Error::Kind::io, path, 0, 0, {}, "cannot read the file"};
    return parse_cof(text.str(), path, out);
  } catch (const std::exception& e) {
    return io::Error{
        io::Error::Kind::io, path, 0, 0, {}, std::string("cannot read the file: ") + e.what()};
  }
}

std::optional<io::Error> MagneticFieldModel::parse_cof(std::string_view text,
                                                       const std::string& file_name,
                                                       MagneticFieldModel& out) noexcept {
  const auto error = [&](std::size_t line, std::size_t column, std::string column_name,
                         std::string message) {
    return io::Error{io::Error::Kind::data,  file_name,         line, column,
                     std::move(column_name), std::move(message)};
  };
  try {
    static constexpr const char* kNames[] = {"n", "m", "g", "h", "g_dot", "h_dot"};

    MagneticFieldModel model;
    bool have_header = false;
    bool terminated = false;
    std::vector<CofRow> rows;
    std::size_t line_no = 0;
    std::size_t pos = 0;
    while (pos < text.size() && !terminated) {
      std::size_t eol = text.find('\n', pos);
      if (eol == std::string_view::npos) eol = text.size();
      const std::string_view line = text.substr(pos, eol - pos);
      pos = eol + 1;
      ++line_no;
      const auto f = split_fields(line);
      if (f.empty()) continue;  // blank line

      if (!have_header) {
        if (f.size() < 2 || f.size() > 3)
          return error(line_no, 0, {},
                       "expected the header \"epoch model-name [release-date]\", found " +
                           std::to_string(f.size()) + " fields");
        if (!parse_double(f[0], model.epoch_year_))
          return error(line_no, 1, "epoch",
                       "the epoch must be a decimal year, found \"" + std::string(f[0]) + '"');
        model.name_ = std::string(f[1]);
        if (f.size() == 3) model.release_date_ = std::string(f[2]);
        have_header = true;
        continue;
      }
      if (is_terminator(f[0])) {
        terminated = true;
        break;
      }
      if (f.size() != 6)
        return error(
            line_no, 0, {},
            "expected 6 fields \"n m g h g_dot h_dot\", found " + std::to_string(f.size()));
      CofRow r;
      r.line = line_no;
      if (!parse_int(f[0], r.n))
        return error(line_no, 1, kNames[0], "not an integer: \"" + std::string(f[0]) + '"');
      if (!parse_int(f[1], r.m))
        return error(line_no, 2, kNames[1], "not an integer: \"" + std::string(f[1]) + '"');
      double* values[] = {&r.g, &r.h, &r.g_dot, &r.h_dot};
      for (std::size_t k = 0; k < 4; ++k)
        if (!parse_double(f[k + 2], *values[k]))
          return error(line_no, k + 3, kNames[k + 2],
                       "not a finite number: \"" + std::string(f[k + 2]) + '"');
      if (r.n < 1 || r.n > kMaxDegree)
        return error(line_no, 1, kNames[0],
                     "degree n = " + std::to_string(r.n) + " outside [1, " +
                         std::to_string(kMaxDegree) + "]");
      if (r.m < 0 || r.m > r.n)
        return error(
            line_no, 2, kNames[1],
            "order m = " + std::to_string(r.m) + " outside [0, n = " + std::to_string(r.n) + "]");
      if (r.m == 0 && (r.h != 0.0 || r.h_dot != 0.0))
        return error(line_no, r.h != 0.0 ? 4 : 6, r.h != 0.0 ? kNames[3] : kNames[5],
                     "h and h_dot must be 0 for m = 0 (columns out of place?)");
      rows.push_back(r);
    }

    if (!have_header) return error(line_no, 0, {}, "empty file: no header line");
    if (!terminated)
      return error(line_no, 0, {},
                   "the file ends before the line of 9s that closes the coefficients (truncated?)");
    if (rows.empty()) return error(line_no, 0, {}, "no coefficients before the line of 9s");

    // Every (n, m) up to the largest degree, exactly once.
    int N = 0;
    for (const CofRow& r : rows) N = std::max(N, r.n);
    std::vector<std::size_t> seen(c_index(N, N, N) + 1, 0);
    for (const CofRow& r : rows) {
      std::size_t& s = seen[c_index(r.n, r.m, N)];
      if (s != 0)
        return error(r.line, 0, {},
                     "coefficient n = " + std::to_string(r.n) + ", m = " + std::to_string(r.m) +
                         " repeats line " + std::to_string(s));
      s = r.line;
    }
    for (int n = 1; n <= N; ++n)
      for (int m = 0; m <= n; ++m)
        if (seen[c_index(n, m, N)] == 0)
          return error(line_no, 0, {},
                       "coefficient n = " + std::to_string(n) + ", m = " + std::to_string(m) +
                           " is missing (degree " + std::to_string(N) + " model)");

    model.max_degree_ = N;
    model.impl_ = std::make_shared<const Impl>(rows, N, model.epoch_year_);
    out = std::move(model);
    return std::nullopt;
  } catch (const std::exception& e) {
    return error(0, 0, {}, std::string("cannot build the model: ") + e.what());
  }
}

MagneticField MagneticFieldModel::field(double decimal_year,
                                        const GeodeticPosition& position) const {
  if (!impl_ || !std::isfinite(decimal_year) || !(std::fabs(position.latitude_deg) <= 90.0)) {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    return MagneticField{nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan};
  }
  // Geocentric position and the ENU -> geocentric rotation M (row-major), v_ecef = M v_enu.
  std::vector<double> M(9);
  double X = 0, Y = 0, Z = 0;
  GeographicLib::Geocentric::WGS84().Forward(position.latitude_deg, position.longitude_deg,
                                             position.height_m, X, Y, Z, M);
  const Eigen::Matrix3d ecef_from_enu =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(M.data());

  // The sums are V / a; B = -grad V = -a grad(sum).
  const double tau = decimal_year - impl_->epoch_year;
  Eigen::Vector3d grad, grad_rate;
  impl_->field(tau, X, Y, Z, grad.x(), grad.y(), grad.z());
  impl_->rate(X, Y, Z, grad_rate.x(), grad_rate.y(), grad_rate.z());
  const Eigen::Vector3d b_enu = ecef_from_enu.transpose() * (-kReferenceRadius_m * grad);
  const Eigen::Vector3d b_dot_enu = ecef_from_enu.transpose() * (-kReferenceRadius_m * grad_rate);

  MagneticField b;
  b.x_nT = b_enu.y();
  b.y_nT = b_enu.x();
  b.z_nT = -b_enu.z();
  b.x_dot_nT_yr = b_dot_enu.y();
  b.y_dot_nT_yr = b_dot_enu.x();
  b.z_dot_nT_yr = -b_dot_enu.z();

  b.h_nT = std::hypot(b.x_nT, b.y_nT);
  b.f_nT = std::hypot(b.h_nT, b.z_nT);
  b.inclination_deg = std::atan2(b.z_nT, b.h_nT) * kRadToDeg;
  b.declination_deg = std::atan2(b.y_nT, b.x_nT) * kRadToDeg;
  // Rates of the derived elements, differentiating their definitions.
  b.h_dot_nT_yr = (b.x_nT * b.x_dot_nT_yr + b.y_nT * b.y_dot_nT_yr) / b.h_nT;
  b.f_dot_nT_yr =
      (b.x_nT * b.x_dot_nT_yr + b.y_nT * b.y_dot_nT_yr + b.z_nT * b.z_dot_nT_yr) / b.f_nT;
  b.inclination_dot_deg_yr =
      (b.h_nT * b.z_dot_nT_yr - b.z_nT * b.h_dot_nT_yr) / (b.f_nT * b.f_nT) * kRadToDeg;
  b.declination_dot_deg_yr =
      (b.x_nT * b.y_dot_nT_yr - b.y_nT * b.x_dot_nT_yr) / (b.h_nT * b.h_nT) * kRadToDeg;
  return b;
}

Eigen::Vector3d normal_gravity_ned_m_s2(const GeodeticPosition& position) noexcept {
  double gamma_north = 0, gamma_up = 0;
  GeographicLib::NormalGravity::WGS84().Gravity(position.latitude_deg, position.height_m,
                                                gamma_north, gamma_up);
  return {gamma_north, 0.0, -gamma_up};
}

Eigen::Vector3d normal_gravity_enu_m_s2(const GeodeticPosition& position) noexcept {
  const Eigen::Vector3d ned = normal_gravity_ned_m_s2(position);
  return {ned.y(), ned.x(), -ned.z()};
}

Eigen::Vector3d spin_axis_ned(double azimuth_deg, double elevation_deg) noexcept {
  double sa = 0, ca = 0, se = 0, ce = 0;
  GeographicLib::Math::sincosd(azimuth_deg, sa, ca);  // exact at multiples of 90 degrees
  GeographicLib::Math::sincosd(elevation_deg, se, ce);
  return {ce * ca, ce * sa, -se};
}

Eigen::Matrix3d ned_to_reference(double azimuth_deg, double elevation_deg) noexcept {
  double sa = 0, ca = 0, se = 0, ce = 0;
  GeographicLib::Math::sincosd(azimuth_deg, sa, ca);
  GeographicLib::Math::sincosd(elevation_deg, se, ce);
  const Eigen::Vector3d up(0.0, 0.0, -1.0);
  const Eigen::Vector3d horizontal(ca, sa, 0.0);        // toward the azimuth
  const Eigen::Vector3d x = ce * horizontal + se * up;  // = spin_axis_ned(az, el)
  // d x / d el: the normalised projection of "up" on the transverse plane while
  // cos(el) > 0, and its limit (the documented convention) at el = +-90.
  Eigen::Vector3d z = ce * up - se * horizontal;
  if (ce < 0.0) z = -z;  // elevation beyond the vertical: keep z pointing up
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  return r;
}

Eigen::Matrix3d enu_to_reference(double azimuth_deg, double elevation_deg) noexcept {
  Eigen::Matrix3d ned_from_enu;
  ned_from_enu << 0.0, 1.0, 0.0,  //
      1.0, 0.0, 0.0,              //
      0.0, 0.0, -1.0;
  return ned_to_reference(azimuth_deg, elevation_deg) * ned_from_enu;
}

}  // namespace spinroll::sim
