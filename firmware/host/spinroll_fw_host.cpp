// The host side of the firmware replay (scripts/fw-replay, scripts/firmware-test):
//   spinroll_fw_host pack LOG.csv STREAM.bin [--config FILTER.toml]
//       the log as the replay stream, with the firmware's configuration: the tuning the
//       desktop estimator finds for the log (noise levels, calibration, delays), as a bench
//       calibration of the board would give it
//   spinroll_fw_host run STREAM.bin OUT.bin
//       the replay through the firmware library built for the host (float, as on the target)
//   spinroll_fw_host unpack LOG.csv OUT.bin EST.csv
//       the replay's output as an estimate file (docs/formats.md section 3)
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "replay.h"
#include "spinroll/config/estimator_config.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/io/estimate_file.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll_fw.h"

namespace {

using spinroll::io::Channel;

class NullSink final : public spinroll::EstimateSink {
 public:
  void row(const spinroll::EstimateRow&) override {}
};

int fail(const std::string& message) {
  std::fprintf(stderr, "spinroll_fw_host: %s\n", message.c_str());
  return 1;
}

/// The firmware's configuration for the settings `s` and the desktop's tuning `t`.
spinroll_fw_config firmware_config(const spinroll::EstimatorSettings& s, const spinroll::Tuning& t,
                                   bool has_mag, bool has_light, bool has_acc) {
  spinroll_fw_config c;
  spinroll_fw_default_config(&c);
  const auto f = [](double v) { return static_cast<float>(v); };
  c.gyro_sigma_rad_s = f(t.gyro_sigma_rad_s);
  c.gyro_dt_s = f(t.gyro_dt_s);
  c.gyro_scale_rw = f(s.gyro.scale_rw);
  c.gyro_bias_rw_rad_s = f(s.gyro.bias_rw_rad_s);
  c.initial_bias_rad_s = f(s.gyro.initial_bias_rad_s);
  c.initial_scale_error = f(s.gyro.initial_scale_error);
  c.initial_bias_sigma_rad_s = f(s.gyro.initial_bias_sigma_rad_s);
  c.initial_scale_sigma = f(s.gyro.initial_scale_sigma);
  c.gyro_delay_s = f(t.gyro_delay_s);
  c.gyro_range_rad_s = f(s.gyro.range_rad_s.value_or(0.0));
  c.saturated_rate_rw = f(s.gyro.saturated_rate_rw.value_or(0.0));
  c.gyro_interval_mean = s.gyro.output == spinroll::GyroSettings::Output::interval_mean ? 1 : 0;
  c.detect_saturation = s.gyro.detect_saturation ? 1 : 0;

  c.mag_enabled = s.magnetometer.enabled && t.mag_usable && has_mag ? 1 : 0;
  for (std::size_t i = 0; i < 2; ++i) c.mag_offset[i] = f(t.mag_calibration.offset[i]);
  for (std::size_t i = 0; i < 4; ++i) c.mag_soft_iron[i] = f(t.mag_calibration.soft_iron[i]);
  c.mag_noise_sigma = f(t.mag_sigma);
  c.mag_field_strength = f(t.mag_field_strength);
  c.mag_min_field_fraction = f(s.magnetometer.min_field_fraction);
  c.mag_disturbance_fraction = f(s.magnetometer.disturbance_fraction);
  c.mag_variance_scale = f(t.mag_variance_scale);
  c.mag_delay_s = f(t.mag_delay_s);

  using Mode = spinroll::OpticalSourceSettings::Mode;
  c.optical_enabled =
      s.optical.enabled && (s.optical.use_sensor[0] || s.optical.use_sensor[1]) && has_light ? 1
                                                                                             : 0;
  c.optical_mode = s.optical.mode == Mode::resolver ? SPINROLL_FW_OPTICAL_RESOLVER
                   : s.optical.mode == Mode::events ? SPINROLL_FW_OPTICAL_EVENTS
                                                    : SPINROLL_FW_OPTICAL_AUTOMATIC;
  c.light_max_offset_rad = f(s.optical.max_offset_rad);
  constexpr double kDeg = spinroll::kPi<double> / 180.0;
  for (std::size_t i = 0; i < 2; ++i) {
    c.light_noise_sigma[i] = f(t.light_sigma[i]);
    c.light_sensor_angle_rad[i] = f(s.geometry.light_sensor_angles_deg[i] * kDeg);
  }
  c.light_source_configured = s.geometry.light_source_angle_deg ? 1 : 0;
  c.light_source_rad = f(s.geometry.light_source_angle_deg.value_or(0.0) * kDeg);
  c.light_delay_s = f(s.optical.delay_s);
  c.acc_enabled =
      s.accelerometer.enabled && s.geometry.accelerometer_radius_m > 0.0 && has_acc ? 1 : 0;
  c.acc_radius_m = f(s.geometry.accelerometer_radius_m);
  c.acc_noise_sigma_m_s2 = f(t.acc_sigma_m_s2);
  c.acc_delay_s = f(t.acc_delay_s);
  c.acc_range_m_s2 = f(s.accelerometer.range_m_s2.value_or(0.0));
  c.gate_sigma = f(s.gate.sigma);
  c.reacquire_after_s = f(s.gate.reacquire_after_s);
  return c;
}

/// Reads every row of the log (truth columns left out).
std::optional<std::string> read_log(const std::string& path,
                                    std::vector<spinroll::io::LogRow>& rows, bool& has_mag,
                                    bool& has_light, bool& has_acc) {
  spinroll::io::SensorLogReader reader;
  if (const auto e = reader.open(path, false)) return e->to_string();
  has_mag = reader.has_column(Channel::mag_y) && reader.has_column(Channel::mag_z);
  has_light = reader.has_column(Channel::light_1) || reader.has_column(Channel::light_2);
  has_acc = reader.has_column(Channel::acc_y) && reader.has_column(Channel::acc_z);
  spinroll::io::LogRow row;
  for (;;) {
    const auto status = reader.next(row);
    if (status == spinroll::io::ReadStatus::end) return std::nullopt;
    if (status == spinroll::io::ReadStatus::error) return reader.error().to_string();
    rows.push_back(row);
  }
}

int pack(const std::string& log, const std::string& stream, const std::string& config) {
  spinroll::EstimatorSettings settings;
  if (!config.empty()) {
    if (const auto e = spinroll::config::load_estimator_config(config, settings))
      return fail(e->to_string());
  }
  if (settings.mode != spinroll::EstimatorMode::filter)
    return fail("the firmware runs the filter only (mode = \"filter\")");
  std::vector<spinroll::io::LogRow> rows;
  bool has_mag = false, has_light = false, has_acc = false;
  if (const auto e = read_log(log, rows, has_mag, has_light, has_acc)) return fail(*e);
  NullSink sink;
  spinroll::EstimateSummary summary;
  if (const auto e = spinroll::estimate_log(log, settings, sink, summary))
    return fail(e->to_string());

  replay_header h{};
  h.magic = REPLAY_MAGIC;
  h.version = REPLAY_VERSION;
  h.config_bytes = sizeof(spinroll_fw_config);
  h.records = static_cast<std::uint32_t>(rows.size());
  h.config = firmware_config(settings, summary.tuning, has_mag, has_light, has_acc);
  std::ofstream out(stream, std::ios::binary);
  out.write(reinterpret_cast<const char*>(&h), sizeof h);
  const double t0 = rows.empty() ? 0.0 : rows.front().t_s;
  for (const auto& row : rows) {
    replay_record r{};
    // The board's free-running microsecond counter (it wraps, as the firmware expects).
    r.t_us =
        static_cast<std::uint32_t>(static_cast<std::uint64_t>(std::llround((row.t_s - t0) * 1e6)));
    if (row.has(Channel::gyro_x)) {
      r.mask |= REPLAY_GYRO;
      r.gyro_rad_s = static_cast<float>(row[Channel::gyro_x]);
    }
    if (h.config.mag_enabled && row.has(Channel::mag_y) && row.has(Channel::mag_z)) {
      r.mask |= REPLAY_MAG;
      r.mag_y = static_cast<float>(row[Channel::mag_y]);
      r.mag_z = static_cast<float>(row[Channel::mag_z]);
    }
    // A sensor not sampled on the row, or not used, is NaN.
    const auto light = [&](Channel c, std::size_t i) {
      return row.has(c) && settings.optical.use_sensor[i] ? static_cast<float>(row[c])
                                                          : std::numeric_limits<float>::quiet_NaN();
    };
    if (h.config.optical_enabled && (row.has(Channel::light_1) || row.has(Channel::light_2))) {
      r.mask |= REPLAY_LIGHT;
      r.light_1 = light(Channel::light_1, 0);
      r.light_2 = light(Channel::light_2, 1);
    }
    if (h.config.acc_enabled && row.has(Channel::acc_y) && row.has(Channel::acc_z)) {
      r.mask |= REPLAY_ACC;
      r.acc_y = static_cast<float>(row[Channel::acc_y]);
      r.acc_z = static_cast<float>(row[Channel::acc_z]);
    }
    out.write(reinterpret_cast<const char*>(&r), sizeof r);
  }
  if (!out) return fail("cannot write " + stream);
  return 0;
}

struct Files {
  std::FILE* in;
  std::FILE* out;
};

int read_bytes(void* context, void* buf, std::uint32_t bytes) {
  return std::fread(buf, 1, bytes, static_cast<Files*>(context)->in) == bytes ? 0 : -1;
}
int write_bytes(void* context, const void* buf, std::uint32_t bytes) {
  return std::fwrite(buf, 1, bytes, static_cast<Files*>(context)->out) == bytes ? 0 : -1;
}

int run(const std::string& stream, const std::string& output) {
  Files files{std::fopen(stream.c_str(), "rb"), std::fopen(output.c_str(), "wb")};
  if (files.in == nullptr || files.out == nullptr)
    return fail("cannot open " + stream + " or " + output);
  replay_io io{&files, read_bytes, write_bytes, nullptr, 0};
  static spinroll_fw_t fw;
  replay_timing timing;
  const int r = replay_run(&io, &fw, &timing);
  std::fclose(files.in);
  if (std::fclose(files.out) != 0 || r != 0)
    return fail("replay failed (" + std::to_string(r) + ")");
  return 0;
}

int unpack(const std::string& log, const std::string& output, const std::string& estimate) {
  std::vector<spinroll::io::LogRow> rows;
  bool has_mag = false, has_light = false, has_acc = false;
  if (const auto e = read_log(log, rows, has_mag, has_light, has_acc)) return fail(*e);
  std::ifstream in(output, std::ios::binary);
  std::string text;
  spinroll::io::append_estimate_header(text);
  spinroll_fw_estimate e;
  for (const auto& row : rows) {
    if (!row.has(Channel::gyro_x)) continue;
    if (!in.read(reinterpret_cast<char*>(&e), sizeof e))
      return fail(output + " has fewer rows than the log's gyro rows");
    spinroll::EstimateRow r;
    r.t_s = row.t_s;
    r.t_text = row.t_text;
    r.t_text_size = row.t_text_size;
    r.roll_rad = static_cast<double>(e.roll_rad);
    r.roll_unwrapped_rad = static_cast<double>(e.revolutions) * spinroll::kTwoPi<double> +
                           static_cast<double>(e.roll_rad);
    r.rate_rad_s = static_cast<double>(e.rate_rad_s);
    r.gyro_bias_rad_s = static_cast<double>(e.gyro_bias_rad_s);
    r.gyro_scale_error = static_cast<double>(e.gyro_scale_error);
    r.roll_sigma_rad = static_cast<double>(e.roll_sigma_rad);
    r.gyro_bias_sigma_rad_s = static_cast<double>(e.gyro_bias_sigma_rad_s);
    r.gyro_scale_error_sigma = static_cast<double>(e.gyro_scale_error_sigma);
    r.sources = static_cast<std::uint8_t>(e.sources);
    spinroll::io::append_estimate_row(text, r);
  }
  if (in.read(reinterpret_cast<char*>(&e), sizeof e))
    return fail(output + " has more rows than the log's gyro rows");
  std::ofstream out(estimate, std::ios::binary);
  out << text;
  if (!out) return fail("cannot write " + estimate);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  if (a.size() >= 3 && a[0] == "pack") {
    std::string config;
    if (a.size() == 5 && a[3] == "--config")
      config = a[4];
    else if (a.size() != 3)
      return fail("usage: pack LOG.csv STREAM.bin [--config FILTER.toml]");
    return pack(a[1], a[2], config);
  }
  if (a.size() == 3 && a[0] == "run") return run(a[1], a[2]);
  if (a.size() == 4 && a[0] == "unpack") return unpack(a[1], a[2], a[3]);
  return fail(
      "usage: spinroll_fw_host pack LOG.csv STREAM.bin [--config FILTER.toml] | run STREAM.bin "
      "OUT.bin | unpack LOG.csv OUT.bin EST.csv");
}
