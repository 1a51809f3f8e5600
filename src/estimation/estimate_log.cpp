#include "spinroll/estimation/estimate_log.hpp"

#include "spinroll/core/angle.hpp"
#include "spinroll/estimation/any_estimator.hpp"
#include "spinroll/estimation/read_ahead_source.hpp"
#include "spinroll/estimation/restamped_source.hpp"
#include "spinroll/estimation/roll_estimator.hpp"
#include "spinroll/estimation/segments.hpp"
#include "spinroll/sources/gyro/saturation.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <vector>

namespace spinroll {
namespace {

class FileSource final : public RowSource {
 public:
  FileSource(std::string path, const io::LogLimits& limits)
      : path_(std::move(path)), limits_(limits) {}
  /// Opens the log (again, for a second pass: a fresh reader from the first row).
  std::optional<io::Error> open() {
    reader_ = std::make_unique<io::SensorLogReader>();
    reader_->set_limits(limits_);
    return reader_->open(path_, /*read_truth=*/false);
  }
  [[nodiscard]] const io::SensorLogReader& reader() const { return *reader_; }
  bool can_rewind() const override {
    std::error_code ec;
    return path_ != "-" && std::filesystem::is_regular_file(path_, ec);
  }
  bool rewind() override { return !open(); }
  std::uint64_t size_bytes() const override {
    std::error_code ec;
    const auto n = std::filesystem::file_size(path_, ec);
    return ec ? 0 : static_cast<std::uint64_t>(n);
  }
  io::ReadStatus next(io::LogRow& row) override { return reader_->next(row); }
  io::Error error() const override { return reader_->error(); }
  bool has_channel(io::Channel c) const override { return reader_->has_column(c); }
  bool has_magnetometer() const override {
    return reader_->has_column(io::Channel::mag_y) && reader_->has_column(io::Channel::mag_z);
  }
  std::uint64_t bytes_read() const override { return reader_->bytes_read(); }

