// Per-call cost of the filter core and of the per-row pieces around it: predict,
// update_roll and a full predict + update_roll step for RollFilter<float> and
// RollFilter<double>, the magnetometer measurement, and the CSV number parser and
// estimate-row formatter that `spinroll estimate` calls for every row.
//
// Inputs come from tables of realistic values (spin rate about 150 rad/s varied by
// +-25 rad/s, dt 1 ms, measurement noise 0.01 rad) that the loops walk through, so
// nothing can be constant-folded; the filter is restored from a snapshot at the end
// of each pass over a table, so every pass measures the same work.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/estimate_file.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/sim/random.hpp"
#include "spinroll/sources/magnetometer/model.hpp"

namespace {

using spinroll::RollFilter;
using spinroll::RollFilterSettings;

constexpr std::size_t kTable = 4096;  // a power of two: index with a mask
constexpr double kDt = 1e-3;
constexpr double kRollNoise = 0.01;

/// A trajectory of kTable steps at 1 kHz: raw gyro samples (scale error -5 %, bias
/// 0.01 rad/s, white noise) and noisy wrapped roll measurements of the true roll.
struct Trajectory {
  std::vector<double> gyro;
  std::vector<double> roll_measured;
  std::vector<double> static_roll_measured;  ///< a body at rest at 1 rad, noisy
  std::vector<double> mag_y;
  std::vector<double> mag_z;

