#include "spinroll/estimation/plausibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace spinroll {
namespace {

// A scale-factor error beyond this no MEMS gyro has.
constexpr double kMaxPlausibleScaleError = 0.3;
// deg/s read as rad/s: the gyro turns this many times faster than it should.
constexpr double kDegreesPerRadian = 57.29577951308232;
// The gyro's turning against the magnetometer's: a unit or axis mistake when it differs
// from 1 by more than this fraction (tuning.hpp).
constexpr double kRatioTolerance = kGyroRatioTolerance;
// Most of a source's corrections rejected.
constexpr double kMaxRejectedFraction = 0.5;
// The estimate not ok for more than this fraction of the rows after its first ok one.
constexpr double kMaxNotOkFraction = 0.05;

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

}  // namespace

std::vector<PlausibilityWarning> plausibility_warnings(const EstimateSummary& s) {
  std::vector<PlausibilityWarning> w;
  const auto& c = s.counts;
  bool unit_or_axis = false;
  if (const auto r = s.measured.gyro_per_magnetometer) {
    if (std::fabs(*r / kDegreesPerRadian - 1.0) < kRatioTolerance) {
      w.push_back({"gyro_unit", "gyro_x",
                   "the gyro turns " + number(*r) +
                       " times as far as the magnetometer's roll: gyro_x looks like deg/s; "
                       "the log's gyro_x is rad/s (convert it, or name its unit in the header, "
                       "docs/formats.md section 6)"});
      unit_or_axis = true;
    } else if (std::fabs(-*r - 1.0) < kRatioTolerance) {
      w.push_back({"gyro_sign", "gyro_x",
                   "the gyro turns the other way than the magnetometer's roll (ratio " +
                       number(*r) +
                       "): gyro_x must be positive with the roll (docs/formats.md section 1), "
                       "or mag_y and mag_z are swapped or one of them has the other sign"});
      unit_or_axis = true;
    } else if (std::fabs(*r - 1.0) > kRatioTolerance) {
      w.push_back({"gyro_scale", "gyro_x",
                   "the gyro turns " + number(*r) +
                       " times as far as the magnetometer's roll: check gyro_x's unit and axis "
                       "(the spin axis is x)"});
      unit_or_axis = true;
    }
  }
  if (!unit_or_axis && std::fabs(s.final_errors.scale_error) > kMaxPlausibleScaleError)
    w.push_back({"scale_error", "gyro_x",
                 "the scale-factor estimate " + number(s.final_errors.scale_error) +
                     " is beyond any MEMS gyro (|k| > 0.3): check gyro_x's unit and axis"});
  const auto share = [](std::uint64_t part, std::uint64_t whole) {
    return static_cast<double>(part) / static_cast<double>(std::max<std::uint64_t>(whole, 1));
  };
  // A source most of whose corrections were rejected (at least `min_updates` of them).
  const auto rejected = [&](const char* check, const char* key, std::uint64_t rejected_n,
                            std::uint64_t accepted_n, std::uint64_t min_updates, const char* what) {
    const std::uint64_t all = rejected_n + accepted_n;
    if (all < min_updates || !(share(rejected_n, all) > kMaxRejectedFraction)) return;
    w.push_back(
        {check, key, std::to_string(rejected_n) + " of " + std::to_string(all) + " " + what});
  };
  rejected("mag_rejected", "[magnetometer]", c.mag_rejected, c.mag_accepted, 100,
           "magnetometer corrections rejected: its calibration, delay or axes disagree with "
           "the gyro (check [magnetometer] and mag_y, mag_z)");
  rejected("optical_rejected", "[optical]", c.optical_rejected, c.optical_accepted, 50,
           "optical corrections rejected: check [optical] sensor_angles_deg and the light "
           "sensors' columns");
  rejected("acc_rejected", "accelerometer.radius_m", c.acc_rejected, c.acc_accepted, 100,
           "accelerometer corrections rejected: the accelerometers disagree with the other "
           "sources (check accelerometer.radius_m and the unit m/s^2 of acc_y, acc_z)");
  if (s.arrival_stamps_not_rebuilt)
    w.push_back({"arrival_stamps", "timing.restamp",
                 "the gyro's stamps come in bursts from t = " + number(s.arrival_stamps_found_t_s) +
                     " s on: a host's arrival stamps, which a stream does not rebuild by "
                     "default; every row after that is inconsistent (timing.restamp = \"on\" "
                     "rebuilds the instants as the rows come, with the restamper's latency; "
                     "offline, estimate rebuilds them)"});
  if (c.gyro_rows > 0 && share(c.unhealthy_scored, c.gyro_rows) > kMaxNotOkFraction)
    w.push_back({"health", "health",
                 std::to_string(c.unhealthy_scored) + " of " + std::to_string(c.gyro_rows) +
                     " scored estimate rows (after the first 'ok' one or the first 10 s) are not "
                     "'ok' (the health column "
                     "says which and why)"});
  return w;
}

}  // namespace spinroll
