// The edges of a reference encoder in a sensor log's counts (docs/formats.md section 5.2),
// with missed and doubled counts found from the edge times and corrected: the one edge
// finder behind `spinroll evaluate --reference encoder` and the plots' edge errors.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "spinroll/io/sensor_log.hpp"

namespace spinroll::eval {

/// An encoder edge: when the count changed and the angle it crossed.
struct EncoderEdge {
  /// The edge's time: a captured edge's row time (exact), else the midpoint of the row
  /// with the new count and the last row with the old one.
  double t_s{0};
  /// The boundary crossed into the corrected count, counts_per_rev to the turn from the
  /// encoder's zero: counting up into count n, n steps; counting down into n, n + 1.
  double angle_rad{0};
  /// Written at the edge: a row that holds only the encoder cell.
  bool captured{false};
  /// Half the time between the two rows around a sampled edge (0 for a captured one): the
  /// edge lies anywhere within this of `t_s`.
  double half_interval_s{0};
};

/// What the edge finder noticed in the counts beside the edges.
struct EncoderCountCheck {
  std::size_t missed{0};   ///< counts not logged (found from the edge times, corrected)
  std::size_t doubled{0};  ///< counts logged twice (the same)
  /// Changes of several counts between two sampled rows: their edge times are unknown, so
  /// they give no edge.
  std::size_t unscored{0};
  /// Captured edges whose row is missing (two counts more after twice the time per count):
  /// the counts are right, an edge time is lost.
  std::size_t lost_rows{0};
};

/// Finds the encoder edges in log rows streamed in time order. Every edge is one count, so
/// the time per count (averaged over the last edges) tells how many counts a change should
/// have been: a captured edge that comes after twice the time per count with one count
/// more missed a count, one with two counts after less than the time per count doubled
/// one. The counts after an anomaly are corrected by the anomalies found so far.
class EncoderEdgeFinder {
 public:
  explicit EncoderEdgeFinder(int counts_per_rev);

  /// The next log row: the edge it ends, if any (none for a row without the encoder, an
  /// unchanged count, the first count and a change of several counts between sampled rows).
  std::optional<EncoderEdge> add(const io::LogRow& row);

  [[nodiscard]] const EncoderCountCheck& check() const noexcept { return check_; }
  /// The edge-time jitter of a logger that captures edges, s: the median absolute third
  /// difference of runs of single-count captured edge times (20 variances of the jitter; a
  /// rate changing at a constant pace cancels) over 0.6745 sqrt(20). Nothing before 20
  /// such differences.
  [[nodiscard]] std::optional<double> edge_jitter_s() const;

 private:
  double step_rad_;
  bool have_count_{false};
  double last_count_{0};    // as logged
  double last_count_t_{0};  // the last row with that count
  double correction_{0};    // counts added to the logged ones (anomalies found so far)
  // The time per count, and the last edge times of single-count captured edges.
  double per_count_s_{0};
  int edges_seen_{0};
  double last_edge_t_{0};
  std::array<double, 4> edge_t_{};
  int edge_run_{0};
  std::vector<float> third_differences_;  // |d3| of captured edge times, s
  EncoderCountCheck check_;
};

}  // namespace spinroll::eval