  Trajectory() {
    spinroll::sim::Random rng(42, 7);
    double roll = 0.0;
    for (std::size_t i = 0; i < kTable; ++i) {
      const double t = static_cast<double>(i) * kDt;
      const double rate = 150.0 + 25.0 * std::sin(2.0 * spinroll::kPi<double> * 0.1 * t);
      roll += rate * kDt;
      gyro.push_back(0.95 * rate + 0.01 + 0.0316 * rng.gaussian());
      roll_measured.push_back(spinroll::wrap_pi(roll + kRollNoise * rng.gaussian()));
      static_roll_measured.push_back(1.0 + kRollNoise * rng.gaussian());
      mag_y.push_back(std::cos(roll) + 0.01 * rng.gaussian());
      mag_z.push_back(-std::sin(roll) + 0.01 * rng.gaussian());
    }
  }
};

const Trajectory& trajectory() {
  static const Trajectory t;
  return t;
}

template <typename T>
std::vector<T> as(const std::vector<double>& v) {
  std::vector<T> out;
  out.reserve(v.size());
  for (const double x : v) out.push_back(static_cast<T>(x));
  return out;
}

/// A filter as `spinroll estimate` runs it after its start: tuned for 0.0316 rad/s
/// per-sample gyro noise at 1 kHz, initialised on the first sample.
template <typename T>
RollFilter<T> started_filter(T first_gyro) {
  RollFilterSettings<T> s;
  s.gyro_noise_psd = T(0.001 * kDt);
  RollFilter<T> f(s);
  f.initialise(T(0), {}, first_gyro);
  return f;
}

template <typename T>
void BM_Predict(benchmark::State& state) {
  const std::vector<T> gyro = as<T>(trajectory().gyro);
  const RollFilter<T> start = started_filter<T>(gyro[0]);
  RollFilter<T> f = start;
  const T dt = T(kDt);
  std::size_t i = 0;
  for (auto _ : state) {
    f.predict(gyro[i], dt);
    benchmark::DoNotOptimize(f);
    benchmark::ClobberMemory();
    if (++i == kTable) {
      i = 0;
      f = start;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

template <typename T>
void BM_UpdateRoll(benchmark::State& state) {
  const std::vector<T> z = as<T>(trajectory().static_roll_measured);
  RollFilter<T> start = started_filter<T>(T(0));
  start.reset_roll(T(1), T(kRollNoise * kRollNoise));
  RollFilter<T> f = start;
  const T variance = T(kRollNoise * kRollNoise);
  std::size_t i = 0;
  std::int64_t accepted = 0;
  for (auto _ : state) {
    const auto d = f.update_roll(z[i], variance, T(5));
    benchmark::DoNotOptimize(d);
    benchmark::ClobberMemory();
    accepted += d.accepted() ? 1 : 0;
    if (++i == kTable) {
      i = 0;
      f = start;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["accepted"] =
      benchmark::Counter(static_cast<double>(accepted) / static_cast<double>(state.iterations()));
}

/// A predict and one update per gyro step, from the table's row `first` on: `update(f, i)`
/// makes row i's update and returns its diagnostics; the share accepted is a counter.
template <typename T, typename Update>
void run_predict_update(benchmark::State& state, std::size_t first, Update update) {
  const std::vector<T> gyro = as<T>(trajectory().gyro);
  const RollFilter<T> start = started_filter<T>(gyro[0]);
  RollFilter<T> f = start;
  const T dt = T(kDt);
  std::size_t i = first;
  std::int64_t accepted = 0;
  for (auto _ : state) {
    f.predict(gyro[i], dt);
    const auto d = update(f, i);
    benchmark::DoNotOptimize(d);
    benchmark::DoNotOptimize(f);
    benchmark::ClobberMemory();
    accepted += d.accepted() ? 1 : 0;
    if (++i == kTable) {
      i = first;
      f = start;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["accepted"] =
      benchmark::Counter(static_cast<double>(accepted) / static_cast<double>(state.iterations()));
}

template <typename T>
void BM_PredictUpdateRoll(benchmark::State& state) {
  const std::vector<T> z = as<T>(trajectory().roll_measured);
  const T variance = T(kRollNoise * kRollNoise);
  run_predict_update<T>(state, 1, [&](RollFilter<T>& f, std::size_t i) {
    return f.update_roll(z[i], variance, T(5));
  });
}

/// A roll measurement of an instant 2 ms before the state's (a delayed magnetometer,
/// a light sample): the general update with H = [1, c omega dt, c dt].
template <typename T>
void BM_PredictUpdateDelayedRoll(benchmark::State& state) {
  const std::vector<T> z = as<T>(trajectory().roll_measured);
  const T offset = T(-2e-3);
  const T variance = T(kRollNoise * kRollNoise);
  run_predict_update<T>(state, 3, [&](RollFilter<T>& f, std::size_t i) {
    const typename RollFilter<T>::Row3 H = f.roll_row_at(offset);
    const T residual = spinroll::wrap_pi(f.roll() + f.rate() * offset - z[i - 2]);
    return f.update(H, residual, variance, T(5));
  });
}

template <typename T>
void BM_MagnetometerMeasure(benchmark::State& state) {
  const std::vector<T> my = as<T>(trajectory().mag_y);
  const std::vector<T> mz = as<T>(trajectory().mag_z);
  spinroll::MagnetometerSource<T> mag{typename spinroll::MagnetometerSource<T>::Settings{}};
  std::size_t i = 0;
  for (auto _ : state) {
    const auto m = mag.measure(my[i], mz[i]);
    benchmark::DoNotOptimize(m);
    i = (i + 1) & (kTable - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

BENCHMARK_TEMPLATE(BM_Predict, float);
BENCHMARK_TEMPLATE(BM_Predict, double);
BENCHMARK_TEMPLATE(BM_UpdateRoll, float);
BENCHMARK_TEMPLATE(BM_UpdateRoll, double);
BENCHMARK_TEMPLATE(BM_PredictUpdateRoll, float);
BENCHMARK_TEMPLATE(BM_PredictUpdateRoll, double);
BENCHMARK_TEMPLATE(BM_PredictUpdateDelayedRoll, float);
BENCHMARK_TEMPLATE(BM_PredictUpdateDelayedRoll, double);
BENCHMARK_TEMPLATE(BM_MagnetometerMeasure, float);
BENCHMARK_TEMPLATE(BM_MagnetometerMeasure, double);

/// Estimate rows as the estimator writes them along the trajectory.
std::vector<spinroll::io::EstimateRow> estimate_rows() {
  const Trajectory& tr = trajectory();
  RollFilter<double> f = started_filter<double>(tr.gyro[0]);
  std::vector<spinroll::io::EstimateRow> rows;
  rows.reserve(kTable);
  for (std::size_t i = 0; i < kTable; ++i) {
    spinroll::io::EstimateRow r;
    r.t_s = static_cast<double>(i) * kDt;
    if (i > 0) f.predict(tr.gyro[i], kDt);
    r.mag_sample = true;
    r.mag = f.update_roll(tr.roll_measured[i], kRollNoise * kRollNoise, 5.0);
    r.roll_rad = f.roll();
    r.roll_unwrapped_rad = f.roll_unwrapped();
    r.rate_rad_s = f.rate();
    r.gyro_bias_rad_s = f.errors().bias_rad_s;
    r.gyro_scale_error = f.errors().scale_error;
    r.roll_sigma_rad = f.roll_sigma();
    rows.push_back(r);
  }
  return rows;
}

void BM_AppendEstimateRow(benchmark::State& state) {
  const std::vector<spinroll::io::EstimateRow> rows = estimate_rows();
  std::string out;
  out.reserve(std::size_t{1} << 17);
  std::size_t i = 0;
  std::int64_t bytes = 0;
  for (auto _ : state) {
    spinroll::io::append_estimate_row(out, rows[i]);
    benchmark::DoNotOptimize(out.data());
    i = (i + 1) & (kTable - 1);
    if (out.size() >= (std::size_t{1} << 16)) {  // as the estimate command's sink does
      bytes += static_cast<std::int64_t>(out.size());
      out.clear();
    }
  }
  bytes += static_cast<std::int64_t>(out.size());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(bytes);
}
BENCHMARK(BM_AppendEstimateRow);

/// Cells as the simulator writes them: time stamps, gyro rates and field components.
std::vector<std::string> log_cells() {
  const Trajectory& tr = trajectory();
  std::vector<std::string> cells;
  cells.reserve(3 * kTable);
  for (std::size_t i = 0; i < kTable; ++i) {
    std::string s;
    spinroll::io::append_shortest(s, 1800.0 + static_cast<double>(i) * kDt);
    cells.push_back(s);
    s.clear();
    spinroll::io::append_fixed(s, tr.gyro[i], 9);
    cells.push_back(s);
    s.clear();
    spinroll::io::append_fixed(s, tr.mag_z[i], 9);
    cells.push_back(s);
  }
  return cells;
}

void BM_ParseNumber(benchmark::State& state) {
  const std::vector<std::string> cells = log_cells();
  const std::size_t n = cells.size();
  std::size_t i = 0;
  std::int64_t bytes = 0;
  for (auto _ : state) {
    bool bad = false;
    const std::optional<double> v = spinroll::io::parse_number(cells[i], bad);
    benchmark::DoNotOptimize(v);
    benchmark::DoNotOptimize(bad);
    bytes += static_cast<std::int64_t>(cells[i].size());
    if (++i == n) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(bytes);
}
BENCHMARK(BM_ParseNumber);

}  // namespace

BENCHMARK_MAIN();
