// Earth models: the WMM evaluation against NOAA's published check values, COF file
// errors, WGS84 normal gravity against its closed forms, and the local -> reference
// rotation of docs/formats.md section 1.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "spinroll/sim/earth.hpp"

namespace spinroll {
namespace {

using sim::GeodeticPosition;
using sim::MagneticFieldModel;

constexpr const char* kCofPath = SPINROLL_SOURCE_DIR "/data/wmm2025/WMM.COF";
constexpr const char* kTestValuesPath = SPINROLL_SOURCE_DIR "/data/wmm2025/WMM2025_TEST_VALUES.txt";

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

MagneticFieldModel wmm2025() {
  MagneticFieldModel m;
  const auto e = MagneticFieldModel::load_cof(kCofPath, m);
  EXPECT_FALSE(e) << (e ? e->to_string() : "");
  return m;
}

// A number as printed in NOAA's table, with the half-unit of its last digit.
struct Printed {
  double value{0};
  double half_unit{0};
  bool is_nan{false};
};

Printed parse_printed(const std::string& token) {
  Printed p;
  if (token == "NaN") {
    p.is_nan = true;
    return p;
  }
  p.value = std::stod(token);
  const auto dot = token.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(token.size() - dot - 1);
  p.half_unit = 0.5 * std::pow(10.0, -decimals);
  return p;
}

// NOAA's WMM2025_TEST_VALUES.txt: the 19 fields its header lists.
std::vector<std::vector<Printed>> noaa_test_rows() {
  std::vector<std::vector<Printed>> rows;
  std::istringstream in(read_text(kTestValuesPath));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<Printed> row;
    std::string token;
    while (fields >> token) row.push_back(parse_printed(token));
    if (row.empty()) continue;
    EXPECT_EQ(row.size(), 19u) << line;
    if (row.size() == 19) rows.push_back(row);
  }
  return rows;
}

TEST(Wmm2025, LoadsTheShippedCoefficientFile) {
  const MagneticFieldModel m = wmm2025();
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.name(), "WMM-2025");
  EXPECT_EQ(m.release_date(), "11/13/2024");
  EXPECT_DOUBLE_EQ(m.epoch_year(), 2025.0);
  EXPECT_EQ(m.max_degree(), 12);
}

TEST(Wmm2025, ReproducesEveryNoaaTestValueToItsPrintedPrecision) {
  const MagneticFieldModel m = wmm2025();
  ASSERT_FALSE(m.empty());
  const auto rows = noaa_test_rows();
  ASSERT_EQ(rows.size(), 12u);

  // Field numbers (1-based) of the table, and the computed value each is checked against.
  struct Column {
    int field;
    const char* name;
    double sim::MagneticField::*member;
  };
  const std::array<Column, 14> columns{{
      {5, "X", &sim::MagneticField::x_nT},
      {6, "Y", &sim::MagneticField::y_nT},
      {7, "Z", &sim::MagneticField::z_nT},
      {8, "H", &sim::MagneticField::h_nT},
      {9, "F", &sim::MagneticField::f_nT},
      {10, "I", &sim::MagneticField::inclination_deg},
      {11, "D", &sim::MagneticField::declination_deg},
      {13, "Xdot", &sim::MagneticField::x_dot_nT_yr},
      {14, "Ydot", &sim::MagneticField::y_dot_nT_yr},
      {15, "Zdot", &sim::MagneticField::z_dot_nT_yr},
      {16, "Hdot", &sim::MagneticField::h_dot_nT_yr},
      {17, "Fdot", &sim::MagneticField::f_dot_nT_yr},
      {18, "Idot", &sim::MagneticField::inclination_dot_deg_yr},
      {19, "Ddot", &sim::MagneticField::declination_dot_deg_yr},
  }};
  std::array<double, columns.size()> max_dev{};
  for (const auto& r : rows) {
    const double year = r[0].value;
    const GeodeticPosition p{r[2].value, r[3].value, r[1].value * 1000.0};  // height in km
    const sim::MagneticField b = m.field(year, p);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const Printed& expected = r[static_cast<std::size_t>(columns[c].field - 1)];
      const double got = b.*(columns[c].member);
      const double dev = std::fabs(got - expected.value);
      max_dev[c] = std::max(max_dev[c], dev);
      // Rounded to the printed digits, the computed value is the printed one (the 1e-9
      // allows for the decimal representation of the half-unit itself).
      EXPECT_LE(dev, expected.half_unit + 1e-9)
          << columns[c].name << " at " << year << ", h " << p.height_m << " m, lat "
          << p.latitude_deg << ", lon " << p.longitude_deg << ": computed " << got << ", NOAA "
          << expected.value;
    }
  }
  for (std::size_t c = 0; c < columns.size(); ++c)
    RecordProperty(std::string("max_dev_") + columns[c].name, std::to_string(max_dev[c]));
}

