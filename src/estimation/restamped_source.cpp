#include "spinroll/estimation/restamped_source.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "spinroll/io/number_format.hpp"

namespace spinroll {
namespace {

// A row is given once the log's stamps have gone this far past its instant, at least: no
// later row can then have a sample before it (a rebuilt instant is its arrival less the
// correction, and the corrections are a read interval or two).
constexpr double kMinHorizonS = 0.5;

}  // namespace

std::optional<io::Error> check_timing(const timing::RestampSettings& settings) {
  auto msg = settings.validate();
  if (!msg) return std::nullopt;
  io::Error e;
  e.message = std::move(*msg);
  return e;
}

RestampedSource::RestampedSource(RowSource& inner, const timing::RestampSettings& settings)
    : inner_(inner), settings_(settings) {
  reset();
}

void RestampedSource::reset() {
  restamper_ = std::make_unique<timing::LogRestamper>(settings_);
  queue_ = {};
  order_ = 0;
  newest_stamp_s_ = -1e300;
  last_given_s_ = -1e300;
  ended_ = false;
  failed_ = false;
  failed_after_queue_ = false;
  any_restamped_ = false;
  passing_ = false;
  horizon_s_ = kMinHorizonS;
  present_ = {};
  for (std::size_t c = 0; c < io::kChannelCount; ++c) {
    const auto ch = static_cast<io::Channel>(c);
    if (const auto s = timing::sensor_of(ch); s && inner_.has_channel(ch))
      present_[static_cast<std::size_t>(*s)] = true;
  }
}

bool RestampedSource::rewind() {
  if (!inner_.rewind()) return false;
  reset();
  return true;
}

void RestampedSource::split(const timing::RestampedRow& r) {
  newest_stamp_s_ = r.row.t_s;
  any_restamped_ = restamper_->any_restamped();
  if (any_restamped_) horizon_s_ = std::max(kMinHorizonS, 4.0 * restamper_->largest_correction_s());
  // One row per distinct instant; the truth columns stay with the gyro's sample (or the
  // row's first).
  std::array<double, timing::kSensorCount> instants{};
  std::size_t n = 0;
  for (std::size_t i = 0; i < timing::kSensorCount; ++i) {
    if (!r.has(static_cast<timing::Sensor>(i))) continue;
    const double t = r.t_sample_s[i];
    if (std::find(instants.begin(), instants.begin() + static_cast<std::ptrdiff_t>(n), t) ==
        instants.begin() + static_cast<std::ptrdiff_t>(n))
      instants[n++] = t;
  }
  // A row moved off its stamp keeps the stamp's text: the row's identity in the estimate.
  io::LogRow base = r.row;
  base.retimed = any_restamped_;
  const bool moved = n > 1 || (n == 1 && r.row.t_s != instants[0]);
  if (moved && base.t_text_size == 0) {
    char* end = io::format_shortest(base.t_text.data(), r.row.t_s);
    base.t_text_size = static_cast<std::uint8_t>(end - base.t_text.data());
  }
  if (n <= 1) {
    if (n == 1) base.t_s = instants[0];
    queue_.push(Pending{std::move(base), order_++});
    return;
  }
  base.mask = 0;
  const double truth_at =
      r.has(timing::Sensor::gyro) ? r.t_sample(timing::Sensor::gyro) : instants[0];
  for (std::size_t k = 0; k < n; ++k) {
    Pending p{base, order_++};
    p.row.t_s = instants[k];
    for (std::size_t c = 0; c < io::kChannelCount; ++c) {
      const auto ch = static_cast<io::Channel>(c);
      if (!r.row.has(ch)) continue;
      const auto s = timing::sensor_of(ch);
      const bool here = s ? r.t_sample(*s) == instants[k] : instants[k] == truth_at;
      if (here) p.row.set(ch, r.row[ch]);
    }
    queue_.push(std::move(p));
  }
}

bool RestampedSource::ready() const {
  if (queue_.empty()) return false;
  if (ended_ || !any_restamped_) return true;
  return queue_.top().row.t_s <= newest_stamp_s_ - horizon_s_;
}

io::ReadStatus RestampedSource::next(io::LogRow& row) {
  if (failed_) return io::ReadStatus::error;
  // Once every stream was found regular and nothing is held, the rows go straight through
  // (the restamper's reports stay as they were at that point).
  if (passing_) {
    const io::ReadStatus s = inner_.next(row);
    if (s == io::ReadStatus::error) failed_ = true;
    return s;
  }
  timing::RestampedRow r;
  while (!ready()) {
    if (ended_) {
      if (!failed_after_queue_) return io::ReadStatus::end;
      failed_ = true;
      return io::ReadStatus::error;
    }
    if (restamper_->pop(r)) {
      split(r);
      continue;
    }
    io::LogRow in;
    const io::ReadStatus s = inner_.next(in);
    // An invalid row ends the input: the rows before it are still given (a stream keeps
    // every valid row before an error), then the error.
    if (s == io::ReadStatus::error) failed_after_queue_ = true;
    if (s == io::ReadStatus::end || s == io::ReadStatus::error) {
      restamper_->finish();
      while (restamper_->pop(r)) split(r);
      ended_ = true;
      continue;
    }
    restamper_->push(in);
  }
  row = queue_.top().row;
  queue_.pop();
  if (queue_.empty() && !ended_ && restamper_->settled(present_)) passing_ = true;
  // In time order whatever came: an instant before one already given (a correction beyond
  // the horizon) is moved just after it.
  if (!(row.t_s > last_given_s_) && last_given_s_ > -1e300)
    row.t_s = row.t_s == last_given_s_ ? row.t_s : std::nextafter(last_given_s_, 1e300);
  last_given_s_ = row.t_s;
  return io::ReadStatus::row;
}

}  // namespace spinroll
