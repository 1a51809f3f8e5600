// Test helpers shared by the simulation-based tests: scenarios from scenarios/, simulated
// logs held in memory, and the estimator run over them.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "spinroll/config/scenario_file.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll::test {

/// A scenario of scenarios/ by file name, e.g. "paper-fig3-magnetometer.toml".
inline sim::Scenario load_scenario(const std::string& name) {
  sim::Scenario s;
  const auto e = config::load_scenario(std::string(SPINROLL_SOURCE_DIR "/scenarios/") + name, s);
  EXPECT_FALSE(e) << (e ? e->to_string() : "");
  return s;
}

/// The paper's magnetometer scenario with two accelerometers at radius 0.01 m (noise
/// 0.05 m/s^2), the axis horizontal, spinning about `rate` rad/s +-40 %; the magnetometer
/// on or off.
inline sim::Scenario accelerometers_at(double rate, bool magnetometer = false) {
  sim::Scenario s = load_scenario("paper-fig3-magnetometer.toml");
  s.magnetometer.chain.enabled = magnetometer;
  s.body.initial_rate_rad_s = rate;
  s.torque.spin.mean_n_m = rate * 1e-3;  // friction 1e-3 N m s
  s.torque.spin.amplitude_n_m = 0.4 * rate * 1e-3;
  s.accelerometer.chain.enabled = true;
  s.accelerometer.position_m = {0.0, 0.01, 0.0};
  s.accelerometer.noise_sigma_m_s2 = 0.05;
  s.site.axis_elevation_deg = 0.0;
  return s;
}

/// Every row of a simulation, in memory.
inline std::vector<io::LogRow> simulate(const sim::Scenario& s, std::uint64_t seed) {
  const auto invalid = s.validate();
  EXPECT_FALSE(invalid) << *invalid;
  sim::Simulator sim(s, seed);
  std::vector<io::LogRow> rows;
  io::LogRow r;
  while (sim.next(r)) rows.push_back(r);
  return rows;
}

/// Rows held in memory as the estimator's input.
class VectorSource final : public RowSource {
 public:
  explicit VectorSource(const std::vector<io::LogRow>& rows, bool has_magnetometer = true)
      : rows_(rows), has_mag_(has_magnetometer) {}
  io::ReadStatus next(io::LogRow& row) override {
    if (i_ == rows_.size()) return io::ReadStatus::end;
    row = rows_[i_++];
    return io::ReadStatus::row;
  }
  bool has_magnetometer() const override { return has_mag_; }
  bool can_rewind() const override { return true; }
  bool rewind() override {
    i_ = 0;
    return true;
  }

 private:
  const std::vector<io::LogRow>& rows_;
  bool has_mag_;
  std::size_t i_{0};
};

/// Keeps every estimate row.
class CollectSink final : public EstimateSink {
 public:
  void row(const EstimateRow& r) override { rows.push_back(r); }
  std::vector<EstimateRow> rows;
};

struct EstimatorRun {
  std::vector<EstimateRow> est;
  EstimateSummary summary;
};

/// estimate_rows() over a log in memory.
inline EstimatorRun run_estimator(const std::vector<io::LogRow>& log,
                                  const EstimatorSettings& settings = {},
                                  bool has_magnetometer = true) {
  VectorSource src(log, has_magnetometer);
  CollectSink sink;
  EstimatorRun r;
  const auto e = estimate_rows(src, settings, sink, r.summary);
  EXPECT_FALSE(e) << (e ? e->to_string() : "");
  r.est = std::move(sink.rows);
  return r;
}

/// The offset-removed roll error (rad, per gyro row from `settle_s` on) the way
/// `spinroll evaluate` scores: the circular mean removed.
inline std::vector<double> roll_errors(const std::vector<io::LogRow>& log,
                                       const std::vector<EstimateRow>& est, double settle_s) {
  std::vector<double> raw;
  for (std::size_t i = 0, j = 0; i < log.size(); ++i) {
    if (!log[i].has(io::Channel::gyro_x)) continue;
    if (log[i].t_s >= log.front().t_s + settle_s)
      raw.push_back(wrap_pi(est[j].roll_rad - log[i][io::Channel::roll_true]));
    ++j;
  }
  CircularMean mean;
  for (const double x : raw) mean.add(x);
  const double offset = mean.mean_rad();
  for (double& x : raw) x = wrap_pi(x - offset);
  return raw;
}

struct ErrorStats {
  double rms_deg{0};
  double max_deg{0};
};

inline ErrorStats error_stats(const std::vector<double>& err) {
  ErrorStats e;
  double sq = 0;
  for (const double x : err) {
    sq += x * x;
    e.max_deg = std::max(e.max_deg, std::fabs(x) * 180.0 / kPi<double>);
  }
  e.rms_deg = std::sqrt(sq / static_cast<double>(std::max<std::size_t>(err.size(), 1))) * 180.0 /
              kPi<double>;
  return e;
}

}  // namespace spinroll::test