TEST(Wmm2025, SecularVariationIsTheYearlyChangeOfTheField) {
  const MagneticFieldModel m = wmm2025();
  ASSERT_FALSE(m.empty());
  const GeodeticPosition p{48.1, 11.6, 520.0};
  const sim::MagneticField a = m.field(2026.0, p);
  const sim::MagneticField b = m.field(2027.0, p);
  // Linear secular variation: the yearly difference equals the rate exactly (to rounding).
  EXPECT_NEAR(b.x_nT - a.x_nT, a.x_dot_nT_yr, 1e-8);
  EXPECT_NEAR(b.y_nT - a.y_nT, a.y_dot_nT_yr, 1e-8);
  EXPECT_NEAR(b.z_nT - a.z_nT, a.z_dot_nT_yr, 1e-8);
  EXPECT_NEAR(a.x_dot_nT_yr, b.x_dot_nT_yr, 1e-12);
  // Derived-element rates against a central difference over a short interval.
  const double dt = 1e-3;
  const sim::MagneticField lo = m.field(2026.0 - dt, p);
  const sim::MagneticField hi = m.field(2026.0 + dt, p);
  EXPECT_NEAR((hi.h_nT - lo.h_nT) / (2 * dt), a.h_dot_nT_yr, 1e-6);
  EXPECT_NEAR((hi.f_nT - lo.f_nT) / (2 * dt), a.f_dot_nT_yr, 1e-6);
  EXPECT_NEAR((hi.inclination_deg - lo.inclination_deg) / (2 * dt), a.inclination_dot_deg_yr, 1e-9);
  EXPECT_NEAR((hi.declination_deg - lo.declination_deg) / (2 * dt), a.declination_dot_deg_yr, 1e-9);
  // The NED vector accessors agree with the components.
  EXPECT_EQ(a.ned_nT(), Eigen::Vector3d(a.x_nT, a.y_nT, a.z_nT));
}

TEST(Wmm2025, EmptyModelAndInvalidLatitudeGiveNaN) {
  const MagneticFieldModel empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_TRUE(std::isnan(empty.field(2025.0, {}).f_nT));
  const MagneticFieldModel m = wmm2025();
  EXPECT_TRUE(std::isnan(m.field(2025.0, {91.0, 0.0, 0.0}).x_nT));
  EXPECT_TRUE(std::isnan(m.field(std::nan(""), {}).x_nT));
}

// --- COF errors --------------------------------------------------------------------

std::optional<io::Error> parse(const std::string& text, MagneticFieldModel& m) {
  return MagneticFieldModel::parse_cof(text, "test.cof", m);
}

// A valid degree-2 file.
const std::string kSmallCof =
    "    2025.0            TEST-2025        11/13/2024\n"
    "  1  0  -29351.8       0.0       12.0        0.0\n"
    "  1  1   -1410.8    4545.4        9.7      -21.5\n"
    "  2  0   -2556.6       0.0      -11.6        0.0\n"
    "  2  1    2951.1   -3133.6       -5.2      -27.7\n"
    "  2  2    1649.3    -815.1       -8.0      -12.1\n"
    "999999999999999999999999999999999999999999999999\n"
    "999999999999999999999999999999999999999999999999\n";

TEST(WmmCof, ASmallValidFileLoads) {
  MagneticFieldModel m;
  const auto e = parse(kSmallCof, m);
  ASSERT_FALSE(e) << e->to_string();
  EXPECT_EQ(m.max_degree(), 2);
  EXPECT_EQ(m.name(), "TEST-2025");
  // The dipole part dominates: about 30 uT at the equator.
  const double f = m.field(2025.0, {0.0, 0.0, 0.0}).f_nT;
  EXPECT_GT(f, 20000.0);
  EXPECT_LT(f, 50000.0);
}

