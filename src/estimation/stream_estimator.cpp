#include "spinroll/estimation/stream_estimator.hpp"

#include "spinroll/estimation/restamped_source.hpp"

#include <cmath>
#include <cstdint>

namespace spinroll {
namespace {

constexpr std::uint64_t kStreamProgressEvery = std::uint64_t{1} << 16;

}  // namespace

Tuning stream_tuning(const EstimatorSettings& settings) {
  NoiseLevels none;
  if (settings.magnetometer.expected_strength)
    none.mag_field_strength = *settings.magnetometer.expected_strength;
  Tuning t = resolve_tuning(settings, none);
  t.mag_calibration.offset = settings.magnetometer.offset;
  t.mag_calibration.soft_iron = settings.magnetometer.soft_iron;
  if (settings.magnetometer.delay_s) {
    t.mag_delay_s = *settings.magnetometer.delay_s;
    t.mag_delay_source = TuningSource::configured;
  }
  return t;
}

bool BurstCheck::add(double t_s) {
  if (decided_) return false;
  if (!started_) {
    started_ = true;
    first_t_ = last_t_ = t_s;
    return false;
  }
  if (n_ < kMaxSteps) steps_[n_++] = static_cast<float>(t_s - last_t_);
  last_t_ = t_s;
  if (t_s - first_t_ < detect_s_ && n_ < kMaxSteps) return false;
  decide();
  return bursty_;
}

void BurstCheck::decide() {
  decided_ = true;
  if (n_ < 2) return;
  double span = 0.0;
  for (std::size_t i = 0; i < n_; ++i) span += static_cast<double>(steps_[i]);
  const double mean = span / static_cast<double>(n_);
  std::size_t short_steps = 0, long_steps = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    const double s = static_cast<double>(steps_[i]);
    if (s < 0.25 * mean) ++short_steps;
    if (s > 2.0 * mean) ++long_steps;
  }
  bursty_ = 2 * short_steps >= n_ && long_steps > 0;
}

bool StreamEstimator::process(const SampleRow& row, RollEstimate& out) {
  if (!started()) {
    if (!settings_.magnetometer.expected_strength && row.has_mag) {
      const auto m = tuning_.mag_calibration.apply(row.mag_y, row.mag_z);
      const double strength = std::hypot(m[0], m[1]);
      if (std::isfinite(strength) && strength > 0.0) {
        tuning_.mag_field_strength = strength;
        if (!settings_.magnetometer.noise_sigma) tuning_.mag_sigma = 0.01 * strength;
      }
    }
    estimator_.emplace(settings_, tuning_);
  }
  // Arrival stamps that nothing rebuilds: the filter runs on them, and says it is not to be
  // trusted (offline, or with restamp = "on", they are rebuilt; docs/timing.md).
  if (row.has_gyro && settings_.timing.mode == timing::RestampMode::automatic &&
      !bursts_.decided() && bursts_.add(row.t_s)) {
    arrival_stamps_ = true;
    arrival_found_t_s_ = row.t_s;
    estimator_->force_inconsistent();
  }
  return estimator_->process(row, out);
}

Tuning StreamEstimator::tuning() const {
  return estimator_ ? estimator_->tuning() : tuning_;
}

EstimateSummary StreamEstimator::summary() const {
  EstimateSummary s;
  s.tuning = tuning();
  if (estimator_) estimator_->summarise(s);
  s.arrival_stamps_not_rebuilt = arrival_stamps_;
  s.arrival_stamps_found_t_s = arrival_found_t_s_;
  return s;
}

std::optional<io::Error> estimate_stream(RowSource& input, const EstimatorSettings& settings,
                                         EstimateSink& sink, EstimateSummary& summary) {
  if (auto e = check_timing(settings.timing)) return e;
  // The stamps go through the restamper unless `restamp = "off"`: under "auto" the first
  // `detect_s` of rows wait while it decides whether they are a host's arrival stamps; a
  // regular stream then passes straight through, a bursty one is rebuilt with the
  // restamper's latency (docs/timing.md).
  std::optional<RestampedSource> timed;
  if (settings.timing.mode != timing::RestampMode::off) timed.emplace(input, settings.timing);
  RowSource& source = timed ? static_cast<RowSource&>(*timed) : input;
  StreamEstimator estimator(settings);
  io::LogRow row;
  EstimateRow out;
  std::optional<io::Error> error;
  std::uint64_t rows_read = 0;
  for (;;) {
    // The sink hears of the run every so often (a Python caller handles its signals then).
    if (++rows_read % kStreamProgressEvery == 0) sink.progress(rows_read, -1.0);
    const io::ReadStatus s = source.next(row);
    if (s == io::ReadStatus::error) {
      error = source.error();
      break;
    }
    if (s == io::ReadStatus::end) break;
    if (estimate_row(estimator, row, out)) {
      sink.row(out);
      if (sink.stopped()) break;
    }
  }
  summary = estimator.summary();
  if (timed) summary.restamp = timed->result();
  return error;
}

}  // namespace spinroll

namespace spinroll {
namespace {

/// The rows of a sensor log read once, as they come (a pipe gives each line as it is written).
class StreamFileSource final : public RowSource {
 public:
  std::optional<io::Error> open(const std::string& path, const io::LogLimits& limits) {
    reader_.set_limits(limits);
    return reader_.open(path, /*read_truth=*/false);
  }
  [[nodiscard]] const io::SensorLogReader& reader() const { return reader_; }
  io::ReadStatus next(io::LogRow& row) override { return reader_.next(row); }
  io::Error error() const override { return reader_.error(); }
  bool has_magnetometer() const override {
    return reader_.has_column(io::Channel::mag_y) && reader_.has_column(io::Channel::mag_z);
  }
  std::uint64_t bytes_read() const override { return reader_.bytes_read(); }

 private:
  io::SensorLogReader reader_;
};

}  // namespace

std::optional<io::Error> estimate_log_stream(const std::string& path,
                                             const EstimatorSettings& settings, EstimateSink& sink,
                                             EstimateSummary& summary) {
  StreamFileSource source;
  if (auto e = source.open(path, settings.limits)) return e;
  sink.begin(source.reader().unknown_columns());
  return estimate_stream(source, settings, sink, summary);
}

}  // namespace spinroll
