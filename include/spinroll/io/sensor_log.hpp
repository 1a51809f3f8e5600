// The sensor log of docs/formats.md section 2, row by row: a timestamped sample struct
// with a presence mask for multi-rate sensors, and a streaming reader that validates
// the contract's rules (a `t` column, strictly increasing time, integer encoder counts).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/core/samples.hpp"
#include "spinroll/io/csv_reader.hpp"

namespace spinroll::io {

/// The log's known columns, in the contract's order.
enum class Channel : std::uint8_t {
  gyro_x,
  acc_y,
  acc_z,
  mag_x,
  mag_y,
  mag_z,
  light_1,
  light_2,
  encoder,
  roll_true,
  rate_true,
  gyro_bias_true,
  gyro_scale_error_true,
  t_true,
  count_
};
inline constexpr std::size_t kChannelCount = static_cast<std::size_t>(Channel::count_);

[[nodiscard]] std::string_view channel_name(Channel c) noexcept;
[[nodiscard]] std::optional<Channel> channel_from_name(std::string_view name) noexcept;

/// One time instant of the log. Absent cells are "no sample at this instant".
struct LogRow {
  double t_s{0.0};
  /// The time stamp as written in the log (empty when the row was not read from text, or
  /// the text was longer than the buffer): writers echo it so that it reads back the same.
  std::array<char, 31> t_text{};
  std::uint8_t t_text_size{0};
  std::array<double, kChannelCount> value{};
  std::uint32_t mask{0};
  /// `t_s` is the instant the samples were taken, rebuilt from host arrival stamps, and
  /// `t_text` the log's own stamp (timing/restamp.hpp).
  bool retimed{false};

  [[nodiscard]] bool has(Channel c) const noexcept {
    return (mask >> static_cast<unsigned>(c)) & 1u;
  }
  [[nodiscard]] std::string_view t_string() const noexcept { return {t_text.data(), t_text_size}; }
  [[nodiscard]] double operator[](Channel c) const noexcept {
    return value[static_cast<std::size_t>(c)];
  }
  /// Removes the cell of `c` (no sample at this instant).
  void clear(Channel c) noexcept { mask &= ~(1u << static_cast<unsigned>(c)); }
  void set(Channel c, double v) noexcept {
    value[static_cast<std::size_t>(c)] = v;
    mask |= 1u << static_cast<unsigned>(c);
  }
};

/// The row's sensor samples for the estimator: the gyro, both transverse magnetometer
/// axes, each light sensor, both transverse accelerometer axes, where present.
[[nodiscard]] inline SampleRow samples_of(const LogRow& row) noexcept {
  SampleRow s;
  s.t_s = row.t_s;
  s.has_gyro = row.has(Channel::gyro_x);
  if (s.has_gyro) s.gyro_rad_s = row[Channel::gyro_x];
  s.has_mag = row.has(Channel::mag_y) && row.has(Channel::mag_z);
  if (s.has_mag) {
    s.mag_y = row[Channel::mag_y];
    s.mag_z = row[Channel::mag_z];
  }
  s.has_light = {row.has(Channel::light_1), row.has(Channel::light_2)};
  if (s.has_light[0]) s.light[0] = row[Channel::light_1];
  if (s.has_light[1]) s.light[1] = row[Channel::light_2];
  s.has_acc = row.has(Channel::acc_y) && row.has(Channel::acc_z);
  if (s.has_acc) {
    s.acc_y = row[Channel::acc_y];
    s.acc_z = row[Channel::acc_z];
  }
  return s;
}

/// Whether a channel is a simulation truth column (docs/formats.md section 2).
[[nodiscard]] constexpr bool is_truth(Channel c) noexcept {
  return c == Channel::roll_true || c == Channel::rate_true || c == Channel::gyro_bias_true ||
         c == Channel::gyro_scale_error_true || c == Channel::t_true;
}

/// Plausibility limits of a log's values (docs/limits.md): a time stamp or a value
/// beyond them is invalid data, so that no command computes with numbers no sensor gives
/// (a 1e30 rad/s gyro, an unsigned counter read as a rate). The estimator configuration's
/// [limits] table changes them.
struct LogLimits {
  /// |t| at most this (s): the time stamps keep a resolution of 0.5 us or finer.
  double time_s{4e9};
  /// |gyro_x|, |rate_true| and |gyro_bias_true| (rad/s): 16,000 revolutions per second.
  double rate_rad_s{1e5};
  /// |acc_y|, |acc_z| (m/s^2): a million g.
  double acceleration_m_s2{1e7};
  /// |mag_x|, |mag_y|, |mag_z| in the log's unit.
  double magnetic{1e12};
  /// |light_1|, |light_2|.
  double light{1e12};
  /// |encoder| (counts): 2^53, the integers a double holds exactly.
  double encoder_counts{9007199254740992.0};
  /// |roll_true| (rad) and |gyro_scale_error_true|.
  double roll_rad{1e15};
  double scale_error{1e3};