TEST(WmmCof, MissingFileIsAnIoError) {
  MagneticFieldModel m;
  const auto e = MagneticFieldModel::load_cof(SPINROLL_SOURCE_DIR "/data/wmm2025/NO-SUCH.COF", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::io);
  EXPECT_NE(e->file.find("NO-SUCH.COF"), std::string::npos);
  EXPECT_TRUE(m.empty());
  const auto d = MagneticFieldModel::load_cof(SPINROLL_SOURCE_DIR "/data/wmm2025", m);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->kind, io::Error::Kind::io);
  EXPECT_TRUE(m.empty());
}

TEST(WmmCof, TruncatedFileNamesTheLastLine) {
  const std::string full = read_text(kCofPath);
  ASSERT_FALSE(full.empty());
  // Cut after 20 complete lines: no terminating row of 9s.
  std::size_t pos = 0;
  for (int i = 0; i < 20; ++i) pos = full.find('\n', pos) + 1;
  MagneticFieldModel m;
  auto e = parse(full.substr(0, pos), m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::data);
  EXPECT_EQ(e->line, 20u);
  EXPECT_NE(e->message.find("truncated"), std::string::npos) << e->message;
  EXPECT_TRUE(m.empty());

  // Cut in the middle of line 21: that row has too few fields.
  e = parse(full.substr(0, pos + 12), m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->line, 21u);
  EXPECT_NE(e->message.find("6 fields"), std::string::npos) << e->message;
}

TEST(WmmCof, NonNumericFieldNamesLineAndColumn) {
  std::string text = kSmallCof;
  text.replace(text.find("2951.1"), 6, "29x1.1");
  MagneticFieldModel m;
  const auto e = parse(text, m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::data);
  EXPECT_EQ(e->file, "test.cof");
  EXPECT_EQ(e->line, 5u);
  EXPECT_EQ(e->column, 3u);
  EXPECT_EQ(e->column_name, "g");
  EXPECT_EQ(e->to_string(), "test.cof:5:3 (column g): not a finite number: \"29x1.1\"");
}

TEST(WmmCof, OtherBadContentIsReportedWithItsLine) {
  struct Case {
    std::string from, to;
    std::size_t line;
    const char* words;
  };
  const std::vector<Case> cases{
      {"2025.0 ", "year ", 1, "epoch"},             // header epoch not a number
      {"-1410.8", "nan", 3, "finite"},              // non-finite value
      {"  2  1 ", "  2  3 ", 5, "order m"},         // m > n
      {"  2  1 ", "  2  2 ", 6, "repeats line 5"},  // duplicate (2, 2)
      {"  2  1    2951.1   -3133.6       -5.2      -27.7\n", "", 6, "n = 2, m = 1 is missing"},
      {"  1  0  -29351.8       0.0", "  1  0  -29351.8       5.0", 2, "m = 0"},
      {"  1  1 ", "  0  1 ", 3, "degree n"},
      {"  1  1 ", "  1.5  1 ", 3, "integer"},
  };
  for (const Case& c : cases) {
    std::string text = kSmallCof;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    MagneticFieldModel m;
    const auto e = parse(text, m);
    ASSERT_TRUE(e) << "accepted: " << c.from << " -> " << c.to;
    EXPECT_EQ(e->kind, io::Error::Kind::data);
    EXPECT_EQ(e->line, c.line) << e->to_string();
    EXPECT_NE(e->message.find(c.words), std::string::npos) << e->to_string();
  }
  MagneticFieldModel m;
  const auto e = parse("", m);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("empty"), std::string::npos);
}

// --- Normal gravity ----------------------------------------------------------------

// WGS84 defining and derived constants (NIMA TR8350.2, 3rd ed., tables 3.1 and 3.4).
constexpr double kA = 6378137.0;
constexpr double kF = 1.0 / 298.257223563;
constexpr double kGM = 3.986004418e14;
constexpr double kOmega = 7.292115e-5;
constexpr double kGammaEquator = 9.7803253359;
constexpr double kGammaPole = 9.8321849378;

double deg(double d) {
  return d * std::numbers::pi / 180.0;
}

// Somigliana's closed form on the ellipsoid (TR8350.2 eq. 4-1).
double somigliana(double lat_deg) {
  const double b = kA * (1.0 - kF);
  const double e2 = kF * (2.0 - kF);
  const double k = b * kGammaPole / (kA * kGammaEquator) - 1.0;
  const double s2 = std::pow(std::sin(deg(lat_deg)), 2);
  return kGammaEquator * (1.0 + k * s2) / std::sqrt(1.0 - e2 * s2);
}

