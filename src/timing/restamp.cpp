#include "spinroll/timing/restamp.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll::timing {

using io::Channel;

std::string_view sensor_name(Sensor s) noexcept {
  switch (s) {
    case Sensor::gyro:
      return "gyro";
    case Sensor::accelerometer:
      return "accelerometer";
    case Sensor::magnetometer:
      return "magnetometer";
    case Sensor::light:
      return "light";
    case Sensor::encoder:
      return "encoder";
    case Sensor::count_:
      break;
  }
  return "";
}

std::optional<Sensor> sensor_of(Channel c) noexcept {
  switch (c) {
    case Channel::gyro_x:
      return Sensor::gyro;
    case Channel::acc_y:
    case Channel::acc_z:
      return Sensor::accelerometer;
    case Channel::mag_x:
    case Channel::mag_y:
    case Channel::mag_z:
      return Sensor::magnetometer;
    case Channel::light_1:
    case Channel::light_2:
      return Sensor::light;
    case Channel::encoder:
      return Sensor::encoder;
    default:
      return std::nullopt;
  }
}

std::optional<RestampMode> restamp_mode_from_name(std::string_view name) noexcept {
  if (name == "auto") return RestampMode::automatic;
  if (name == "on") return RestampMode::on;
  if (name == "off") return RestampMode::off;
  return std::nullopt;
}

std::string_view restamp_mode_name(RestampMode m) noexcept {
  switch (m) {
    case RestampMode::on:
      return "on";
    case RestampMode::off:
      return "off";
    case RestampMode::automatic:
      break;
  }
  return "auto";
}

std::optional<std::string> RestampSettings::validate() const {
  if (!(lookahead_s > 0.0) || !std::isfinite(lookahead_s))
    return "timing.lookahead_s must be positive";
  if (!(detect_s > 0.0) || !std::isfinite(detect_s)) return "timing.detect_s must be positive";
  for (std::size_t i = 0; i < kSensorCount; ++i) {
    const auto& r = nominal_rate_hz[i];
    if (r && !(*r > 0.0 && std::isfinite(*r)))
      return std::string("the nominal rate of the ") +
             std::string(sensor_name(static_cast<Sensor>(i))) + " must be positive";
  }
  return std::nullopt;
}

bool RestampResult::any_restamped() const noexcept {
  return std::any_of(streams.begin(), streams.end(),
                     [](const StreamReport& s) { return s.restamped; });
}

double RestampResult::largest_correction_s() const noexcept {
  double worst = 0.0;
  for (const auto& s : streams) worst = std::max(worst, s.largest_correction_s);
  return worst;
}

// ---------------------------------------------------------------------------------------

StreamRestamper::StreamRestamper(const RestampSettings& settings, Sensor sensor)
    : mode_(settings.mode),
      rate_given_hz_(settings.nominal_rate_hz[static_cast<std::size_t>(sensor)]),
      lookahead_s_(settings.lookahead_s),
      lookahead_bursts_(settings.lookahead_bursts),
      detect_s_(settings.detect_s) {
  report_.rate_given = rate_given_hz_.has_value();
}

void StreamRestamper::push(double arrival_s) {
  if (count_ == 0) first_s_ = arrival_s;
  last_s_ = arrival_s;
  held_.push_back(arrival_s);
  ++count_;
  if (!decided_ && arrival_s - first_s_ >= detect_s_) decide();
  if (decided_ && report_.restamped) add_to_envelope(count_ - 1, arrival_s);
}

void StreamRestamper::finish() {
  finished_ = true;
  if (!decided_) decide();
}

void StreamRestamper::advance(double now_s) {
  if (decided_ && report_.restamped && !held_.empty() && now_s - last_s_ > lookahead_s_)
    release_to_ = count_;
}

