#include "spinroll/io/sensor_log.hpp"

#include <cmath>
#include <cstring>

#include "spinroll/io/number_format.hpp"

namespace spinroll::io {
namespace {

constexpr std::array<std::string_view, kChannelCount> kNames = {
    "gyro_x",
    "acc_y",
    "acc_z",
    "mag_x",
    "mag_y",
    "mag_z",
    "light_1",
    "light_2",
    "encoder",
    "roll_true",
    "rate_true",
    "gyro_bias_true",
    "gyro_scale_error_true",
    "t_true",
};

std::string out_of_limits(Channel c, double v, double limit) {
  std::string message = std::string(kNames[static_cast<std::size_t>(c)]) + " value ";
  append_shortest(message, v);
  message += " is beyond the plausible +-";
  append_shortest(message, limit);
  message += std::string(" (docs/limits.md; the estimator configuration's ") + LogLimits::key(c) +
             " changes it)";
  return message;
}

std::string time_out_of_limits(double t, double limit) {
  std::string message = "time stamp ";
  append_shortest(message, t);
  message += " s is beyond the plausible +-";
  append_shortest(message, limit);
  message += " s (docs/limits.md; the estimator configuration's limits.time_s changes it)";
  return message;
}

}  // namespace

std::optional<std::string> check_time(double t_s, const LogLimits& limits) {
  if (!(std::fabs(t_s) <= limits.time_s)) return time_out_of_limits(t_s, limits.time_s);
  return std::nullopt;
}

std::optional<std::string> check_value(Channel c, double v, const LogLimits& limits) {
  const double limit = limits.of(c);
  if (!(std::fabs(v) <= limit)) return out_of_limits(c, v, limit);
  if (c == Channel::encoder && v != std::floor(v)) return "encoder count is not an integer";
  return std::nullopt;
}

std::string_view channel_name(Channel c) noexcept {
  return kNames[static_cast<std::size_t>(c)];
}

std::optional<Channel> channel_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kChannelCount; ++i)
    if (kNames[i] == name) return static_cast<Channel>(i);
  return std::nullopt;
}

double LogLimits::of(Channel c) const noexcept {
  switch (c) {
    case Channel::gyro_x:
    case Channel::rate_true:
    case Channel::gyro_bias_true:
      return rate_rad_s;
    case Channel::acc_y:
    case Channel::acc_z:
      return acceleration_m_s2;
    case Channel::mag_x:
    case Channel::mag_y:
    case Channel::mag_z:
      return magnetic;
    case Channel::light_1:
    case Channel::light_2:
      return light;
    case Channel::encoder:
      return encoder_counts;
    case Channel::roll_true:
      return roll_rad;
    case Channel::gyro_scale_error_true:
      return scale_error;
    case Channel::t_true:
      return time_s;
    case Channel::count_:
      break;
  }
  return 0.0;
}

const char* LogLimits::key(Channel c) noexcept {
  switch (c) {
    case Channel::gyro_x:
    case Channel::rate_true:
    case Channel::gyro_bias_true:
      return "limits.rate_rad_s";
    case Channel::acc_y:
    case Channel::acc_z:
      return "limits.acceleration_m_s2";
    case Channel::mag_x:
    case Channel::mag_y:
    case Channel::mag_z:
      return "limits.magnetic";
    case Channel::light_1:
    case Channel::light_2:
      return "limits.light";
    case Channel::encoder:
      return "limits.encoder_counts";
    case Channel::roll_true:
      return "limits.roll_rad";
    case Channel::gyro_scale_error_true:
      return "limits.scale_error";
    case Channel::t_true:
      return "limits.time_s";
    case Channel::count_:
      break;
  }
  return "limits";
}

std::optional<std::string> LogLimits::validate() const {
  const std::pair<const char*, double> all[] = {{"limits.time_s", time_s},
                                                {"limits.rate_rad_s", rate_rad_s},
                                                {"limits.acceleration_m_s2", acceleration_m_s2},
                                                {"limits.magnetic", magnetic},
                                                {"limits.light", light},
                                                {"limits.encoder_counts", encoder_counts},
                                                {"limits.roll_rad", roll_rad},
                                                {"limits.scale_error", scale_error}};
  for (const auto& [name, v] : all)
    if (!(v > 0.0) || !std::isfinite(v)) return std::string(name) + " must be positive and finite";
  if (time_s > 9007199254740992.0) return "limits.time_s must be at most 2^53 s";
  if (encoder_counts > 9007199254740992.0) return "limits.encoder_counts must be at most 2^53";
  return std::nullopt;
}