  /// The limit of a channel's values.
  [[nodiscard]] double of(Channel c) const noexcept;
  /// The estimator configuration's key of a channel's limit ("limits.rate_rad_s").
  [[nodiscard]] static const char* key(Channel c) noexcept;
  /// A message naming the first invalid limit (not positive, or not finite).
  [[nodiscard]] std::optional<std::string> validate() const;
};

/// The checks every entry point applies to a sample (the log reader, Python's arrays and
/// its step-by-step Estimator): a time stamp within limits.time_s, a value within its
/// channel's limit (an encoder count an integer). The message, or nothing.
[[nodiscard]] std::optional<std::string> check_time(double t_s, const LogLimits& limits);
[[nodiscard]] std::optional<std::string> check_value(Channel c, double v, const LogLimits& limits);

class SensorLogReader {
 public:
  /// The plausibility limits checked from then on (default: LogLimits{}).
  void set_limits(const LogLimits& limits) noexcept;

  /// Opens the log and checks its header (a `t` column is required). With
  /// `read_truth = false` the truth columns are known but not read (`spinroll estimate`
  /// never reads them, docs/formats.md section 2): their cells are only counted.
  [[nodiscard]] std::optional<Error> open(const std::string& path, bool read_truth = true);

  /// Reads the next row; on `error`, error() says where and what.
  [[nodiscard]] ReadStatus next(LogRow& row);

  [[nodiscard]] const Error& error() const noexcept { return error_; }
  /// Header names that are not contract columns (ignored; the caller warns once).
  [[nodiscard]] const std::vector<std::string>& unknown_columns() const noexcept {
    return unknown_;
  }
  [[nodiscard]] bool has_column(Channel c) const noexcept {
    return column_[static_cast<std::size_t>(c)] >= 0;
  }
  [[nodiscard]] std::size_t rows_read() const noexcept { return rows_; }
  [[nodiscard]] std::size_t line() const noexcept { return csv_.line(); }
  [[nodiscard]] std::uint64_t bytes_read() const noexcept { return csv_.bytes_read(); }
  [[nodiscard]] const std::string& path() const noexcept { return csv_.path(); }

 private:
  CsvReader csv_;
  std::size_t t_column_{0};
  std::array<int, kChannelCount> column_{};
  // The channels read, in the channels' order, with their columns.
  struct Mapped {
    std::uint8_t channel;
    std::uint32_t column;
  };
  std::array<Mapped, kChannelCount> mapped_{};
  std::size_t mapped_count_{0};
  /// The error of the first value of the row out of its limits (the channels' order).
  [[nodiscard, gnu::cold]] Error value_error() const;
  std::array<double, kChannelCount> limit_ = [] {
    std::array<double, kChannelCount> a{};
    for (std::size_t i = 0; i < kChannelCount; ++i) a[i] = LogLimits{}.of(static_cast<Channel>(i));
    return a;
  }();
  double time_limit_s_{LogLimits{}.time_s};
  std::vector<std::string> unknown_;
  std::optional<double> last_t_;
  std::size_t rows_{0};
  Error error_;
};

}  // namespace spinroll::io
