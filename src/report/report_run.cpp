// spinroll report, the runs: each estimator over the log, its estimate written to the work
// directory and scored against the log's references (see report.hpp).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spinroll/estimation/smoother.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/estimate_file.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/report/report.hpp"

namespace spinroll::report {
namespace {

using io::Channel;

/// Writes estimate rows to an output file, in order.
class FileSink final : public EstimateSink {
 public:
  FileSink(io::AtomicFile& file, std::function<void(double)> progress, bool diagnostics = false)
      : file_(file), progress_(std::move(progress)), format_(diagnostics) {}
  void progress(std::uint64_t rows, double fraction) override {
    (void)rows;
    if (progress_) progress_(fraction);
  }
  void begin(const std::vector<std::string>& unknown) override { unknown_ = unknown; }
  void row(const EstimateRow& r) override {
    format_.append_row(file_.buffer(), r);
    file_.written();
  }
  /// The header, should no row have come.
  void end() { format_.append_end(file_.buffer()); }
  [[nodiscard]] const std::vector<std::string>& unknown_columns() const { return unknown_; }

 private:
  io::AtomicFile& file_;
  std::function<void(double)> progress_;
  io::EstimateFormat format_;
  std::vector<std::string> unknown_;
};

EstimatorMode mode_of(ReportSource s) noexcept {
  switch (s) {
    case ReportSource::magnetometer_only:
      return EstimatorMode::magnetometer_only;
    case ReportSource::gyro_only:
      return EstimatorMode::gyro_only;
    case ReportSource::filter:
    case ReportSource::smoothed:
      break;
  }
  return EstimatorMode::filter;
}

}  // namespace

const char* to_string(ReportSource s) noexcept {
  switch (s) {
    case ReportSource::magnetometer_only:
      return "magnetometer alone";
    case ReportSource::gyro_only:
      return "gyro alone";
    case ReportSource::smoothed:
      return "full filter, smoothed";
    case ReportSource::filter:
      break;
  }
  return "full filter";
}

const char* file_stem(ReportSource s) noexcept {
  switch (s) {
    case ReportSource::magnetometer_only:
      return "magnetometer";
    case ReportSource::gyro_only:
      return "gyro";
    case ReportSource::smoothed:
      return "smoothed";
    case ReportSource::filter:
      break;
  }
  return "filter";
}

const SourceScores* LogReport::find(ReportSource s) const noexcept {
  for (const SourceScores& x : sources)
    if (x.source == s) return &x;
  return nullptr;
}

std::optional<io::Error> build_log_report(const std::string& log_path,
                                          const EstimatorSettings& settings,
                                          const ReportOptions& options, const std::string& work_dir,
                                          LogReport& report) {
  report = LogReport{};
  report.log_path = log_path;
  report.settings = settings;
  report.settings.mode = EstimatorMode::filter;
  {
    io::SensorLogReader probe;
    if (auto e = probe.open(log_path)) return e;
    report.has_truth = probe.has_column(Channel::roll_true);
    report.has_encoder = probe.has_column(Channel::encoder);
    report.has_magnetometer = settings.magnetometer.enabled && probe.has_column(Channel::mag_y) &&
                              probe.has_column(Channel::mag_z);
    report.unknown_columns = probe.unknown_columns();
  }

  std::vector<ReportSource> sources;
  if (report.has_magnetometer) sources.push_back(ReportSource::magnetometer_only);
  sources.push_back(ReportSource::gyro_only);
  sources.push_back(ReportSource::filter);
  if (options.smooth) sources.push_back(ReportSource::smoothed);
  for (const ReportSource source : sources) {
    SourceScores s;
    s.source = source;
    s.estimate_path = work_dir + "/" + file_stem(source) + ".csv";
    EstimatorSettings run = settings;
    run.mode = mode_of(source);
    EstimateSummary summary;
    {
      io::AtomicFile file;
      if (auto e = file.open(s.estimate_path)) return e;
      const char* name = to_string(source);
      FileSink sink(file,
                    options.progress ? std::function<void(double)>([&options, name](double f) {
                      options.progress(name, f);
                    })
                                     : std::function<void(double)>(),
                    /*diagnostics=*/source == ReportSource::filter);
      std::optional<io::Error> error;
      if (source == ReportSource::smoothed) {
        SmoothOptions smooth;
        smooth.scratch_dir = work_dir;
        error = smooth_log(log_path, run, smooth, sink, summary);
      } else {
        error = estimate_log(log_path, run, sink, summary);
      }
      if (error) return error;
      sink.end();
      if (auto e = file.commit()) return e;
    }
    if (source == ReportSource::filter) report.summary = summary;

    for (const char* reference : {"truth", "encoder"}) {
      const bool truth = reference == std::string_view("truth");
      if (!(truth ? report.has_truth : report.has_encoder)) continue;
      eval::EvaluationOptions evaluation_options;
      evaluation_options.settle_s = options.settle_s;
      evaluation_options.encoder_counts_per_rev = settings.geometry.encoder_counts_per_rev;
      evaluation_options.reference = reference;
      eval::Evaluation evaluation;
      if (auto e = eval::evaluate(s.estimate_path, log_path, evaluation_options, evaluation)) {
        // The estimate is the report's own, not the user's: name the log instead.
        if (e->file == s.estimate_path) {
          e->file = log_path;
          e->line = e->column = 0;
          e->column_name.clear();
        }
        return e;
      }
      (truth ? s.truth : s.encoder) = std::move(evaluation);
    }
    report.sources.push_back(std::move(s));
  }
  return std::nullopt;
}

}  // namespace spinroll::report
