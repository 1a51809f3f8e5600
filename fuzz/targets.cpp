#include "targets.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstring>

#include "spinroll/config/estimator_config.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/io/import.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll::fuzz {
namespace {

/// The bytes as a file in memory, named by a path the readers open.
class MemoryFile {
 public:
  MemoryFile(const std::uint8_t* data, std::size_t size) {
    fd_ = ::memfd_create("spinroll-fuzz", MFD_CLOEXEC);
    if (fd_ < 0) return;
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd_, data + done, size - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~MemoryFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  int fd_{-1};
  std::string path_;
};

Finding check_error(const io::Error& e) {
  if (e.message.empty()) return "an error without a message";
  if (e.message.size() > 4096)
    return "an error message of " + std::to_string(e.message.size()) + " bytes";
  return std::nullopt;
}

Finding check_row(const io::LogRow& row, const io::LogLimits& limits) {
  if (!(std::fabs(row.t_s) <= limits.time_s)) return "a time stamp beyond the limits";
  for (std::size_t i = 0; i < io::kChannelCount; ++i) {
    const auto c = static_cast<io::Channel>(i);
    if (row.has(c) && !(std::fabs(row[c]) <= limits.of(c))) return "a value beyond the limits";
  }
  return std::nullopt;
}

class CheckingSink final : public EstimateSink {
 public:
  void row(const EstimateRow& r) override {
    if (finding) return;
    if (!(std::isfinite(r.t_s) && std::fabs(r.roll_rad) <= 3.1415926535897936 &&
          std::isfinite(r.roll_unwrapped_rad) && std::isfinite(r.rate_rad_s) &&
          std::isfinite(r.gyro_bias_rad_s) && std::isfinite(r.gyro_scale_error) &&
          r.roll_sigma_rad >= 0.0 && std::isfinite(r.roll_sigma_rad)))
      finding = "an estimate row outside the contract at t = " + std::to_string(r.t_s);
    if (last_t && !(r.t_s > *last_t)) finding = "estimate rows not in time order";
    last_t = r.t_s;
  }
  Finding finding;
  std::optional<double> last_t;
};

}  // namespace

Finding csv_reader(const std::uint8_t* data, std::size_t size) {
  MemoryFile file(data, size);
  io::SensorLogReader reader;
  if (auto e = reader.open(file.path())) return check_error(*e);
  io::LogRow row;
  std::optional<double> last;
  for (;;) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) return check_error(reader.error());
    if (s == io::ReadStatus::end) return std::nullopt;
    if (auto f = check_row(row, io::LogLimits{})) return f;
    if (last && !(row.t_s > *last)) return "time stamps not increasing";
    last = row.t_s;
  }
}

Finding estimator(const std::uint8_t* data, std::size_t size) {
  MemoryFile file(data, size);
  EstimatorSettings settings;
  CheckingSink sink;
  EstimateSummary summary;
  if (auto e = estimate_log(file.path(), settings, sink, summary)) {
    if (sink.finding) return sink.finding;
    return check_error(*e);
  }
  return sink.finding;
}

Finding estimator_config(const std::uint8_t* data, std::size_t size) {
  MemoryFile file(data, size);
  EstimatorSettings settings;
  if (auto e = config::load_estimator_config(file.path(), settings)) return check_error(*e);
  if (auto msg = settings.validate()) return "a loaded configuration does not validate: " + *msg;
  if (auto msg = settings.limits.validate()) return "loaded limits do not validate: " + *msg;
  return std::nullopt;
}

Finding scenario(const std::uint8_t* data, std::size_t size) {
  MemoryFile file(data, size);
  sim::Scenario s;
  if (auto e = config::load_scenario(file.path(), s)) return check_error(*e);
  if (auto msg = s.validate()) return "a loaded scenario does not validate: " + *msg;
  if (!(s.integration_steps() <= sim::kMaxIntegrationSteps))
    return "a loaded scenario exceeds the step bound";
  // Simulate the small ones whole (a fuzz run must stay fast); the WMM field needs a file.
  if (s.integration_steps() > 2e5 || s.duration_s * s.rate_hz > 2e4) return std::nullopt;
  s.magnetometer.field_source = sim::MagnetometerModel::FieldSource::explicit_vector;
  sim::Simulator simulator(s, s.seed);
  const auto columns = simulator.columns();
  io::LogRow row;
  std::optional<double> last;
  while (simulator.next(row)) {
    if (!std::isfinite(row.t_s)) return "a simulated time stamp that is not finite";
    for (const io::Channel c : columns)
      if (row.has(c) && !std::isfinite(row[c])) return "a simulated value that is not finite";
    if (last && !(row.t_s > *last)) return "simulated time stamps not increasing";
    last = row.t_s;
  }
  return std::nullopt;
}

Finding import_map(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const std::size_t split = all.find("\n#--\n");
  const std::string_view map_text = all.substr(0, split);
  const std::string_view raw =
      split == std::string_view::npos ? std::string_view() : all.substr(split + 5);
  MemoryFile map_file(reinterpret_cast<const std::uint8_t*>(map_text.data()), map_text.size());
  MemoryFile raw_file(reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size());
  io::ImportMap map;
  if (auto e = io::load_import_map(map_file.path(), map)) return check_error(*e);
  io::ImportReader reader;
  if (auto e = reader.open(raw_file.path(), map)) return check_error(*e);
  io::LogRow row;
  for (std::size_t rows = 0; rows < 100000; ++rows) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) return check_error(reader.error());
    if (s == io::ReadStatus::end) return std::nullopt;
    if (!std::isfinite(row.t_s)) return "an imported time stamp that is not finite";
    for (std::size_t i = 0; i < io::kChannelCount; ++i) {
      const auto c = static_cast<io::Channel>(i);
      if (row.has(c) && !std::isfinite(row[c])) return "an imported value that is not finite";
    }
  }
  return std::nullopt;
}

const std::vector<NamedTarget>& all_targets() {
  static const std::vector<NamedTarget> targets = {{"csv_reader", &csv_reader},
                                                   {"estimator", &estimator},
                                                   {"estimator_config", &estimator_config},
                                                   {"scenario", &scenario},
                                                   {"import_map", &import_map}};
  return targets;
}

}  // namespace spinroll::fuzz
