// One run of a campaign: the scenario simulated in memory, row by row, the estimator
// run over it and the estimate scored against the truth as `spinroll evaluate` scores it.
// The simulated rows pass through the sensor log's text form on their way (each value
// rounded as the log file writes it), so a run gives the figures that `simulate --seed`,
// `estimate` and `evaluate` give on the same scenario and seed.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "spinroll/estimation/roll_estimator.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/sim/scenario.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll::campaign {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

enum class RunStatus : std::uint8_t {
  ok,
  diverged,  ///< the error exceeded the divergence limit, or a result is not finite
  failed,    ///< the estimator stopped with an error (no figures)
};

struct RunOptions {
  double settle_s{10.0};
  double nees_interval_s{1.0};
  double diverged_deg{10.0};
};

/// The estimate and the truth at one of the instants `settle_s + k nees_interval_s` (the
/// gyro row nearest to it).
struct Instant {
  double t_s{0};
  double error_rad{0};  ///< estimate minus truth, wrapped, offset not removed
  double sigma_rad{0};  ///< the filter's roll sigma
  double nis{kNaN};     ///< the magnetometer's NIS when it was accepted at that row
};

struct RunResult {
  RunStatus status{RunStatus::failed};
  std::string message;  ///< why it failed
  std::size_t samples{0};
  // As `spinroll evaluate` reports them: the offset is the circular mean of the error,
  // rms and max are taken with it removed.
  double offset_deg{kNaN};
  double rms_deg{kNaN};
  double max_deg{kNaN};
  double raw_rms_deg{kNaN};
  double gyro_bias_error{kNaN};         ///< final estimate minus truth, rad/s
  double gyro_scale_error_error{kNaN};  ///< final estimate minus truth
  double roll_nees_mean{kNaN};          ///< mean of (error / sigma)^2, offset removed
  /// Mean NIS of the accepted magnetometer and optical updates after the settling time.
  double nis_mean{kNaN};
  /// e^T P^-1 e of the final state, its roll error with the offset removed.
  double final_nees{kNaN};
  /// The roll NEES (offset removed) at each instant.
  std::vector<double> nees_series;

  // Details for statistics beyond the runs.csv columns.
  std::vector<Instant> instants;
  /// Final error of [roll (offset not removed), scale factor, bias]: estimate minus truth.
  Eigen::Vector3d final_error{Eigen::Vector3d::Constant(kNaN)};
  Eigen::Matrix3d final_covariance{Eigen::Matrix3d::Zero()};
  double final_roll_sigma_rad{kNaN};
  EstimatorCounts counts;
};

/// Simulates `scenario` (valid) with `seed`, estimates and scores it. Constant memory in
/// the log's length apart from the scored errors (16 bytes a gyro row after settling).
[[nodiscard]] RunResult run_one(const sim::Scenario& scenario, const sim::ReferenceFields& fields,
                                std::uint64_t seed, const EstimatorSettings& settings,
                                const RunOptions& options);

}  // namespace spinroll::campaign
