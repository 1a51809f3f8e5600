// spinroll report LOG.csv [LOG2.csv ...] -o DIR [--config FILTER.toml] [--settle S]
//                 [--label NAME ...] [--title T] [--zoom T0:T1] [--smooth]
// Runs the magnetometer alone, the gyro alone and the full filter (and with --smooth the
// filter smoothed over the whole log) over each log, scores them against the truth and the
// encoder edges, draws the figures (Fig. 7, Fig. 3, Fig. 6, Fig. 2) and writes one
// self-contained page DIR/report.html with the figures embedded, plus the figures as PNG
// files beside it, all or nothing: the report library's runner (report/runner.hpp). This
// file reads the arguments, shows the progress and prints the warnings, errors and the
// page's path (or its metrics as JSON).
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common.hpp"
#include "files.hpp"
#include "json.hpp"
#include "spinroll/config/estimator_config.hpp"
#include "spinroll/report/figure.hpp"
#include "spinroll/report/report.hpp"
#include "spinroll/report/runner.hpp"

namespace spinroll::cli {
namespace {

namespace fs = std::filesystem;

struct ReportCommandOptions {
  std::vector<std::string> logs;
  std::vector<std::string> labels;
  std::string output;
  std::string config;
  std::string title;
  std::string zoom;
  double settle_s{10.0};
  bool smooth{false};
  bool json{false};
};

/// An argument as a POSIX shell reads it back: quoted when it holds anything but
/// letters, digits and a few safe characters.
std::string shell_word(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789_-+=./:,@%") == std::string::npos)
    return s;
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string command_line(const ReportCommandOptions& o) {
  std::string s = "spinroll report";
  for (const auto& l : o.logs) s += " " + shell_word(l);
  s += " -o " + shell_word(o.output);
  if (!o.config.empty()) s += " --config " + shell_word(o.config);
  if (o.settle_s != 10.0) s += " --settle " + report::g(o.settle_s);
  for (const auto& l : o.labels) s += " --label " + shell_word(l);
  if (!o.title.empty()) s += " --title " + shell_word(o.title);
  if (!o.zoom.empty()) s += " --zoom " + shell_word(o.zoom);
  if (o.smooth) s += " --smooth";
  return s;
}

int run_report(const ReportCommandOptions& o, const ReportCommandOptions& as_given);

/// The page's metrics and summary as one JSON object (docs/formats.md section 5.6).
std::string report_json(const std::string& page, const ReportCommandOptions& o,
                        const ReportCommandOptions& as_given,
                        const std::vector<report::LogSection>& sections) {
  JsonObject j;
  j.string("report", page).number("settle_s", o.settle_s);
  std::vector<JsonObject> logs;
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const report::LogReport& log = *sections[i].log;
    JsonObject l;
    l.string("log", as_given.logs[i] == "-" ? kStdinName : as_given.logs[i]);
    l.string("label", log.label);
    l.boolean("has_truth", log.has_truth).boolean("has_encoder", log.has_encoder);
    l.boolean("has_magnetometer", log.has_magnetometer);
    std::vector<JsonObject> sources;
    for (const report::SourceScores& s : log.sources) {
      JsonObject src;
      src.string("source", report::file_stem(s.source));
      if (s.truth) {
        JsonObject e;
        add_evaluation(e, *s.truth);
        src.object("truth", e);
      }
      if (s.encoder) {
        JsonObject e;
        add_evaluation(e, *s.encoder);
        src.object("encoder", e);
      }
      sources.push_back(src);
    }
    l.objects("sources", sources);
    l.number("final_gyro_bias", log.summary.final_errors.bias_rad_s);
    l.number("final_gyro_scale_error", log.summary.final_errors.scale_error);
    l.number("final_roll_sigma", log.summary.final_roll_sigma_rad);
    if (sections[i].calibration) {
      JsonObject c;
      add_calibration(c, sections[i].calibration->picture);
      l.object("mag_calibration", c);
    }
    if (const auto& a = sections[i].allan) {
      JsonObject al;
      al.number("begin_s", a->begin_s).number("end_s", a->end_s);
      al.boolean("whole_log", a->whole_log).count("samples", a->samples);
      al.number("rate_hz", a->rate_hz);
      al.number("arw_rad_sqrt_s", a->noise.arw_rad_sqrt_s);
      al.number("bias_instability_rad_s", a->noise.bias_instability_rad_s);
      al.number("min_tau_s", a->noise.min_tau_s).boolean("min_at_end", a->noise.min_at_end);
      l.object("allan", al);
    } else {
      l.null("allan");
    }
    logs.push_back(l);
  }
  j.objects("logs", logs);
  return j.str();
}

int run(const ReportCommandOptions& o) {
  if (!o.labels.empty() && o.labels.size() != o.logs.size()) {
    print_error("report: " + std::to_string(o.labels.size()) + " labels for " +
                std::to_string(o.logs.size()) + " logs");
    return kUsage;
  }
  if (o.output == "-") {
    print_error("report: the output is a directory; '-' (standard output) cannot hold it");
    return kUsage;
  }
  std::vector<std::string> inputs = o.logs;
  inputs.push_back(o.config);
  if (const int status = check_files(inputs, {}); status != kOk) return status;
  ReportCommandOptions args = o;
  std::vector<std::string*> reread;
  for (auto& l : args.logs) reread.push_back(&l);
  reread.push_back(&args.config);
  if (const int status = copy_stdin(reread); status != kOk) return status;
  return run_report(args, o);
}

int run_report(const ReportCommandOptions& o, const ReportCommandOptions& as_given) {
  report::ReportRequest request;
  if (!o.config.empty())
    if (auto e = config::load_estimator_config(o.config, request.settings)) return report(*e);
  if (const int status = check_smoothing(o.smooth, request.settings, o.config); status != kOk)
    return status;
  request.output = o.output;
  for (std::size_t i = 0; i < o.logs.size(); ++i) {
    report::ReportInput input;
    input.path = o.logs[i];
    input.label = o.labels.empty() ? report::basename(as_given.logs[i]) : o.labels[i];
    input.stem = o.labels.empty() ? fs::path(as_given.logs[i]).stem().string() : input.label;
    request.logs.push_back(std::move(input));
  }
  request.options.settle_s = o.settle_s;
  request.options.smooth = o.smooth;
  if (!o.zoom.empty()) request.zoom = report::parse_zoom(o.zoom);
  request.title = o.title;
  request.command = command_line(as_given);
  request.version = SPINROLL_VERSION;
  request.warn = [](const std::string& w) { print_warning(w); };
  request.log_scored = [&o](std::size_t i, const report::LogReport& log) {
    warn_unknown(display_name(o.logs[i]), log.unknown_columns);
  };
  // On a terminal, a report that takes over a second shows how far it is.
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto last_shown = start;
  bool shown = false;
  std::size_t current_log = 0;
  request.log_started = [&current_log](std::size_t i) { current_log = i; };
  if (show_progress())
    request.options.progress = [&](const char* estimator, double fraction) {
      const auto now = Clock::now();
      if (now - start < std::chrono::seconds(1) ||
          now - last_shown < std::chrono::milliseconds(250))
        return;
      last_shown = now;
      shown = true;
      std::fprintf(stderr, "\rspinroll: report: log %zu of %zu, %s %3.0f %%, %.1f s    ",
                   current_log + 1, o.logs.size(), estimator,
                   fraction >= 0.0 ? 100.0 * fraction : 0.0,
                   std::chrono::duration<double>(now - start).count());
      std::fflush(stderr);
    };

  report::ReportResult written;
  const report::Outcome outcome = report::write_report(request, written);
  if (shown) std::fputc('\n', stderr);  // the end of the progress line
  if (!outcome.ok()) return print_outcome(outcome);
  if (o.json)
    std::printf("%s\n", report_json(written.page, o, as_given, written.sections).c_str());
  else
    std::printf("%s\n", written.page.c_str());
  return kOk;
}

}  // namespace

void add_report(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ReportCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Estimate and evaluate one or more logs and write a self-contained HTML report with "
      "the figures (needs gnuplot)");
  cmd->add_option("LOG", o->logs,
                  "Sensor logs (CSV, docs/formats.md section 2); scored against roll_true or the "
                  "encoder when they have them")
      ->required();
  cmd->add_option("-o,--output", o->output,
                  "Report directory: DIR/report.html and the figures (PNG) beside it")
      ->required();
  cmd->add_option("--config", o->config, "Estimator configuration (TOML) for every log");
  cmd->add_option("--settle", o->settle_s, "Seconds from each log's first time stamp not scored")
      ->check(finite_number())
      ->check(non_negative())
      ->capture_default_str();
  cmd->add_option("--label", o->labels, "Name of each log in the report (in order)");
  cmd->add_option("--title", o->title, "Page title (default: from the log names)");
  cmd->add_flag("--smooth", o->smooth,
                "Also smooth the full filter over each whole log (offline) and show it beside "
                "the forward one (metrics and Fig. 7)");
  cmd->add_option("--zoom", o->zoom,
                  "Zoom window T0:T1 in seconds for every log's figures (default: 3 "
                  "revolutions at the median rate, from the settling time)")
      ->check(zoom_validator());
  cmd->add_flag("--json", o->json,
                "Print the report's metrics and summary as one JSON object on stdout instead "
                "of the page's path (docs/formats.md section 5.6)");
  cmd->callback([o, &exit_code] { exit_code = run(*o); });
}

}  // namespace spinroll::cli
