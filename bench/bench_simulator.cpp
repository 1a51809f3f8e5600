// Rows per second of the two streaming engines on the paper scenario
// (scenarios/paper-fig3-magnetometer.toml, 60 s at 1 kHz): the simulator (alone, and
// with the log-row formatting of `spinroll simulate`) and RollEstimator::process over
// the scenario's rows held in memory (no file, no parsing, no formatting); and the
// simulator on the bench scenario (scenarios/bench-7000-10000dps.toml: 10 kHz, every
// sensor, the encoder's edges).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "spinroll/config/scenario_file.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/noise_survey.hpp"
#include "spinroll/estimation/roll_estimator.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/log_writer.hpp"
#include "spinroll/sim/simulator.hpp"

namespace {

using spinroll::sim::Scenario;
using spinroll::sim::Simulator;

Scenario load(const std::string& name) {
  Scenario sc;
  const std::string path = SPINROLL_SOURCE_DIR "/scenarios/" + name;
  if (auto e = spinroll::config::load_scenario(path, sc)) {
    std::cerr << "bench_simulator: " << e->to_string() << '\n';
    std::exit(1);
  }
  return sc;
}

const Scenario& paper_scenario() {
  static const Scenario s = load("paper-fig3-magnetometer.toml");
  return s;
}

const Scenario& bench_scenario() {
  static const Scenario s = [] {
    Scenario sc = load("bench-7000-10000dps.toml");
    sc.duration_s = 10.0;  // 100,000 rows a pass
    return sc;
  }();
  return s;
}

/// The simulator's rows of `scenario`, a whole run each iteration.
void simulate_rows(benchmark::State& state, const Scenario& s) {
  std::int64_t rows = 0;
  for (auto _ : state) {
    Simulator sim(s, s.seed);
    spinroll::io::LogRow row;
    while (sim.next(row)) {
      benchmark::DoNotOptimize(row);
      ++rows;
    }
  }
  state.SetItemsProcessed(rows);
}

void BM_SimulatorRows(benchmark::State& state) {
  simulate_rows(state, paper_scenario());
}
BENCHMARK(BM_SimulatorRows)->Unit(benchmark::kMillisecond);

void BM_SimulatorBenchScenario(benchmark::State& state) {
  simulate_rows(state, bench_scenario());
}
BENCHMARK(BM_SimulatorBenchScenario)->Unit(benchmark::kMillisecond);

void BM_SimulatorRowsFormatted(benchmark::State& state) {
  const Scenario& s = paper_scenario();
  std::int64_t rows = 0;
  std::int64_t bytes = 0;
  std::string buffer;
  buffer.reserve(std::size_t{1} << 17);
  for (auto _ : state) {
    Simulator sim(s, s.seed);
    const auto columns = sim.columns();
    spinroll::io::LogRow row;
    while (sim.next(row)) {
      spinroll::io::append_log_row(buffer, row, columns);
      ++rows;
      if (buffer.size() >= (std::size_t{1} << 16)) {  // as `spinroll simulate` does
        benchmark::DoNotOptimize(buffer.data());
        bytes += static_cast<std::int64_t>(buffer.size());
        buffer.clear();
      }
    }
  }
  bytes += static_cast<std::int64_t>(buffer.size());
  state.SetItemsProcessed(rows);
  state.SetBytesProcessed(bytes);
}
BENCHMARK(BM_SimulatorRowsFormatted)->Unit(benchmark::kMillisecond);

/// The paper scenario's rows, and the tuning `spinroll estimate` derives from them.
struct EstimatorInput {
  std::vector<spinroll::io::LogRow> rows;
  spinroll::EstimatorSettings settings;
  spinroll::Tuning tuning;

  EstimatorInput() {
    const Scenario& s = paper_scenario();
    Simulator sim(s, s.seed);
    spinroll::io::LogRow row;
    while (sim.next(row)) rows.push_back(row);
    // The noise survey on the warm-up rows, as estimate_log does.
    spinroll::NoiseSurvey survey;
    for (const auto& r : rows) {
      survey.add(r);
      if (survey.gyro_samples() >= static_cast<std::size_t>(settings.warmup.gyro_samples) &&
          survey.mag_samples() >= static_cast<std::size_t>(settings.warmup.mag_samples))
        break;
    }
    tuning = spinroll::resolve_tuning(settings, survey.result());
  }
};

void BM_EstimatorProcess(benchmark::State& state) {
  static const EstimatorInput input;
  std::int64_t rows = 0;
  std::uint64_t accepted = 0;
  for (auto _ : state) {
    spinroll::RollEstimator estimator(input.settings, input.tuning);
    spinroll::io::EstimateRow out;
    for (const auto& r : input.rows) {
      if (spinroll::estimate_row(estimator, r, out)) benchmark::DoNotOptimize(out);
    }
    rows += static_cast<std::int64_t>(input.rows.size());
    accepted = estimator.counts().mag_accepted;
  }
  state.SetItemsProcessed(rows);
  state.counters["mag_accepted"] =
      benchmark::Counter(static_cast<double>(accepted) / static_cast<double>(input.rows.size()));
}
BENCHMARK(BM_EstimatorProcess)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