void StreamRestamper::decide() {
  // Every sample is still held: the detection window is the whole of held_.
  const std::size_t n = held_.size();
  const double span = n > 1 ? held_.back() - held_.front() : 0.0;
  const double mean = n > 1 ? span / static_cast<double>(n - 1) : 0.0;
  std::size_t short_steps = 0, long_steps = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const double step = held_[i] - held_[i - 1];
    if (step < 0.25 * mean) ++short_steps;
    if (step > 2.0 * mean) ++long_steps;
  }
  const double steps = n > 1 ? static_cast<double>(n - 1) : 1.0;
  report_.mean_step_s = mean;
  report_.short_fraction = static_cast<double>(short_steps) / steps;
  report_.long_fraction = static_cast<double>(long_steps) / steps;
  report_.bursty = n > 2 && 2 * short_steps >= n - 1 && long_steps > 0;
  report_.restamped =
      n > 1 && (mode_ == RestampMode::on || (mode_ == RestampMode::automatic && report_.bursty));
  // A step shorter than a quarter of the sample period continues a burst.
  const double period = rate_given_hz_ ? 1.0 / *rate_given_hz_ : mean;
  threshold_s_ = 0.25 * period;
  decided_ = true;
  if (report_.restamped)
    for (std::size_t i = 0; i < n; ++i) add_to_envelope(i, held_[i]);
}