void SensorLogReader::set_limits(const LogLimits& limits) noexcept {
  for (std::size_t i = 0; i < kChannelCount; ++i) limit_[i] = limits.of(static_cast<Channel>(i));
  time_limit_s_ = limits.time_s;
}

std::optional<Error> SensorLogReader::open(const std::string& path, bool read_truth) {
  if (auto e = csv_.open(path)) return e;
  column_.fill(-1);
  const auto& header = csv_.header();
  const std::optional<std::size_t> t = csv_.find("t");
  if (!t) {
    Error e;
    e.file = path;
    e.line = csv_.line();
    e.column = 1;
    e.message = "the header has no 't' column (it starts " + quote_cell(header.front()) +
                (header.size() > 1 ? ", ..." : "") + ")";
    return e;
  }
  t_column_ = *t;
  csv_.select(t_column_);
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i == t_column_) continue;
    if (const auto c = channel_from_name(header[i])) {
      if (!read_truth && is_truth(*c)) continue;
      column_[static_cast<std::size_t>(*c)] = static_cast<int>(i);
      csv_.select(i);
    } else {
      unknown_.push_back(header[i]);
    }
  }
  mapped_count_ = 0;
  for (std::size_t i = 0; i < kChannelCount; ++i)
    if (column_[i] >= 0)
      mapped_[mapped_count_++] = {static_cast<std::uint8_t>(i),
                                  static_cast<std::uint32_t>(column_[i])};
  return std::nullopt;
}

ReadStatus SensorLogReader::next(LogRow& row) {
  const ReadStatus s = csv_.next();
  if (s == ReadStatus::error) {
    error_ = csv_.error();
    return s;
  }
  if (s == ReadStatus::end) {
    if (rows_ == 0) {
      error_ = Error{};
      error_.file = csv_.path();
      error_.line = csv_.line() + 1;
      error_.column = 1;
      error_.message = "the log has no data rows";
      return ReadStatus::error;
    }
    return s;
  }
  if (!csv_.present(t_column_)) {
    error_ = csv_.error_at(t_column_, "missing time stamp");
    return ReadStatus::error;
  }
  const double t = csv_.value(t_column_);
  if (!(std::fabs(t) <= time_limit_s_)) {
    error_ = csv_.error_at(t_column_, time_out_of_limits(t, time_limit_s_));
    return ReadStatus::error;
  }
  if (last_t_ && !(t > *last_t_)) {
    // Shortest round-trip text: 6 fixed decimals would show 1e-7 and 2e-7 both as 0.
    std::string message = "time stamp ";
    append_shortest(message, t);
    message += " s is not after the previous one (";
    append_shortest(message, *last_t_);
    message += " s)";
    error_ = csv_.error_at(t_column_, std::move(message));
    return ReadStatus::error;
  }
  last_t_ = t;
  row.t_s = t;
  const std::string_view text = csv_.text(t_column_);
  row.t_text_size = 0;
  if (text.size() <= row.t_text.size()) {
    std::memcpy(row.t_text.data(), text.data(), text.size());
    row.t_text_size = static_cast<std::uint8_t>(text.size());
  }
  // Without a branch on each cell's presence (a multi-rate log's pattern of present cells
  // is too long for the predictor): an absent cell reads as 0 and its bit stays clear; a
  // value out of its limits is looked for again, in the channels' order, for the error.
  std::uint32_t mask = 0;
  bool bad = false;
  for (std::size_t k = 0; k < mapped_count_; ++k) {
    const Mapped m = mapped_[k];
    const bool present = csv_.present(m.column);
    const double v = present ? csv_.value(m.column) : 0.0;
    bad = bad || !(std::fabs(v) <= limit_[m.channel]);
    row.value[m.channel] = v;
    mask |= static_cast<std::uint32_t>(present) << m.channel;
  }
  row.mask = mask;
  if (row.has(Channel::encoder)) {
    const double v = row[Channel::encoder];
    bad = bad || v != std::floor(v);
  }
  if (bad) {
    error_ = value_error();
    return ReadStatus::error;
  }
  ++rows_;
  return ReadStatus::row;
}

Error SensorLogReader::value_error() const {
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    const int col = column_[i];
    if (col < 0) continue;
    const auto c = static_cast<std::size_t>(col);
    if (!csv_.present(c)) continue;
    const double v = csv_.value(c);
    if (!(std::fabs(v) <= limit_[i]))
      return csv_.error_at(c, out_of_limits(static_cast<Channel>(i), v, limit_[i]));
    if (static_cast<Channel>(i) == Channel::encoder && v != std::floor(v))
      return csv_.error_at(c, "encoder count is not an integer");
  }
  return {};
}

}  // namespace spinroll::io
