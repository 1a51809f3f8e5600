#include "spinroll/config/estimator_keys.hpp"

#include <algorithm>
#include <cstddef>
#include <type_traits>

namespace spinroll::config {
namespace {

using S = EstimatorSettings;
using io::LogLimits;

/// get and set of the member `Member` of the part `Part` of the settings.
template <auto Part, auto Member>
KeyValue get_member(const S& s) {
  using T = std::remove_cvref_t<decltype((s.*Part).*Member)>;
  return KeyValue(std::in_place_type<T>, (s.*Part).*Member);
}
template <auto Part, auto Member>
void set_member(S& s, const KeyValue& v) {
  using T = std::remove_cvref_t<decltype((s.*Part).*Member)>;
  (s.*Part).*Member = std::get<T>(v);
}

/// A key whose word names an enum value: the enum's values in the order of `Words`; a
/// word not among them (an invalid file, reported) is the first.
template <auto Part, auto Member, const auto& Words>
KeyValue get_word(const S& s) {
  return KeyValue(std::in_place_type<std::string>,
                  Words[static_cast<std::size_t>((s.*Part).*Member)]);
}
template <auto Part, auto Member, const auto& Words>
void set_word(S& s, const KeyValue& v) {
  using E = std::remove_cvref_t<decltype((s.*Part).*Member)>;
  const auto at = std::find(std::begin(Words), std::end(Words), std::get<std::string>(v));
  (s.*Part).*Member =
      static_cast<E>(at == std::end(Words) ? 0 : std::distance(std::begin(Words), at));
}

/// timing.<sensor>_rate_hz.
template <std::size_t I>
KeyValue get_rate(const S& s) {
  return KeyValue(std::in_place_type<std::optional<double>>, s.timing.nominal_rate_hz[I]);
}
template <std::size_t I>
void set_rate(S& s, const KeyValue& v) {
  s.timing.nominal_rate_hz[I] = std::get<std::optional<double>>(v);
}

#define SPINROLL_MEMBER(part, member) \
  .get = get_member<&S::part, &member>, .set = set_member<&S::part, &member>
#define SPINROLL_WORD(part, member, words) \
  .get = get_word<&S::part, &member, words>, .set = set_word<&S::part, &member, words>

constexpr std::string_view kModes[] = {"filter", "gyro_only", "magnetometer_only"};
constexpr std::string_view kScalars[] = {"double", "float"};
constexpr std::string_view kGyroOutputs[] = {"rate", "interval_mean"};
constexpr std::string_view kCalibrations[] = {"auto", "fixed", "none"};
constexpr std::string_view kOpticalModes[] = {"auto", "events", "resolver"};
constexpr std::string_view kRestampModes[] = {"auto", "on", "off"};

// Other names (docs/formats.md section 6.2): the names the configuration used first, and
// the scenario's names of the same quantities.
constexpr KeyAlias kArw[] = {{"arw", true}};
constexpr KeyAlias kScaleRw[] = {{"scale_rw"}};
constexpr KeyAlias kBiasRw[] = {{"bias_rw_rad_s"}, {"rate_random_walk"}};
constexpr KeyAlias kRange[] = {{"range"}};
constexpr KeyAlias kSaturatedRw[] = {{"saturated_rate_rw"}};

constexpr double k2Pow53 = 9007199254740992.0;

const EstimatorKey kKeys[] = {
    {.section = "estimator",
     .name = "mode",
     .words = kModes,
     .reset_word = "filter",
     .get = [](const S& s) { return KeyValue(std::string(kModes[static_cast<int>(s.mode)])); },
     .set =
         [](S& s, const KeyValue& v) {
           const auto& w = std::get<std::string>(v);
           s.mode = w == "gyro_only"           ? EstimatorMode::gyro_only
                    : w == "magnetometer_only" ? EstimatorMode::magnetometer_only
                                               : EstimatorMode::filter;
         }},
    {.section = "estimator",
     .name = "scalar",
     .words = kScalars,
     .reset_word = "double",
     .get = [](const S& s) { return KeyValue(std::string(kScalars[static_cast<int>(s.scalar)])); },
     .set =
         [](S& s, const KeyValue& v) {
           s.scalar = std::get<std::string>(v) == "float" ? EstimatorScalar::single_precision
                                                          : EstimatorScalar::double_precision;
         }},

    {.section = "gyro",
     .name = "output",
     .words = kGyroOutputs,
     .reset_word = "rate",
     .report_order = 1,
     SPINROLL_WORD(gyro, GyroSettings::output, kGyroOutputs)},
    {.section = "gyro",
     .name = "delay_s",
     .unit = "s",
     .lo = -kMaxDelayS,
     .hi = kMaxDelayS,
     .report_order = 2,
     SPINROLL_MEMBER(gyro, GyroSettings::delay_s)},
    {.section = "gyro",
     .name = "noise_sigma_rad_s",
     .unit = "rad/s",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e4,
     .lo_open = true,
     .report_order = 3,
     SPINROLL_MEMBER(gyro, GyroSettings::noise_sigma_rad_s)},
    {.section = "gyro",
     .name = "arw_rad_s_sqrt_hz",
     .unit = "rad/s/sqrt(Hz)",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e4,
     .lo_open = true,
     .aliases = kArw,
     .report_order = 4,
     SPINROLL_MEMBER(gyro, GyroSettings::arw_rad_s_sqrt_hz)},
    {.section = "gyro",
     .name = "scale_rw_per_sqrt_s",
     .unit = "1/sqrt(s)",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 10.0,
     .aliases = kScaleRw,
     .report_order = 5,
     SPINROLL_MEMBER(gyro, GyroSettings::scale_rw)},
    {.section = "gyro",
     .name = "bias_rw_rad_s_sqrt_s",
     .unit = "rad/s/sqrt(s)",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e4,
     .aliases = kBiasRw,
     .report_order = 6,
     SPINROLL_MEMBER(gyro, GyroSettings::bias_rw_rad_s)},
    {.section = "gyro",
     .name = "initial_bias_rad_s",
     .unit = "rad/s",
     .unit_strings = true,
     .lo = -1e4,
     .hi = 1e4,
     .report_order = 7,
     SPINROLL_MEMBER(gyro, GyroSettings::initial_bias_rad_s)},
    {.section = "gyro",
     .name = "initial_scale_error",
     .unit = "1",
     .unit_strings = true,
     .lo = -0.9,
     .hi = 10.0,
     .report_order = 8,
     SPINROLL_MEMBER(gyro, GyroSettings::initial_scale_error)},
    {.section = "gyro",
     .name = "initial_bias_sigma_rad_s",
     .unit = "rad/s",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e4,
     .lo_open = true,
     .report_order = 9,
     SPINROLL_MEMBER(gyro, GyroSettings::initial_bias_sigma_rad_s)},
    {.section = "gyro",
     .name = "initial_scale_sigma",
     .unit = "1",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 10.0,
     .lo_open = true,
     .report_order = 10,
     SPINROLL_MEMBER(gyro, GyroSettings::initial_scale_sigma)},
    {.section = "gyro",
     .name = "range_rad_s",
     .unit = "rad/s",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e8,
     .lo_open = true,
     .aliases = kRange,
     .report_order = 11,
     SPINROLL_MEMBER(gyro, GyroSettings::range_rad_s)},
    {.section = "gyro",
     .name = "detect_saturation",
     .report_order = 12,
     SPINROLL_MEMBER(gyro, GyroSettings::detect_saturation)},
    {.section = "gyro",
     .name = "saturated_rate_rw_rad_s_sqrt_s",
     .unit = "rad/s/sqrt(s)",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e8,
     .lo_open = true,
     .aliases = kSaturatedRw,
     .report_order = 13,
     SPINROLL_MEMBER(gyro, GyroSettings::saturated_rate_rw)},

    {.section = "magnetometer",
     .name = "enabled",
     .report_order = 14,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::enabled)},
    {.section = "magnetometer",
     .name = "noise_sigma",
     .unit = "calibrated units",
     .lo = 0.0,
     .hi = 1e15,
     .lo_open = true,
     .report_order = 18,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::noise_sigma)},
    {.section = "magnetometer",
     .name = "offset",
     .unit = "log units",
     .report_order = 16,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::offset)},
    {.section = "magnetometer",
     .name = "soft_iron",
     .report_order = 17,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::soft_iron)},
    // Read after offset and soft_iron: "fixed" when either is given (estimator_config.cpp).
    {.section = "magnetometer",
     .name = "calibration",
     .words = kCalibrations,
     .reset_word = "auto",
     .report_order = 15,
     SPINROLL_WORD(magnetometer, MagnetometerSettings::calibration, kCalibrations)},
    {.section = "magnetometer",
     .name = "expected_strength",
     .unit = "log units",
     .lo = 0.0,
     .hi = 1e15,
     .lo_open = true,
     .report_order = 19,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::expected_strength)},
    {.section = "magnetometer",
     .name = "disturbance_fraction",
     .unit = "1",
     .lo = 0.0,
     .hi = 10.0,
     .lo_open = true,
     .report_order = 21,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::disturbance_fraction)},
    {.section = "magnetometer",
     .name = "recalibrate_after_s",
     .unit = "s",
     .lo = 0.0,
     .hi = 1e10,
     .report_order = 22,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::recalibrate_after_s)},
    {.section = "magnetometer",
     .name = "refine_every_s",
     .unit = "s",
     .lo = 0.0,
     .hi = 1e10,
     .report_order = 23,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::refine_every_s)},
    {.section = "magnetometer",
     .name = "refine_window_s",
     .unit = "s",
     .lo = 0.0,
     .hi = 1e10,
     .lo_open = true,
     .report_order = 24,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::refine_window_s)},
    {.section = "magnetometer",
     .name = "delay_s",
     .unit = "s",
     .lo = -1.0,
     .hi = 1.0,
     .report_order = 25,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::delay_s)},
    {.section = "magnetometer",
     .name = "min_field_fraction",
     .unit = "1",
     .lo = 0.0,
     .hi = 1.0,
     .report_order = 20,
     SPINROLL_MEMBER(magnetometer, MagnetometerSettings::min_field_fraction)},

    {.section = "gate",
     .name = "sigma",
     .unit = "sigma",
     .lo = 0.0,
     .hi = 1e6,
     .report_order = 39,
     SPINROLL_MEMBER(gate, GateSettings::sigma)},
    {.section = "gate",
     .name = "reacquire_after_s",
     .unit = "s",
     .lo = 0.0,
     .hi = 1e10,
     .report_order = 40,
     SPINROLL_MEMBER(gate, GateSettings::reacquire_after_s)},

    {.section = "warmup",
     .name = "gyro_samples",
     .lo = 0,
     .hi = 1e7,
     .report_order = 41,
     SPINROLL_MEMBER(warmup, WarmupSettings::gyro_samples)},
    {.section = "warmup",
     .name = "mag_samples",
     .lo = 0,
     .hi = 1e7,
     .report_order = 42,
     SPINROLL_MEMBER(warmup, WarmupSettings::mag_samples)},
    {.section = "warmup",
     .name = "max_rows",
     .lo = 0,
     .hi = 1e7,
     .report_order = 43,
     SPINROLL_MEMBER(warmup, WarmupSettings::max_rows)},

    {.section = "accelerometer",
     .name = "radius_m",
     .unit = "m",
     .lo = 0.0,
     .hi = 1e3,
     .report_order = 35,
     SPINROLL_MEMBER(geometry, Geometry::accelerometer_radius_m)},
    {.section = "accelerometer",
     .name = "enabled",
     .report_order = 34,
     SPINROLL_MEMBER(accelerometer, AccelerometerSourceSettings::enabled)},
    {.section = "accelerometer",
     .name = "noise_sigma_m_s2",
     .unit = "m/s^2",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e12,
     .lo_open = true,
     .report_order = 36,
     SPINROLL_MEMBER(accelerometer, AccelerometerSourceSettings::noise_sigma_m_s2)},
    {.section = "accelerometer",
     .name = "range_m_s2",
     .unit = "m/s^2",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e12,
     .lo_open = true,
     .aliases = kRange,
     .report_order = 38,
     SPINROLL_MEMBER(accelerometer, AccelerometerSourceSettings::range_m_s2)},
    {.section = "accelerometer",
     .name = "delay_s",
     .unit = "s",
     .lo = -1.0,
     .hi = 1.0,
     .lo_open = true,
     .report_order = 37,
     SPINROLL_MEMBER(accelerometer, AccelerometerSourceSettings::delay_s)},

    {.section = "optical",
     .name = "sensor_angles_deg",
     .unit = "deg",
     .report_order = 32,
     SPINROLL_MEMBER(geometry, Geometry::light_sensor_angles_deg)},
    {.section = "optical",
     .name = "enabled",
     .report_order = 26,
     SPINROLL_MEMBER(optical, OpticalSourceSettings::enabled)},
    {.section = "optical",
     .name = "mode",
     .words = kOpticalModes,
     .reset_word = "auto",
     .report_order = 27,
     SPINROLL_WORD(optical, OpticalSourceSettings::mode, kOpticalModes)},
    {.section = "optical",
     .name = "noise_sigma",
     .unit = "log units",
     .lo = 0.0,
     .hi = 1e15,
     .lo_open = true,
     .report_order = 29,
     SPINROLL_MEMBER(optical, OpticalSourceSettings::noise_sigma)},
    {.section = "optical",
     .name = "delay_s",
     .unit = "s",
     .lo = -1.0,
     .hi = 1.0,
     .report_order = 31,
     SPINROLL_MEMBER(optical, OpticalSourceSettings::delay_s)},
    {.section = "optical",
     .name = "max_offset_rad",
     .unit = "rad",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 3.0,
     .lo_open = true,
     .report_order = 30,
     SPINROLL_MEMBER(optical, OpticalSourceSettings::max_offset_rad)},
    {.section = "optical",
     .name = "sensors",
     .report_order = 28,
     SPINROLL_MEMBER(optical, OpticalSourceSettings::use_sensor)},
    {.section = "optical",
     .name = "source_angle_deg",
     .unit = "deg",
     .report_order = 33,
     SPINROLL_MEMBER(geometry, Geometry::light_source_angle_deg)},
    {.section = "encoder",
     .name = "counts_per_rev",
     .lo = 1,
     .hi = 1e9,
     .report_order = 44,
     SPINROLL_MEMBER(geometry, Geometry::encoder_counts_per_rev)},

    // Plausibility limits of the log's values (docs/limits.md).
    {.section = "limits",
     .name = "time_s",
     .unit = "s",
     .lo = 0.0,
     .hi = k2Pow53,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::time_s)},
    {.section = "limits",
     .name = "rate_rad_s",
     .unit = "rad/s",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e8,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::rate_rad_s)},
    {.section = "limits",
     .name = "acceleration_m_s2",
     .unit = "m/s^2",
     .unit_strings = true,
     .lo = 0.0,
     .hi = 1e12,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::acceleration_m_s2)},
    {.section = "limits",
     .name = "magnetic",
     .unit = "log unit",
     .lo = 0.0,
     .hi = 1e15,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::magnetic)},
    {.section = "limits",
     .name = "light",
     .unit = "log unit",
     .lo = 0.0,
     .hi = 1e15,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::light)},
    {.section = "limits",
     .name = "encoder_counts",
     .unit = "counts",
     .lo = 0.0,
     .hi = k2Pow53,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::encoder_counts)},
    {.section = "limits",
     .name = "roll_rad",
     .unit = "rad",
     .lo = 0.0,
     .hi = 1e18,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::roll_rad)},
    {.section = "limits",
     .name = "scale_error",
     .unit = "1",
     .lo = 0.0,
     .hi = 1e6,
     .lo_open = true,
     SPINROLL_MEMBER(limits, LogLimits::scale_error)},

    // Sample instants from arrival stamps (docs/timing.md).
    {.section = "timing",
     .name = "restamp",
     .words = kRestampModes,
     .report_order = 45,
     .get =
         [](const S& s) { return KeyValue(std::string(timing::restamp_mode_name(s.timing.mode))); },
     .set =
         [](S& s, const KeyValue& v) {
           s.timing.mode = timing::restamp_mode_from_name(std::get<std::string>(v))
                               .value_or(timing::RestampMode::automatic);
         }},
    {.section = "timing",
     .name = "lookahead_s",
     .lo = 1e-3,
     .hi = 3600.0,
     .report_order = 46,
     SPINROLL_MEMBER(timing, timing::RestampSettings::lookahead_s)},
    {.section = "timing",
     .name = "lookahead_reads",
     .lo = 1,
     .hi = 1e6,
     .report_order = 47,
     .get = [](const S& s) { return KeyValue(static_cast<int>(s.timing.lookahead_bursts)); },
     .set =
         [](S& s, const KeyValue& v) {
           s.timing.lookahead_bursts = static_cast<std::size_t>(std::get<int>(v));
         }},
    {.section = "timing",
     .name = "detect_s",
     .lo = 1e-3,
     .hi = 3600.0,
     .report_order = 48,
     SPINROLL_MEMBER(timing, timing::RestampSettings::detect_s)},
    // timing.<sensor>_rate_hz, in the order of timing::Sensor.
    {.section = "timing",
     .name = "gyro_rate_hz",
     .lo = 0.0,
     .hi = 1e7,
     .lo_open = true,
     .report_order = 49,
     .get = get_rate<0>,
     .set = set_rate<0>},
    {.section = "timing",
     .name = "accelerometer_rate_hz",
     .lo = 0.0,
     .hi = 1e7,
     .lo_open = true,
     .report_order = 50,
     .get = get_rate<1>,
     .set = set_rate<1>},
    {.section = "timing",
     .name = "magnetometer_rate_hz",
     .lo = 0.0,
     .hi = 1e7,
     .lo_open = true,
     .report_order = 51,
     .get = get_rate<2>,
     .set = set_rate<2>},
    {.section = "timing",
     .name = "light_rate_hz",
     .lo = 0.0,
     .hi = 1e7,
     .lo_open = true,
     .report_order = 52,
     .get = get_rate<3>,
     .set = set_rate<3>},
    {.section = "timing",
     .name = "encoder_rate_hz",
     .lo = 0.0,
     .hi = 1e7,
     .lo_open = true,
     .report_order = 53,
     .get = get_rate<4>,
     .set = set_rate<4>},
};

#undef SPINROLL_MEMBER
#undef SPINROLL_WORD

constexpr std::string_view kSections[] = {"estimator", "gyro",          "magnetometer", "gate",
                                          "warmup",    "accelerometer", "optical",      "encoder",
                                          "limits",    "timing"};

}  // namespace

std::span<const EstimatorKey> estimator_keys() noexcept {
  return kKeys;
}

std::span<const std::string_view> estimator_sections() noexcept {
  return kSections;
}

const EstimatorKey* find_estimator_key(std::string_view section, std::string_view name) noexcept {
  for (const EstimatorKey& k : kKeys)
    if (k.section == section && k.name == name) return &k;
  return nullptr;
}

}  // namespace spinroll::config