TEST(EarthGravity, Wgs84NormalGravityOnTheEllipsoid) {
  const Eigen::Vector3d eq = sim::normal_gravity_ned_m_s2({0.0, 0.0, 0.0});
  EXPECT_NEAR(eq.z(), kGammaEquator, 1e-9);
  EXPECT_NEAR(eq.x(), 0.0, 1e-12);
  EXPECT_EQ(eq.y(), 0.0);
  EXPECT_NEAR(sim::normal_gravity_ned_m_s2({90.0, 0.0, 0.0}).z(), kGammaPole, 1e-9);
  EXPECT_NEAR(sim::normal_gravity_ned_m_s2({-90.0, 123.0, 0.0}).z(), kGammaPole, 1e-9);
  for (double lat = -85.0; lat <= 85.0; lat += 17.0) {
    const Eigen::Vector3d g = sim::normal_gravity_ned_m_s2({lat, 10.0, 0.0});
    EXPECT_NEAR(g.z(), somigliana(lat), 1e-9) << lat;
    EXPECT_NEAR(g.x(), 0.0, 1e-12) << lat;  // along the ellipsoid normal on the surface
    // Longitude does not matter.
    EXPECT_EQ(g, sim::normal_gravity_ned_m_s2({lat, -170.0, 0.0}));
  }
}

TEST(EarthGravity, DecreasesWithHeightAtTheFreeAirGradient) {
  const double m = kOmega * kOmega * kA * kA * kA * (1.0 - kF) / kGM;
  for (double lat : {0.0, 30.0, 45.0, 60.0, 90.0}) {
    const double s2 = std::pow(std::sin(deg(lat)), 2);
    const double g0 = sim::normal_gravity_ned_m_s2({lat, 0.0, 0.0}).z();
    for (double h : {100.0, 1000.0, 10000.0}) {
      const Eigen::Vector3d g = sim::normal_gravity_ned_m_s2({lat, 0.0, h});
      // About 3.086e-6 s^-2 per metre (3.088e-6 at the equator to 3.083e-6 at the poles),
      // the mean over 10 km a little less (the h^2 term).
      const double tol_gradient = h <= 1000.0 ? 0.005e-6 : 0.015e-6;
      EXPECT_NEAR((g0 - g.norm()) / h, 3.086e-6, tol_gradient) << lat << ' ' << h;
      // Second-order series in h (TR8350.2 eq. 4-3). It drops O(f^2) terms of the
      // gradient: they amount to at most 1e-7 m/s^2 per km of height (at the equator).
      const double series =
          g0 * (1.0 - 2.0 / kA * (1.0 + kF + m - 2.0 * kF * s2) * h + 3.0 * h * h / (kA * kA));
      EXPECT_NEAR(g.norm(), series, 1.2e-10 * h) << lat << ' ' << h;
      // The plumb line of normal gravity leans off the ellipsoid normal by < 1e-5 rad here.
      EXPECT_LT(std::fabs(g.x()) / g.norm(), 1e-5) << lat << ' ' << h;
      EXPECT_EQ(g.y(), 0.0);
    }
  }
  // ENU is the same vector with the axes renamed.
  const Eigen::Vector3d ned = sim::normal_gravity_ned_m_s2({45.0, 0.0, 5000.0});
  const Eigen::Vector3d enu = sim::normal_gravity_enu_m_s2({45.0, 0.0, 5000.0});
  EXPECT_EQ(enu, Eigen::Vector3d(ned.y(), ned.x(), -ned.z()));
  EXPECT_LT(enu.z(), 0.0);
}

// --- Local -> reference rotation ---------------------------------------------------

void expect_rotation(const Eigen::Matrix3d& r, const std::string& what) {
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14) << what;
  EXPECT_NEAR(r.determinant(), 1.0, 1e-14) << what;  // right-handed
}

