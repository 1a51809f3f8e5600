#include "spinroll/eval/calibration_data.hpp"

#include <algorithm>
#include <cmath>

#include "spinroll/estimation/robust_noise.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::eval {
namespace {

using io::Channel;

io::Error data_error(const std::string& path, std::size_t line, std::string message) {
  io::Error e;
  e.kind = io::Error::Kind::data;
  e.file = path;
  e.line = line;
  e.message = std::move(message);
  return e;
}

/// One pass over the log's transverse magnetometer samples: `on_sample(t, y, z)` for every
/// row with finite mag_y and mag_z, in time order.
template <typename OnSample>
std::optional<io::Error> for_each_sample(const std::string& path, OnSample&& on_sample,
                                         std::size_t* lines = nullptr) {
  io::SensorLogReader log;
  if (auto e = log.open(path, false)) return e;
  if (!log.has_column(Channel::mag_y) || !log.has_column(Channel::mag_z)) {
    const char* missing = !log.has_column(Channel::mag_y)
                              ? (!log.has_column(Channel::mag_z) ? "neither column" : "no mag_y")
                              : "no mag_z";
    return data_error(path, log.line(),
                      std::string("the log has no mag_y/mag_z: a calibration needs both (it has ") +
                          missing + ")");
  }
  io::LogRow row;
  for (;;) {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    if (st == io::ReadStatus::end) {
      if (lines != nullptr) *lines = log.line();
      return std::nullopt;
    }
    if (!row.has(Channel::mag_y) || !row.has(Channel::mag_z)) continue;
    const double y = row[Channel::mag_y], z = row[Channel::mag_z];
    if (std::isfinite(y) && std::isfinite(z)) on_sample(row.t_s, y, z);
  }
}

/// Picks min(budget, count) of `count` items streamed in order, evenly spread: item i is
/// taken when it is the first at or after k count / budget for the next k (the first item
/// always). An integer accumulator, so no rounding drift however long the stream.
class EvenPick {
 public:
  EvenPick(std::size_t count, std::size_t budget) noexcept
      : count_(std::max<std::size_t>(count, 1)),
        budget_(std::clamp<std::size_t>(budget, 1, std::max<std::size_t>(count, 1))),
        acc_(count_) {}

  /// Whether to take the next item.
  bool take() noexcept {
    const bool taken = acc_ >= count_;
    if (taken) acc_ -= count_;
    acc_ += budget_;
    return taken;
  }

 private:
  std::size_t count_;
  std::size_t budget_;
  std::size_t acc_;  // count + i budget - (taken so far) count, before item i
};

}  // namespace

std::optional<io::Error> magnetometer_calibration(const std::string& log_path,
                                                  std::size_t max_samples,
                                                  MagnetometerCalibrationResult& result) {
  return magnetometer_calibration(log_path, max_samples, kCalibrationPlotPoints, result);
}

std::optional<io::Error> magnetometer_calibration(const std::string& log_path,
                                                  std::size_t max_samples,
                                                  std::size_t max_plot_points,
                                                  MagnetometerCalibrationResult& result) {
  result = MagnetometerCalibrationResult{};
  // Pass 1: how many samples there are.
  std::size_t count = 0;
  std::size_t lines = 0;
  if (auto e = for_each_sample(
          log_path, [&](double, double, double) { ++count; }, &lines))
    return e;
  if (count == 0) {
    // At the end of the log: every row was read and none had both.
    io::Error e = data_error(log_path, lines + 1, "the log has no row with both mag_y and mag_z");
    e.column = 1;
    return e;
  }

  // Pass 2: an even subsample for the fit, a smaller one for the plot.
  EvenPick fit_pick(count, max_samples), plot_pick(count, max_plot_points);
  std::vector<std::array<double, 2>> samples;
  std::vector<double> times_s;
  samples.reserve(std::min(count, max_samples));
  times_s.reserve(std::min(count, max_samples));
  result.raw_points.reserve(std::min(count, max_plot_points));
  std::size_t i = 0;
  const auto take = [&](double t_s, double y, double z) {
    if (fit_pick.take()) {
      samples.push_back({y, z});
      times_s.push_back(t_s);
    }
    if (plot_pick.take()) result.raw_points.push_back({y, z});
    ++i;
  };
  if (auto e = for_each_sample(log_path, take)) return e;
  // A log that grew or shrank between the passes was being written while it was read.
  if (i != count) {
    io::Error e = data_error(log_path, 0, "the log changed while it was read");
    e.kind = io::Error::Kind::io;
    return e;
  }
  result.samples = count;

  // The fit, the noise of its calibrated radius, the verdict with that noise.
  const CalibrationPicture first = calibrate(samples, 0.0, std::nullopt);
  if (!first.calibration) {
    result.picture = first;
    return std::nullopt;
  }
  RobustNoise noise;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto m = first.calibration->apply(samples[k][0], samples[k][1]);
    noise.add(times_s[k], std::hypot(m[0], m[1]));
  }
  result.noise_radius_rms = noise.sigma().value_or(0.0);
  result.picture = calibrate(samples, result.noise_radius_rms, std::nullopt, &*first.calibration);
  return std::nullopt;
}

}  // namespace spinroll::eval