void StreamRestamper::add_to_envelope(std::size_t index, double arrival_s) {
  if (enveloped_ == 0 || arrival_s - last_enveloped_s_ > threshold_s_) {
    burst_start_s_ = arrival_s;
    ++bursts_;
  }
  held_burst_.push_back(bursts_);
  last_enveloped_s_ = arrival_s;
  ++enveloped_;
  const Point p{static_cast<double>(index), burst_start_s_ - first_s_};
  if (rate_given_hz_) {
    min_offset_ = std::min(min_offset_, p.y - p.x / *rate_given_hz_);
    return;
  }
  // Andrew's monotone chain, lower hull: the points come in increasing x.
  const auto cross = [](const Point& o, const Point& a, const Point& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  while (hull_.size() >= hull_front_ + 2 && cross(hull_[hull_.size() - 2], hull_.back(), p) <= 0.0)
    hull_.pop_back();
  hull_.push_back(p);
  if (hull_.size() - hull_front_ > kMaxHullVertices) ++hull_front_;
  if (hull_front_ > kMaxHullVertices) {
    hull_.erase(hull_.begin(), hull_.begin() + static_cast<std::ptrdiff_t>(hull_front_));
    hull_front_ = 0;
  }
}

double StreamRestamper::envelope(double x) const {
  if (rate_given_hz_) return first_s_ + min_offset_ + x / *rate_given_hz_;
  const auto begin = hull_.begin() + static_cast<std::ptrdiff_t>(hull_front_);
  const auto end = hull_.end();
  const auto n = static_cast<std::size_t>(end - begin);
  if (n == 1) return first_s_ + begin->y;
  const auto slope = [](const Point& a, const Point& b) { return (b.y - a.y) / (b.x - a.x); };
  // The edge over x (the first or last edge extended beyond the hull's ends).
  const auto edge_at = [&](double v) {
    auto right = std::upper_bound(begin, end, v, [](double u, const Point& p) { return u < p.x; });
    if (right == begin) ++right;
    if (right == end) --right;
    return right;
  };
  // The period: the hull's chord from a quarter to three quarters of its span, long enough
  // to hold samples that waited little at both ends.
  const double x0 = begin->x;
  const double x1 = (end - 1)->x;
  const auto q1 = edge_at(x0 + 0.25 * (x1 - x0));
  const auto q3 = edge_at(x0 + 0.75 * (x1 - x0));
  const Point& a1 = *(q1 - 1);
  const Point& a3 = *q3;
  const double period = a3.x > a1.x ? slope(a1, a3) : slope(*begin, *(end - 1));
  const double lo = period * (1.0 - kPeriodTolerance);
  const double hi = period * (1.0 + kPeriodTolerance);
  // The tightest line below every point at x whose slope is a plausible period: the hull's
  // own edge where its slope is the period's; elsewhere (near the ends, where the first
  // and the newest samples are hull vertices whatever their wait, and between vertices
  // whose waits differ) the line of the period that touches the hull.
  const auto right = edge_at(x);
  const Point& a = *(right - 1);
  const Point& b = *right;
  const double m = slope(a, b);
  if (m >= lo && m <= hi) return first_s_ + a.y + (x - a.x) * m;
  // The vertex where the edges' slopes pass the period: the hull's slopes increase.
  std::size_t i = 0, j = n - 1;  // the answer lies in [i, j]
  while (i < j) {
    const std::size_t k = (i + j) / 2;
    if (slope(*(begin + static_cast<std::ptrdiff_t>(k)),
              *(begin + static_cast<std::ptrdiff_t>(k + 1))) < period)
      i = k + 1;
    else
      j = k;
  }
  const Point& v = *(begin + static_cast<std::ptrdiff_t>(i));
  return first_s_ + v.y + (x - v.x) * period;
}

bool StreamRestamper::pop(double& sample_s) {
  if (held_.empty() || !decided_) return false;
  const double arrival = held_.front();
  double t = arrival;
  if (report_.restamped) {
    if (!finished_ && next_out_ >= release_to_ &&
        (last_s_ - arrival < lookahead_s_ || bursts_ - held_burst_.front() < lookahead_bursts_))
      return false;
    held_burst_.pop_front();
    // Never after the arrival, and in order.
    t = std::min(envelope(static_cast<double>(next_out_)), arrival);
    if (!(t > last_given_s_)) t = std::nextafter(last_given_s_, 1e300);
  }
  held_.pop_front();
  if (next_out_ == 0) first_given_s_ = t;
  ++next_out_;
  last_given_s_ = t;
  report_.samples = next_out_;
  report_.largest_correction_s = std::max(report_.largest_correction_s, arrival - t);
  if (rate_given_hz_)
    report_.nominal_rate_hz = *rate_given_hz_;
  else if (next_out_ > 1)
    report_.nominal_rate_hz = static_cast<double>(next_out_ - 1) / (t - first_given_s_);
  sample_s = t;
  return true;
}

// ---------------------------------------------------------------------------------------

double RestampedRow::earliest_s() const noexcept {
  double t = row.t_s;
  bool any = false;
  for (std::size_t i = 0; i < kSensorCount; ++i) {
    if (!has(static_cast<Sensor>(i))) continue;
    t = any ? std::min(t, t_sample_s[i]) : t_sample_s[i];
    any = true;
  }
  return t;
}

LogRestamper::LogRestamper(const RestampSettings& settings) {
  for (std::size_t i = 0; i < kSensorCount; ++i)
    streams_[i] = StreamRestamper(settings, static_cast<Sensor>(i));
}

void LogRestamper::push(const io::LogRow& row) {
  RestampedRow r;
  r.row = row;
  for (std::size_t c = 0; c < io::kChannelCount; ++c) {
    const auto ch = static_cast<Channel>(c);
    if (!row.has(ch)) continue;
    if (const auto s = sensor_of(ch))
      r.sensors |= static_cast<std::uint8_t>(1u << static_cast<unsigned>(*s));
  }
  for (std::size_t i = 0; i < kSensorCount; ++i) {
    if (r.has(static_cast<Sensor>(i)))
      streams_[i].push(row.t_s);
    else
      streams_[i].advance(row.t_s);
    double t = 0.0;
    while (streams_[i].pop(t)) instants_[i].push_back(t);
  }
  rows_.push_back(r);
}

void LogRestamper::finish() {
  for (std::size_t i = 0; i < kSensorCount; ++i) {
    streams_[i].finish();
    double t = 0.0;
    while (streams_[i].pop(t)) instants_[i].push_back(t);
  }
}

bool LogRestamper::pop(RestampedRow& out) {
  if (rows_.empty()) return false;
  RestampedRow& r = rows_.front();
  for (std::size_t i = 0; i < kSensorCount; ++i)
    if (r.has(static_cast<Sensor>(i)) && instants_[i].empty()) return false;
  for (std::size_t i = 0; i < kSensorCount; ++i) {
    if (!r.has(static_cast<Sensor>(i))) continue;
    r.t_sample_s[i] = instants_[i].front();
    instants_[i].pop_front();
  }
  out = r;
  rows_.pop_front();
  return true;
}

bool LogRestamper::any_restamped() const noexcept {
  return std::any_of(streams_.begin(), streams_.end(),
                     [](const StreamRestamper& s) { return s.report().restamped; });
}

double LogRestamper::largest_correction_s() const noexcept {
  double worst = 0.0;
  for (const auto& s : streams_) worst = std::max(worst, s.report().largest_correction_s);
  return worst;
}

bool LogRestamper::settled(const std::array<bool, kSensorCount>& present) const noexcept {
  if (!rows_.empty()) return false;
  for (std::size_t i = 0; i < kSensorCount; ++i) {
    const StreamRestamper& s = streams_[i];
    if (present[i] && (!s.decided() || s.report().restamped)) return false;
  }
  return true;
}

RestampResult LogRestamper::result() const {
  RestampResult r;
  for (std::size_t i = 0; i < kSensorCount; ++i) r.streams[i] = streams_[i].report();
  return r;
}

}  // namespace spinroll::timing
