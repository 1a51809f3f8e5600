// What the body does over a log, from the gyro's rate alone: at rest, handled (turned about
// by hand, tumbling, spinning up or down) or spinning. A field log often holds all three,
// more than once (rest, handling, a throw, a catch, rest again); the magnetometer's picture
// is a circle only while the body spins about a steady axis, so its calibration is fitted
// there (docs/filter.md "Segments"), and the segments are reported (`estimate -v`, `--json`).
//
// The rate is taken in blocks of RateBlocks::kBlockS: a block is at rest when its mean rate
// and its spread are both under kRestRadS, spinning when its mean rate is at least kSpinRadS
// (a turn a second) and steady (its spread under kSteadyFraction of it), else handled. Runs
// of blocks of one kind are the segments; a run shorter than kMinSegmentS joins the segment
// before it. Online, in bounded memory: at most kMaxSegments are kept (the later counted).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/core/angle.hpp"

namespace spinroll {

enum class SegmentKind : std::uint8_t { rest, handling, spinning };

[[nodiscard]] constexpr std::string_view to_string(SegmentKind k) noexcept {
  switch (k) {
    case SegmentKind::rest:
      return "rest";
    case SegmentKind::handling:
      return "handling";
    case SegmentKind::spinning:
      return "spinning";
  }
  return "unknown";
}

struct Segment {
  SegmentKind kind{SegmentKind::rest};
  double begin_s{0};  ///< the first gyro sample's stamp
  double end_s{0};    ///< the last one's
  double turns{0};    ///< the gyro's angle over the segment, turns (signed)
  std::size_t gyro_samples{0};
  [[nodiscard]] double mean_rate_rad_s() const noexcept {
    return end_s > begin_s ? turns * 2.0 * kPi<double> / (end_s - begin_s) : 0.0;
  }
};

/// The rate in blocks of kBlockS, each graded as it closes: fixed size, for
/// a gate that follows what the body does as the rows come.
class RateBlocks {
 public:
  static constexpr double kBlockS = 0.25;
  static constexpr double kRestRadS = 0.5;
  static constexpr double kSpinRadS = 2.0 * kPi<double>;
  static constexpr double kSteadyFraction = 0.1;

  /// The kind of a block of the rate with this mean and spread (rad/s).
  [[nodiscard]] static SegmentKind kind_of(double mean, double spread) noexcept {
    if (std::fabs(mean) < kRestRadS && spread < kRestRadS) return SegmentKind::rest;
    if (std::fabs(mean) >= kSpinRadS && spread < kSteadyFraction * std::fabs(mean))
      return SegmentKind::spinning;
    return SegmentKind::handling;
  }

  /// One gyro sample (its stamp and raw rate, rad/s), in time order; true when it closed
  /// the block before it (then `closed` holds that block).
  bool add(double t_s, double rate_rad_s, Segment& closed) noexcept {
    const bool close = n_ > 0 && t_s - begin_s_ >= kBlockS;
    if (close) closed = take_block();
    if (n_ == 0) begin_s_ = t_s;
    if (started_) angle_ += 0.5 * (rate_rad_s + last_rate_) * (t_s - last_t_s_);
    started_ = true;
    last_t_s_ = t_s;
    last_rate_ = rate_rad_s;
    ++n_;
    sum_ += rate_rad_s;
    sum_sq_ += rate_rad_s * rate_rad_s;
    end_s_ = t_s;
    return close;
  }
  /// The open block closed now (nothing when it is empty).
  bool flush(Segment& closed) noexcept {
    if (n_ == 0) return false;
    closed = take_block();
    return true;
  }
  /// The kind of the last whole block (rest before the first).
  [[nodiscard]] SegmentKind last_kind() const noexcept { return last_kind_; }

