// Long run of the float filter: 10^9 predict steps at 1 kHz (11.6 days of spin at
// 7,000-10,000 deg/s) with a roll update every 5 steps and a rate update (H = [0, w, 1],
// the accelerometers' kind) every 100, checking after every step that the covariance
// stays symmetric positive definite: exactly symmetric and a Cholesky factorisation in
// float after every step, its eigenvalues in double every 4096 steps. A check of numerical
// health, not a timing: it reports what it found as counters (the smallest ratio of the
// eigenvalues seen) and fails (SkipWithError) on the first covariance that is not SPD.
//
//   build/bench/bench_spd_long_run                        10^9 steps, about 100 s of CPU
//   SPINROLL_SPD_STEPS=10000000 build/bench/bench_spd_long_run  a shorter run
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/roll_filter.hpp"

namespace {

using spinroll::RollFilter;
using spinroll::RollFilterSettings;

/// A small, fast generator of uniform and Gaussian numbers (xorshift64*, Box-Muller).
class Noise {
 public:
  double uniform() noexcept {
    s_ ^= s_ >> 12;
    s_ ^= s_ << 25;
    s_ ^= s_ >> 27;
    return static_cast<double>((s_ * 0x2545F4914F6CDD1Dull) >> 11) * 0x1p-53;
  }
  double gaussian() noexcept {
    if (have_) {
      have_ = false;
      return spare_;
    }
    const double u = std::max(uniform(), 1e-300), v = uniform();
    const double r = std::sqrt(-2.0 * std::log(u));
    spare_ = r * std::sin(2.0 * spinroll::kPi<double> * v);
    have_ = true;
    return r * std::cos(2.0 * spinroll::kPi<double> * v);
  }

 private:
  std::uint64_t s_{0x9E3779B97F4A7C15ull};
  bool have_{false};
  double spare_{0.0};
};

std::int64_t steps_to_run() {
  if (const char* env = std::getenv("SPINROLL_SPD_STEPS")) return std::max(1LL, std::atoll(env));
  return 1000000000LL;
}

void BM_FloatFilterLongRunSpd(benchmark::State& state) {
  const std::int64_t steps = steps_to_run();
  constexpr double dt = 1e-3;
  for (auto _ : state) {
    RollFilterSettings<float> s;
    s.gyro_noise_psd = static_cast<float>(0.001 * dt);
    s.scale_rw_psd = 1e-12f;
    s.bias_rw_psd = 1e-10f;
    RollFilter<float> f(s);
    Noise noise;
    double roll = 0.0;  // the truth, in double
    double rate = 150.0;
    f.initialise(0.0f, {}, static_cast<float>(0.95 * rate + 0.01));
    double min_ratio = 1.0;  // smallest (min eigenvalue / max eigenvalue) seen
    std::int64_t accepted = 0;
    for (std::int64_t i = 1; i <= steps; ++i) {
      // 122-175 rad/s (7,000-10,000 deg/s), changing slowly.
      rate = 148.5 + 26.5 * std::sin(2e-5 * static_cast<double>(i));
      roll += rate * dt;
      f.predict(static_cast<float>(0.95 * rate + 0.01 + 0.0316 * noise.gaussian()),
                static_cast<float>(dt));
      if (i % 5 == 0) {
        const float z = static_cast<float>(spinroll::wrap_pi(roll + 0.01 * noise.gaussian()));
        accepted += f.update_roll(z, 1e-4f, 5.0f).accepted() ? 1 : 0;
      }
      if (i % 100 == 0) {
        // A rate measurement: nominal corrected rate minus measured, H = [0, w, 1] / (1 + k).
        const auto e = f.errors();
        const float c = 1.0f / (1.0f + e.scale_error);
        const float measured = static_cast<float>(rate + 0.05 * noise.gaussian());
        const Eigen::Matrix<float, 1, 3> H(0.0f, f.rate() * c, c);
        accepted += f.update(H, f.rate() - measured, 0.0025f, 5.0f).accepted() ? 1 : 0;
      }
      const auto& P = f.covariance();
      const bool symmetric = P(0, 1) == P(1, 0) && P(0, 2) == P(2, 0) && P(1, 2) == P(2, 1);
      Eigen::LLT<Eigen::Matrix3f> llt(P);
      if (!symmetric || llt.info() != Eigen::Success || !P.allFinite()) {
        state.SkipWithError(
            ("covariance not symmetric positive definite at step " + std::to_string(i)).c_str());
        return;
      }
      if (i % 4096 == 0) {
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(P.cast<double>());
        const auto ev = eig.eigenvalues();
        min_ratio = std::min(min_ratio, ev(0) / ev(2));
        if (!(ev(0) > 0.0)) {
          state.SkipWithError(("a non-positive eigenvalue at step " + std::to_string(i)).c_str());
          return;
        }
      }
    }
    state.counters["steps"] = static_cast<double>(steps);
    state.counters["updates_accepted"] = static_cast<double>(accepted);
    state.counters["min_eigen_ratio"] = min_ratio;
    state.counters["roll_sigma_rad"] = f.roll_sigma();
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_FloatFilterLongRunSpd)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
