#include "spinroll/estimation/estimate_log.hpp"

#include <vector>

#include "spinroll/io/sensor_log.hpp"

namespace spinroll {

std::optional<io::Error> estimate_log(const std::string& path, const EstimatorSettings& settings,
                                      EstimateSink& sink, EstimateSummary& summary) {
  io::SensorLogReader reader;
  if (auto e = reader.open(path)) return e;
  sink.begin(reader.unknown_columns());

  MagCalibration2D<double> cal;
  cal.offset = settings.magnetometer.offset;
  cal.soft_iron = settings.magnetometer.soft_iron;
  NoiseSurvey survey(cal);

  const bool has_mag = settings.magnetometer.enabled && reader.has_column(io::Channel::mag_y) &&
                       reader.has_column(io::Channel::mag_z);
  const auto enough = [&] {
    return survey.gyro_samples() >= static_cast<std::size_t>(settings.warmup.gyro_samples) &&
           (!has_mag || survey.mag_samples() >= static_cast<std::size_t>(settings.warmup.mag_samples));
  };

  // Warm-up: hold rows back until the survey has enough samples (bounded).
  std::vector<io::LogRow> held;
  held.reserve(static_cast<std::size_t>(std::min(settings.warmup.max_rows, 1 << 16)));
  io::LogRow row;
  bool more = true;
  while (held.size() < static_cast<std::size_t>(settings.warmup.max_rows) && !enough()) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) return reader.error();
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

  // The rows held back are valid (they were read); an error later in the file still
  // stops everything, and the caller discards the partial output.
  EstimateRow out;
  for (const io::LogRow& r : held)
    if (estimator.process(r, out)) sink.row(out);
  held.clear();
  held.shrink_to_fit();

  while (more) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) return reader.error();
    if (s == io::ReadStatus::end) break;
    if (estimator.process(row, out)) sink.row(out);
  }

  summary.counts = estimator.counts();
  summary.final_errors = estimator.filter().errors();
  summary.final_roll_sigma_rad = estimator.filter().roll_sigma();
  return std::nullopt;
}

}  // namespace spinroll
