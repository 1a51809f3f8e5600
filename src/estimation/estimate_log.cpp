#include "spinroll/estimation/estimate_log.hpp"

#include <algorithm>
#include <vector>

namespace spinroll {
namespace {

class FileSource final : public RowSource {
 public:
  explicit FileSource(io::SensorLogReader& reader) : reader_(reader) {}
  io::ReadStatus next(io::LogRow& row) override { return reader_.next(row); }
  io::Error error() const override { return reader_.error(); }
  bool has_magnetometer() const override {
    return reader_.has_column(io::Channel::mag_y) && reader_.has_column(io::Channel::mag_z);
  }

 private:
  io::SensorLogReader& reader_;
};

}  // namespace

std::optional<io::Error> estimate_rows(RowSource& source, const EstimatorSettings& settings,
                                       EstimateSink& sink, EstimateSummary& summary) {
  MagCalibration2D<double> cal;
  cal.offset = settings.magnetometer.offset;
  cal.soft_iron = settings.magnetometer.soft_iron;
  NoiseSurvey survey(cal);

  const bool has_mag = settings.magnetometer.enabled && source.has_magnetometer();
  const auto enough = [&] {
    return survey.gyro_samples() >= static_cast<std::size_t>(settings.warmup.gyro_samples) &&
           (!has_mag ||
            survey.mag_samples() >= static_cast<std::size_t>(settings.warmup.mag_samples));
  };

  // Warm-up: hold rows back until the survey has enough samples (bounded).
  const auto max_rows = static_cast<std::size_t>(settings.warmup.max_rows);
  std::vector<io::LogRow> held;
  held.reserve(std::min<std::size_t>(max_rows, std::size_t{1} << 16));
  io::LogRow row;
  bool more = true;
  while (held.size() < max_rows && !enough()) {
    const io::ReadStatus s = source.next(row);
    if (s == io::ReadStatus::error) return source.error();
    if (s == io::ReadStatus::end) {
      more = false;
      break;
    }
    survey.add(row);
    held.push_back(row);
  }

  summary.measured = survey.result();
  summary.tuning = resolve_tuning(settings, summary.measured);
  RollEstimator estimator(settings, summary.tuning);

  // The held rows go through the filter first; an error later in the input still
  // stops everything, and the caller discards the partial output.
  EstimateRow out;
  for (const io::LogRow& r : held)
    if (estimator.process(r, out)) sink.row(out);
  held = {};

  while (more) {
    const io::ReadStatus s = source.next(row);
    if (s == io::ReadStatus::error) return source.error();
    if (s == io::ReadStatus::end) break;
    if (estimator.process(row, out)) sink.row(out);
  }

  summary.counts = estimator.counts();
  summary.final_errors = estimator.filter().errors();
  summary.final_roll_sigma_rad = estimator.filter().roll_sigma();
  summary.final_covariance = estimator.filter().covariance();
  return std::nullopt;
}

std::optional<io::Error> estimate_log(const std::string& path, const EstimatorSettings& settings,
                                      EstimateSink& sink, EstimateSummary& summary) {
  io::SensorLogReader reader;
  if (auto e = reader.open(path, /*read_truth=*/false)) return e;
  sink.begin(reader.unknown_columns());
  FileSource source(reader);
  return estimate_rows(source, settings, sink, summary);
}

}  // namespace spinroll
