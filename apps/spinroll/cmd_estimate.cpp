// spinroll estimate LOG.csv -o EST.csv [--config FILTER.toml]
#include <cstdio>
#include <iostream>

#include "common.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/estimate_file.hpp"
#include "spinroll/io/estimator_config.hpp"

namespace spinroll::cli {
namespace {

struct EstimateOptions {
  std::string log;
  std::string output;
  std::string config;
  std::string baseline;
  bool verbose{false};
};

/// Writes estimate rows to the atomic output file.
class FileSink final : public EstimateSink {
 public:
  FileSink(io::AtomicFile& file, std::string log) : file_(file), log_(std::move(log)) {
    io::append_estimate_header(buffer_);
  }
  void begin(const std::vector<std::string>& unknown) override {
    if (unknown.empty()) return;
    std::string list;
    for (const auto& u : unknown) list += (list.empty() ? "" : ", ") + u;
    print_warning(log_ + ": ignoring unknown column" + (unknown.size() > 1 ? "s: " : ": ") + list);
  }
  void row(const EstimateRow& r) override {
    io::append_estimate_row(buffer_, r);
    if (buffer_.size() >= (std::size_t{1} << 16)) flush();
  }
  void flush() {
    file_.write(buffer_);
    buffer_.clear();
  }

 private:
  io::AtomicFile& file_;
  std::string log_;
  std::string buffer_;
};

void print_summary(const EstimateSummary& s) {
  const auto& t = s.tuning;
  std::fprintf(stderr,
               "spinroll: gyro noise %.4g rad/s per sample (%s), dt %.4g s\n"
               "spinroll: magnetometer noise %.4g per component (%s), field %.4g\n"
               "spinroll: %llu gyro rows, %llu magnetometer samples: %llu used, %llu rejected, "
               "%llu weak, %llu re-acquisitions\n"
               "spinroll: final bias %.6g rad/s, scale-factor error %.6g, roll sigma %.3g rad\n",
               t.gyro_sigma_rad_s, to_string(t.gyro_sigma_source), t.gyro_dt_s, t.mag_sigma,
               to_string(t.mag_sigma_source), t.mag_field_strength,
               static_cast<unsigned long long>(s.counts.gyro_rows),
               static_cast<unsigned long long>(s.counts.mag_samples),
               static_cast<unsigned long long>(s.counts.mag_accepted),
               static_cast<unsigned long long>(s.counts.mag_rejected),
               static_cast<unsigned long long>(s.counts.mag_weak),
               static_cast<unsigned long long>(s.counts.reacquisitions), s.final_errors.bias_rad_s,
               s.final_errors.scale_error, s.final_roll_sigma_rad);
}

int run(const EstimateOptions& o) {
  EstimatorSettings settings;
  if (!o.config.empty())
    if (auto e = io::load_estimator_config(o.config, settings)) return report(*e);
  if (o.baseline == "gyro") settings.mode = EstimatorMode::gyro_only;
  if (o.baseline == "magnetometer") settings.mode = EstimatorMode::magnetometer_only;

  io::AtomicFile file;
  if (auto e = file.open(o.output)) return report(*e);
  FileSink sink(file, o.log);
  EstimateSummary summary;
  if (auto e = estimate_log(o.log, settings, sink, summary)) {
    file.discard();
    return report(*e);
  }
  sink.flush();
  if (auto e = file.commit()) return report(*e);
  if (o.verbose) print_summary(summary);
  return kOk;
}

}  // namespace

void add_estimate(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<EstimateOptions>();
  CLI::App* cmd = app.add_subcommand("estimate", "Estimate the roll from a sensor log");
  cmd->add_option("LOG", opts->log, "Sensor log (CSV, CONTRACT.md section 2)")->required();
  cmd->add_option("-o,--output", opts->output, "Estimate to write (CSV)")->required();
  cmd->add_option("--config", opts->config, "Estimator configuration (TOML)");
  cmd->add_option("--baseline", opts->baseline,
                  "Write a single-source baseline instead of the filter: 'gyro' (raw integration) "
                  "or 'magnetometer' (magnetometer roll alone)")
      ->check(CLI::IsMember({"gyro", "magnetometer"}));
  cmd->add_flag("-v,--verbose", opts->verbose, "Print the tuning and counts to stderr");
  cmd->callback([opts, &exit_code] { exit_code = run(*opts); });
}

}  // namespace spinroll::cli
