// Scores an estimate against a reference (docs/formats.md section 5): the simulation's
// true roll when the log has `roll_true`, else the reference encoder's edges.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "spinroll/io/error.hpp"

namespace spinroll::eval {

struct EvaluationOptions {
  double settle_s{10.0};  ///< rows from the first time stamp plus this many seconds on are scored
  int encoder_counts_per_rev{24};
  /// The reference: "auto" (roll_true when the log has it, else the encoder), "truth" or
  /// "encoder" (a simulated log has both).
  std::string reference{"auto"};

  /// A message naming the first option out of its range (what the command line's options
  /// accept: a finite, non-negative settling time, 1 to 10^9 counts a revolution, a known
  /// reference), or nothing; evaluate() takes the options as valid.
  [[nodiscard]] std::optional<std::string> validate() const;
};

struct Evaluation {
  std::string reference;  ///< "truth" or "encoder"
  /// The settling time used: the one asked for, or 0 when the log is shorter than that
  /// (then `shorter_than_settle`: every row or edge is scored).
  double settle_s{0};
  bool shorter_than_settle{false};
  std::size_t samples{0};
  double offset_deg{0};  ///< circular mean of the error
  double rms_deg{0};     ///< with the offset removed
  double max_deg{0};
  double raw_rms_deg{0};  ///< without removing it
  double raw_max_deg{0};
  // Against truth only: final estimate minus truth.
  std::optional<double> gyro_bias_error;
  std::optional<double> gyro_scale_error_error;
  std::optional<double> final_gyro_bias;
  std::optional<double> final_gyro_scale_error;
  /// Mean of (error / roll_sigma)^2 over the scored rows, offset removed (about 1 for a
  /// consistent filter).
  std::optional<double> roll_nees_mean;
  /// Against a sampled encoder: the mean half-interval of the edge times, as an angle.
  std::optional<double> edge_uncertainty_deg;
  /// Count anomalies found from the edge times (each edge is one count, so the time per
  /// count tells how many counts a change should have been): missed and doubled counts.
  /// The counts after an anomaly are corrected, so the later edges are scored right.
  std::size_t encoder_anomalies{0};  ///< missed + doubled
  std::size_t encoder_missed{0};
  std::size_t encoder_doubled{0};
  /// Changes of several counts between two sampled rows: their edge times are unknown,
  /// they are not scored.
  std::size_t encoder_unscored{0};
  /// Captured edges whose row is missing (the next row has two counts more, after twice
  /// the time per count): the counts are right, an edge time is lost.
  std::size_t encoder_lost_rows{0};
  /// Edge-time jitter of a logger that captures edges, s (robust, from the third
  /// differences of the edge times, which a smoothly changing rate does not disturb).
  std::optional<double> edge_jitter_s;
};

[[nodiscard]] std::optional<io::Error> evaluate(const std::string& estimate_path,
                                                const std::string& log_path,
                                                const EvaluationOptions& options,
                                                Evaluation& result);

}  // namespace spinroll::eval
