// A log read with its samples at the instants they were taken: the rows of a RowSource
// whose streams a host stamped on arrival go through the restamper (timing/restamp.hpp),
// and every row comes out split into one row per sample instant, in time order. A row
// keeps the log's time-stamp text (its identity, echoed in the estimate's `t`); its `t_s`
// is the instant. Streams that are not rebuilt pass through unchanged, and so does a log
// none of whose streams is rebuilt.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <queue>
#include <vector>

#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/timing/restamp.hpp"

namespace spinroll {

/// The restamper's settings as an input error, or nothing when they are valid.
[[nodiscard]] std::optional<io::Error> check_timing(const timing::RestampSettings& settings);

class RestampedSource final : public RowSource {
 public:
  RestampedSource(RowSource& inner, const timing::RestampSettings& settings);

  [[nodiscard]] io::ReadStatus next(io::LogRow& row) override;
  [[nodiscard]] io::Error error() const override { return inner_.error(); }
  [[nodiscard]] bool has_magnetometer() const override { return inner_.has_magnetometer(); }
  [[nodiscard]] bool has_channel(io::Channel c) const override { return inner_.has_channel(c); }
  [[nodiscard]] std::uint64_t bytes_read() const override { return inner_.bytes_read(); }
  [[nodiscard]] std::uint64_t size_bytes() const override { return inner_.size_bytes(); }
  [[nodiscard]] bool can_rewind() const override { return inner_.can_rewind(); }
  [[nodiscard]] bool rewind() override;

  /// What the restamper found so far (the whole log's once next() returned `end`).
  [[nodiscard]] timing::RestampResult result() const { return restamper_->result(); }

 private:
  struct Pending {
    io::LogRow row;
    std::uint64_t order;  // ties at one instant keep the log's order
  };
  struct Later {
    bool operator()(const Pending& a, const Pending& b) const noexcept {
      return a.row.t_s > b.row.t_s || (a.row.t_s == b.row.t_s && a.order > b.order);
    }
  };

  void reset();
  /// Splits a restamped row into rows of one instant each, queued.
  void split(const timing::RestampedRow& r);
  /// Whether the earliest queued row can go: no row still to come can be earlier.
  [[nodiscard]] bool ready() const;

  RowSource& inner_;
  timing::RestampSettings settings_;
  std::unique_ptr<timing::LogRestamper> restamper_;
  std::priority_queue<Pending, std::vector<Pending>, Later> queue_;
  std::uint64_t order_{0};
  double newest_stamp_s_{-1e300};  // the log's stamp of the latest row out of the restamper
  double last_given_s_{-1e300};
  std::array<bool, timing::kSensorCount> present_{};  // the streams the input has columns for
  bool passing_{false};    // every stream kept as stamped: rows pass straight through
  double horizon_s_{0.0};  // how far behind the newest stamp a row may go
  bool any_restamped_{false};
  bool ended_{false};
  bool failed_{false};
  bool failed_after_queue_{false};  // the input failed: the queued rows go out first
};

}  // namespace spinroll