TEST(EarthFrame, LocalToReferenceFollowsTheContract) {
  const GeodeticPosition where{52.0, 13.0, 0.0};
  const Eigen::Vector3d g_ned = sim::normal_gravity_ned_m_s2(where);
  const Eigen::Vector3d g_enu = sim::normal_gravity_enu_m_s2(where);
  for (double az : {0.0, 30.0, 90.0, 135.0, 180.0, 251.0, 359.0, -45.0}) {
    for (double el : {-75.0, -30.0, 0.0, 10.0, 45.0, 89.0}) {
      const std::string what = "az " + std::to_string(az) + ", el " + std::to_string(el);
      const Eigen::Matrix3d r = sim::ned_to_reference(az, el);
      expect_rotation(r, what);
      // The spin axis maps to +x.
      const Eigen::Vector3d axis = sim::spin_axis_ned(az, el);
      EXPECT_LT((r * axis - Eigen::Vector3d::UnitX()).norm(), 1e-14) << what;
      // Gravity's transverse part maps to -z: no y component, negative z.
      const Eigen::Vector3d g_ref = r * g_ned;
      EXPECT_NEAR(g_ref.y(), 0.0, 1e-13) << what;
      EXPECT_LT(g_ref.z(), 0.0) << what;
      EXPECT_NEAR(g_ref.z(), -g_ned.norm() * std::cos(deg(el)), 1e-12) << what;
      // Its axial part is -g sin(el): an upward-pointing axis has gravity along -x.
      EXPECT_NEAR(g_ref.x(), -g_ned.norm() * std::sin(deg(el)), 1e-12) << what;
      // ENU input gives the same reference vector.
      const Eigen::Matrix3d r_enu = sim::enu_to_reference(az, el);
      expect_rotation(r_enu, what);
      EXPECT_LT((r_enu * g_enu - g_ref).norm(), 1e-13) << what;
    }
  }
}

TEST(EarthFrame, HorizontalAxisNorthHasYWestAndZUp) {
  const Eigen::Matrix3d r = sim::ned_to_reference(0.0, 0.0);
  EXPECT_LT((r.row(0).transpose() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);   // x north
  EXPECT_LT((r.row(1).transpose() - Eigen::Vector3d(0, -1, 0)).norm(), 1e-15);  // y west
  EXPECT_LT((r.row(2).transpose() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);  // z up
  // Axis east: y = up x east = north.
  const Eigen::Matrix3d e = sim::ned_to_reference(90.0, 0.0);
  EXPECT_LT((e.row(1).transpose() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
}

TEST(EarthFrame, VerticalAxisUsesTheLimitConvention) {
  for (double az : {0.0, 60.0, 180.0, 270.0}) {
    const Eigen::Vector3d h(std::cos(deg(az)), std::sin(deg(az)), 0.0);
    for (double el : {90.0, -90.0}) {
      const std::string what = "az " + std::to_string(az) + ", el " + std::to_string(el);
      const Eigen::Matrix3d r = sim::ned_to_reference(az, el);
      expect_rotation(r, what);
      EXPECT_LT((r.row(0).transpose() - Eigen::Vector3d(0, 0, el > 0 ? -1.0 : 1.0)).norm(), 1e-15)
          << what;
      // z horizontal, opposite to the azimuth for an upward axis, toward it for a downward one.
      const Eigen::Vector3d z = r.row(2).transpose();
      EXPECT_LT((z - (el > 0 ? -h : h)).norm(), 1e-15) << what;
      // Continuous with elevations just off the vertical.
      const Eigen::Matrix3d near = sim::ned_to_reference(az, el > 0 ? 89.999 : -89.999);
      EXPECT_LT((near - r).norm(), 1e-4) << what;
    }
  }
}

TEST(EarthFrame, MagneticFieldInTheReferenceFrame) {
  // The reference-frame field a simulator would feed the magnetometer model: an axis
  // pointing magnetic-east-ish and horizontal sees the horizontal field transverse.
  const MagneticFieldModel m = wmm2025();
  ASSERT_FALSE(m.empty());
  const GeodeticPosition where{48.0, 11.0, 500.0};
  const sim::MagneticField b = m.field(2026.0, where);
  const Eigen::Matrix3d r = sim::ned_to_reference(b.declination_deg + 90.0, 0.0);
  const Eigen::Vector3d b_ref = r * b.ned_nT();
  EXPECT_NEAR(b_ref.norm(), b.f_nT, 1e-9);
  EXPECT_NEAR(b_ref.x(), 0.0, 1e-9);      // the horizontal field is across the axis
  EXPECT_NEAR(b_ref.y(), b.h_nT, 1e-9);   // y = up x (magnetic east) = magnetic north
  EXPECT_NEAR(b_ref.z(), -b.z_nT, 1e-9);  // z up, the field points down (north)
}

}  // namespace
}  // namespace spinroll
