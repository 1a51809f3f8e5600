#include "spinroll/eval/encoder_edges.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace spinroll::eval {

using io::Channel;

EncoderEdgeFinder::EncoderEdgeFinder(int counts_per_rev)
    : step_rad_(2.0 * std::numbers::pi / counts_per_rev) {}

std::optional<EncoderEdge> EncoderEdgeFinder::add(const io::LogRow& row) {
  if (!row.has(Channel::encoder)) return std::nullopt;
  const double n = row[Channel::encoder];
  if (!have_count_) {
    have_count_ = true;
    last_count_ = n;
    last_count_t_ = row.t_s;
    return std::nullopt;
  }
  const double dn = n - last_count_;
  if (dn == 0.0) {
    last_count_t_ = row.t_s;
    return std::nullopt;
  }
  const double t_prev = last_count_t_;
  const double prev_count = last_count_ + correction_;
  last_count_ = n;
  last_count_t_ = row.t_s;
  // A row with only the encoder cell was written at the edge: its time is exact.
  const bool captured = row.mask == (1u << static_cast<unsigned>(Channel::encoder));
  const double te = captured ? row.t_s : 0.5 * (t_prev + row.t_s);
  const double counts = std::fabs(dn);
  const double direction = dn > 0 ? 1.0 : -1.0;
  double true_counts = counts;
  if (captured && edges_seen_ >= 4 && per_count_s_ > 0.0) {
    const double expected = (te - last_edge_t_) / per_count_s_;
    if (counts == 1.0 && expected > 1.6 && expected < 8.0) {
      true_counts = std::round(expected);  // the edges in between were not counted
      check_.missed += static_cast<std::size_t>(true_counts - 1.0);
    } else if (counts == 2.0 && expected < 1.4) {
      true_counts = 1.0;  // one edge counted twice
      ++check_.doubled;
    }
  }
  correction_ += direction * (true_counts - counts);
  const double interval = te - last_edge_t_;
  last_edge_t_ = te;
  if (interval > 0.0 && edges_seen_ > 0) {
    const double per = interval / true_counts;
    per_count_s_ = edges_seen_ < 4 ? per : per_count_s_ + 0.25 * (per - per_count_s_);
  }
  ++edges_seen_;
  if (captured && true_counts > 1.0 && true_counts == counts) ++check_.lost_rows;
  if (!captured && counts > 1.0) {
    ++check_.unscored;  // several edges between two sampled rows: their times are unknown
    edge_run_ = 0;
    return std::nullopt;
  }
  if (captured) {
    // Third differences of single-count edge times: 20 sigma^2 of the jitter; a rate
    // changing at a constant pace cancels.
    if (true_counts != 1.0) edge_run_ = 0;
    edge_t_ = {edge_t_[1], edge_t_[2], edge_t_[3], te};
    if (++edge_run_ >= 4)
      third_differences_.push_back(static_cast<float>(
          std::fabs(edge_t_[3] - 3.0 * edge_t_[2] + 3.0 * edge_t_[1] - edge_t_[0])));
  }
  // The edge crossed into the corrected count n: counting up, the boundary at n steps;
  // counting down, the one at n + 1.
  const double n_corr = prev_count + direction * true_counts;
  EncoderEdge edge;
  edge.t_s = te;
  edge.angle_rad = (dn > 0 ? n_corr : n_corr + 1.0) * step_rad_;
  edge.captured = captured;
  edge.half_interval_s = captured ? 0.0 : 0.5 * (row.t_s - t_prev);
  return edge;
}

std::optional<double> EncoderEdgeFinder::edge_jitter_s() const {
  if (third_differences_.size() < 20) return std::nullopt;
  std::vector<float> d = third_differences_;
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  // median |x| = 0.6745 sigma for a normal x; var(d3) = 20 var(jitter).
  return static_cast<double>(*mid) / 0.6744897501960817 / std::sqrt(20.0);
}

}  // namespace spinroll::eval