 private:
  Segment take_block() noexcept {
    const double n = static_cast<double>(n_);
    const double mean = sum_ / n;
    const double spread = std::sqrt(std::max(0.0, sum_sq_ / n - mean * mean));
    const Segment block{kind_of(mean, spread), begin_s_, end_s_, angle_ / (2.0 * kPi<double>), n_};
    last_kind_ = block.kind;
    // The step from a block's last sample to the next block's first counts in the next.
    angle_ = sum_ = sum_sq_ = 0.0;
    n_ = 0;
    return block;
  }

  double begin_s_{0}, end_s_{0}, last_t_s_{0}, last_rate_{0};
  double angle_{0}, sum_{0}, sum_sq_{0};
  std::size_t n_{0};
  bool started_{false};
  SegmentKind last_kind_{SegmentKind::rest};
};

/// The segments of a log: runs of RateBlocks' blocks of one kind; a run shorter than
/// kMinSegmentS joins the segment before it. At most kMaxSegments are kept.
class SegmentFinder {
 public:
  static constexpr double kMinSegmentS = 0.5;
  static constexpr std::size_t kMaxSegments = 1024;

  /// One gyro sample (its stamp and raw rate, rad/s), in time order.
  void add(double t_s, double rate_rad_s) {
    Segment block;
    if (blocks_.add(t_s, rate_rad_s, block)) take(block);
  }

  /// The segments found so far, the samples not yet in a whole block included.
  [[nodiscard]] std::vector<Segment> segments() const {
    SegmentFinder copy = *this;
    Segment block;
    if (copy.blocks_.flush(block)) copy.take(block);
    copy.settle_tentative();
    return copy.segments_;
  }
  /// Segments found beyond kMaxSegments (not kept).
  [[nodiscard]] std::size_t dropped() const noexcept { return dropped_; }

 private:
  // The latest run is tentative until it is kMinSegmentS long: a run of another kind that
  // ends before that joins the segment before it.
  void take(const Segment& block) {
    if (has_tentative_ && tentative_.kind == block.kind) {
      extend(tentative_, block);
      return;
    }
    if (has_tentative_) settle_tentative();
    tentative_ = block;
    has_tentative_ = true;
  }

  void settle_tentative() {
    if (!has_tentative_) return;
    has_tentative_ = false;
    const bool short_run = tentative_.end_s - tentative_.begin_s < kMinSegmentS;
    if (!segments_.empty() && (segments_.back().kind == tentative_.kind || short_run)) {
      extend(segments_.back(), tentative_);
      return;
    }
    if (segments_.size() >= kMaxSegments) {
      ++dropped_;
      return;
    }
    segments_.push_back(tentative_);
  }

  static void extend(Segment& g, const Segment& more) noexcept {
    g.end_s = more.end_s;
    g.turns += more.turns;
    g.gyro_samples += more.gyro_samples;
  }

  RateBlocks blocks_;
  std::vector<Segment> segments_;
  std::size_t dropped_{0};
  Segment tentative_;
  bool has_tentative_{false};
};

/// The segments as one line of text, for `estimate -v` and the report: "rest 0-5.24 s,
/// spinning 5.25-9.49 s (33.7 turns, mean 44.7 rad/s), ..."; the first `listed` of them,
/// then how many more (`not_kept` counted too).
[[nodiscard]] std::string describe_segments(const std::vector<Segment>& segments,
                                            std::size_t not_kept, std::size_t listed = 12);

/// Whether stamps, asked in time order, lie in a spinning segment of `segments`: a walk
/// along them, constant time a stamp.
class SpinningCursor {
 public:
  explicit SpinningCursor(const std::vector<Segment>& segments) : segments_(segments) {}
  [[nodiscard]] bool at(double t_s) noexcept {
    while (i_ < segments_.size() && segments_[i_].end_s < t_s) ++i_;
    return i_ < segments_.size() && segments_[i_].kind == SegmentKind::spinning &&
           t_s >= segments_[i_].begin_s;
  }

 private:
  const std::vector<Segment>& segments_;
  std::size_t i_{0};
};

}  // namespace spinroll