 private:
  std::string path_;
  io::LogLimits limits_;
  std::unique_ptr<io::SensorLogReader> reader_;
};

// The delay fit reads at most this much of the log (s) a first time.
constexpr double kDelayFitS = 120.0;

// The magnetometer is weighted by its roll noise against the gyro when that is this many
// times what the samples' own noise gives.
constexpr double kRollNoiseFactor = 2.0;

// Progress is reported every this many rows read.
constexpr std::uint64_t kProgressEvery = std::uint64_t{1} << 16;
// A calibration fitted on the spinning segments alone needs this much of them: a few turns
// and samples enough for the five parameters of the ellipse many times over.
constexpr double kMinSpinTurnsForCalibration = 3.0;
constexpr std::size_t kMinSpinSamplesForCalibration = 64;

// A measured delay is taken when it stands far clear of its uncertainty (the fit's sigma
// is optimistic: the residual holds the integrated gyro noise, which is not white) and is
// plausible: 0.3 to 50 ms either way (below 0.3 ms, delays from noise come out of the fit
// on some logs).
bool delay_significant(double d, double sigma) {
  return std::fabs(d) > 10.0 * sigma && std::fabs(d) > 3e-4 && std::fabs(d) < 0.05;
}

// The magnetometer's and the gyro's delays. The fit measures the magnetometer against the
// gyro angle integrated by the trapezoid rule: relative to it, a gyro whose sample is the
// mean over its interval lags by half an interval, and a configured gyro delay adds. What is
// left is the magnetometer's own delay; a negative one is the gyro lagging more than it was
// told (no sensor reports what has not happened yet), and is taken as the gyro's delay.
void resolve_delays(const EstimatorSettings& settings, const NoiseLevels& m, Tuning& t) {
  if (settings.magnetometer.delay_s) {
    t.mag_delay_s = *settings.magnetometer.delay_s;
    t.mag_delay_source = TuningSource::configured;
    return;
  }
  if (!m.mag_delay_s || !m.mag_delay_sigma_s) return;
  t.mag_delay_sigma_s = *m.mag_delay_sigma_s;
  const double half =
      settings.gyro.output == GyroSettings::Output::interval_mean ? 0.5 * t.gyro_dt_s : 0.0;
  const double known = half + t.gyro_delay_s;
  const double relative = *m.mag_delay_s;
  if (!delay_significant(relative, *m.mag_delay_sigma_s)) {
    // Nothing measurable between the two: the magnetometer is as late as the gyro is.
    if (known != 0.0) {
      t.mag_delay_s = known;
      t.mag_delay_source = TuningSource::measured;
    }
    return;
  }
  const double mag = relative + known;
  if (mag >= 0.0 || t.gyro_delay_source != TuningSource::fallback) {
    t.mag_delay_s = mag;
    t.mag_delay_source = TuningSource::measured;
  } else {
    t.gyro_delay_s = -mag;
    t.gyro_delay_source = TuningSource::measured;
  }
}

std::optional<io::Error> estimate_timed_rows(RowSource& source, const EstimatorSettings& settings,
                                             EstimateSink& sink, EstimateSummary& summary) {
  // The smoother records the double filter's steps: refused before anything is read.
  if (sink.filter_observer() != nullptr && settings.scalar == EstimatorScalar::single_precision) {
    io::Error e;
    e.message =
        "the smoother runs on the double filter: estimator.scalar = \"float\" cannot be smoothed";
    return e;
  }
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
  // Progress: the fraction of the input read, over the passes made of it.
  int passes = 1;
  std::uint64_t first_pass_rows = 0;
  const double size = static_cast<double>(source.size_bytes());
  const auto done = [&](int pass) {
    if (!(size > 0.0)) return -1.0;
    return (pass + static_cast<double>(source.bytes_read()) / size) / passes;
  };
  while (held.size() < max_rows && !enough()) {
    const io::ReadStatus s = source.next(row);
    if (s == io::ReadStatus::error) return source.error();
    if (s == io::ReadStatus::end) {
      more = false;
      break;
    }
    survey.add(row);
    held.push_back(row);
    if (held.size() % kProgressEvery == 0) sink.progress(held.size(), done(0));
  }
  std::uint64_t rows_read = held.size();

  // The magnetometer's calibration: fitted to the held rows (or configured), then its
  // picture decides whether and how much to trust it; the noise levels are measured again
  // on the calibrated samples.
  MagCalibration2D<double> calibration = cal;
  std::optional<CalibrationPicture> picture;
  if (has_mag) {
    std::vector<std::array<double, 2>> raw;
    raw.reserve(survey.mag_samples() + 8);
    for (const io::LogRow& r : held)
      if (r.has(io::Channel::mag_y) && r.has(io::Channel::mag_z))
        raw.push_back({r[io::Channel::mag_y], r[io::Channel::mag_z]});
    EllipseCalibration configured;
    configured.offset = cal.offset;
    configured.soft_iron = cal.soft_iron;
    const bool fit =
        settings.magnetometer.calibration == MagnetometerSettings::Calibration::automatic;
    CalibrationPicture first =
        calibrate(raw, 0.0, settings.magnetometer.expected_strength, fit ? nullptr : &configured);
    // A picture that is not a clean circle over the held rows may be one over the spinning
    // segments alone (a log with rest and handling around a spin: a tilting axis changes
    // the transverse field's strength there); it is taken when it is the better one.
    if (fit && (!first.calibration || first.adequacy.verdict != MagVerdict::adequate)) {
      SegmentFinder finder;
      for (const io::LogRow& r : held)
        if (r.has(io::Channel::gyro_x)) finder.add(r.t_s, r[io::Channel::gyro_x]);
      const std::vector<Segment> segments = finder.segments();
      double spin_turns = 0.0;
      for (const Segment& g : segments)
        if (g.kind == SegmentKind::spinning) spin_turns += std::fabs(g.turns);
      std::vector<std::array<double, 2>> spinning;
      SpinningCursor spin(segments);
      if (spin_turns >= kMinSpinTurnsForCalibration)
        for (const io::LogRow& r : held)
          if (r.has(io::Channel::mag_y) && r.has(io::Channel::mag_z) && spin.at(r.t_s))
            spinning.push_back({r[io::Channel::mag_y], r[io::Channel::mag_z]});
      if (spinning.size() >= kMinSpinSamplesForCalibration && spinning.size() < raw.size()) {
        CalibrationPicture on_spin =
            calibrate(spinning, 0.0, settings.magnetometer.expected_strength, nullptr);
        if (on_spin.calibration &&
            (!first.calibration || on_spin.adequacy.verdict < first.adequacy.verdict)) {
          first = std::move(on_spin);
          raw = std::move(spinning);
          summary.mag_calibrated_on_spin = true;
        }
      }
    }
    if (first.calibration) {
      calibration.offset = first.calibration->offset;
      calibration.soft_iron = first.calibration->soft_iron;
      NoiseSurvey calibrated(calibration);
      for (const io::LogRow& r : held) calibrated.add(r);
      survey = calibrated;
      const NoiseLevels n = survey.result();
      const double noise_radius = n.mag_radial_sigma && n.mag_field_strength
                                      ? *n.mag_radial_sigma / *n.mag_field_strength
                                      : 0.0;
      picture = calibrate(raw, noise_radius, settings.magnetometer.expected_strength,
                          &*first.calibration);
    } else {
      picture = first;
    }
  }

  summary.measured = survey.result();
  // The tuning from the measured levels and the calibration; the delays come after.
  const auto tuning_of = [&](const NoiseLevels& measured) {
    Tuning t = resolve_tuning(settings, measured);
    t.mag_calibration = calibration;
    t.mag_picture = picture;
    t.mag_while_spinning = summary.mag_calibrated_on_spin;
    if (picture) {
      const auto& a = picture->adequacy;
      t.mag_usable = a.verdict != MagVerdict::not_usable;
      if (a.verdict == MagVerdict::degraded && a.noise_radius_rms > 0.0)
        t.mag_variance_scale = std::clamp(std::pow(a.radius_rms / a.noise_radius_rms, 2), 1.0, 1e4);
    }
    // A roll noise against the gyro well above what the samples' noise gives (by more than
    // kRollNoiseFactor): the magnetometer is weighted by what it does.
    if (measured.mag_roll_noise_rad && t.mag_field_strength > 0.0 && t.mag_sigma > 0.0 &&
        !settings.magnetometer.noise_sigma) {
      t.mag_roll_noise_rad = *measured.mag_roll_noise_rad;
      const double white = t.mag_sigma / t.mag_field_strength;
      const double ratio = t.mag_roll_noise_rad / white;
      if (ratio > kRollNoiseFactor)
        t.mag_variance_scale = std::max(t.mag_variance_scale, std::min(ratio * ratio, 1e4));
    }
    return t;
  };

  // The delays from the first two minutes of the log, when it can be read twice (the rows
  // are read again from the start afterwards): the held rows are a few seconds, often less
  // than one cycle of the rate's variation that separates a delay from the gyro's drift
  // (the fits' precision grows with the stretch). The magnetometer's is fitted against the
  // raw gyro angle; the gyro's against the light sensors' roll and the accelerometers'
  // against the filter's roll come from the estimator run over the stretch (a dry run,
  // its output discarded), so that the run itself has them from its first row.
  const bool fit_mag_delay = has_mag && !settings.magnetometer.delay_s &&
                             (!picture || picture->adequacy.verdict != MagVerdict::not_usable);
  const bool has_light = settings.optical.enabled && (source.has_channel(io::Channel::light_1) ||
                                                      source.has_channel(io::Channel::light_2));
  const bool has_acc =
      settings.accelerometer.enabled && settings.geometry.accelerometer_radius_m > 0.0 &&
      source.has_channel(io::Channel::acc_y) && source.has_channel(io::Channel::acc_z);
  const bool dry_run =
      (has_light && !settings.gyro.delay_s) || (has_acc && !settings.accelerometer.delay_s);
  std::optional<Tuning> dry_tuning;
  // A log held back whole is all there: its held rows are the first pass.
  if ((fit_mag_delay || dry_run) && (!more || source.can_rewind()) &&
      settings.mode == EstimatorMode::filter) {
    MagnetometerDrift drift(calibration, settings.magnetometer.disturbance_fraction);
    std::optional<RollEstimator> dry;
    if (dry_run) dry.emplace(settings, tuning_of(summary.measured));
    EstimateRow discarded;
    const double t_first = held.empty() ? 0.0 : held.front().t_s;
    // A saturated gyro's angle is no measure either: the fit ends there too.
    GyroSaturationDetector<double>::Settings gs;
    gs.range_rad_s = settings.gyro.range_rad_s.value_or(0.0);
    gs.detect_flat_tops = settings.gyro.detect_saturation;
    gs.noise_sigma_rad_s = summary.measured.gyro_sigma_rad_s.value_or(0.0);
    GyroSaturationDetector<double> saturation(gs);
    for (const io::LogRow& r : held)
      if (r.has(io::Channel::gyro_x)) (void)saturation.saturated(r[io::Channel::gyro_x]);
    // A calibration that holds only while the body spins: the fit sees the spinning rows
    // alone (the rows between spins are a gap to it: each spin is a segment of its own).
    RateBlocks blocks;
    const auto fits = [&](const io::LogRow& r) {
      if (!summary.mag_calibrated_on_spin) return true;
      Segment closed;
      if (r.has(io::Channel::gyro_x)) (void)blocks.add(r.t_s, r[io::Channel::gyro_x], closed);
      return blocks.last_kind() == SegmentKind::spinning;
    };
    for (const io::LogRow& r : held) {
      if (fit_mag_delay && fits(r)) drift.add(r);
      if (dry) (void)estimate_row(*dry, r, discarded);
    }
    std::uint64_t read = held.size();
    bool saturated = false;
    while (more) {
      const io::ReadStatus s = source.next(row);
      if (s == io::ReadStatus::error) return source.error();
      if (s == io::ReadStatus::end) break;
      if (row.t_s - t_first > kDelayFitS) break;  // long enough; a long log is not read twice
      saturated = saturated ||
                  (row.has(io::Channel::gyro_x) && saturation.saturated(row[io::Channel::gyro_x]));
      // The clean stretch before a disturbance or a saturation is all the fit takes.
      if (fit_mag_delay && !saturated && !drift.ended() && fits(row)) drift.add(row);
      if (dry)
        (void)estimate_row(*dry, row, discarded);
      else if (saturated || drift.ended())
        break;
      if (++read % kProgressEvery == 0) sink.progress(read, done(0));
    }
    if (more) {
      passes = 2;
      first_pass_rows = read;
      if (!source.rewind()) {
        io::Error e;
        e.message = "cannot read the log a second time";
        return e;
      }
      held.clear();
    }
    if (const auto f = drift.regression().fit(); fit_mag_delay && f) {
      summary.measured.mag_delay_s = f->delay_s;
      summary.measured.mag_delay_sigma_s = f->sigma_s;
    }
    if (const auto v = drift.roll_noise().white_equivalent_variance(); fit_mag_delay && v)
      summary.measured.mag_roll_noise_rad = std::sqrt(*v);
    if (const auto r = drift.gyro_per_magnetometer(); fit_mag_delay && r) {
      summary.measured.gyro_per_magnetometer = r;
      summary.measured.gaps = drift.gaps();
    }
    if (dry) dry_tuning = dry->tuning();
  }
  summary.tuning = tuning_of(summary.measured);
  if (dry_tuning) {
    // What the dry run measured, the run keeps (and measures no more).
    if (dry_tuning->gyro_delay_source == TuningSource::measured) {
      summary.tuning.gyro_delay_s = dry_tuning->gyro_delay_s;
      summary.tuning.gyro_delay_source = TuningSource::measured;
      summary.tuning.gyro_delay_refined = dry_tuning->gyro_delay_refined;
    }
    if (dry_tuning->acc_delay_source == TuningSource::measured) {
      summary.tuning.acc_delay_s = dry_tuning->acc_delay_s;
      summary.tuning.acc_delay_source = TuningSource::measured;
    }
  }
  if (has_mag && summary.tuning.mag_usable)
    resolve_delays(settings, summary.measured, summary.tuning);
  // The estimator the settings ask for, over every row.
  AnyEstimator estimator(settings, summary.tuning);
  // A float estimator has no double filter to observe: the smoother was refused above.
  (void)estimator.set_filter_observer(sink.filter_observer());

  // The held rows go through the filter first; an error later in the input still
  // stops everything, and the caller discards the partial output.
  EstimateRow out;
  SegmentFinder segments;
  for (const io::LogRow& r : held) {
    if (sink.stopped()) break;
    if (r.has(io::Channel::gyro_x)) segments.add(r.t_s, r[io::Channel::gyro_x]);
    if (estimate_row(estimator, r, out)) sink.row(out);
  }
  held = {};

  while (more && !sink.stopped()) {
    const io::ReadStatus s = source.next(row);
    if (s == io::ReadStatus::error) return source.error();
    if (s == io::ReadStatus::end) break;
    if (row.has(io::Channel::gyro_x)) segments.add(row.t_s, row[io::Channel::gyro_x]);
    if (estimate_row(estimator, row, out)) sink.row(out);
    if (++rows_read % kProgressEvery == 0)
      sink.progress(first_pass_rows + rows_read, done(passes - 1));
  }

  estimator.summarise(summary);
  summary.segments = segments.segments();
  summary.segments_dropped = segments.dropped();
  // The delays measured while filtering are the ones the run ended with.
  const Tuning ran = estimator.tuning();
  summary.tuning.gyro_delay_s = ran.gyro_delay_s;
  summary.tuning.gyro_delay_source = ran.gyro_delay_source;
  summary.tuning.gyro_delay_refined = ran.gyro_delay_refined;
  summary.tuning.acc_delay_s = ran.acc_delay_s;
  summary.tuning.acc_delay_source = ran.acc_delay_source;
  if (ran.mag_delay_refined) {
    summary.tuning.mag_delay_s = ran.mag_delay_s;
    summary.tuning.mag_delay_sigma_s = ran.mag_delay_sigma_s;
    summary.tuning.mag_delay_source = ran.mag_delay_source;
    summary.tuning.mag_delay_refined = true;
  }
  return std::nullopt;
}

}  // namespace

std::optional<io::Error> estimate_rows(RowSource& source, const EstimatorSettings& settings,
                                       EstimateSink& sink, EstimateSummary& summary) {
  if (auto e = check_timing(settings.timing)) return e;
  if (settings.timing.mode == timing::RestampMode::off)
    return estimate_timed_rows(source, settings, sink, summary);
  RestampedSource timed(source, settings.timing);
  auto error = estimate_timed_rows(timed, settings, sink, summary);
  summary.restamp = timed.result();
  return error;
}

std::optional<io::Error> estimate_log(const std::string& path, const EstimatorSettings& settings,
                                      EstimateSink& sink, EstimateSummary& summary) {
  FileSource file(path, settings.limits);
  if (auto e = file.open()) return e;
  sink.begin(file.reader().unknown_columns());
  // The log is read and parsed on a thread of its own, ahead of the filter.
  ReadAheadSource source(file);
  return estimate_rows(source, settings, sink, summary);
}

}  // namespace spinroll
