// spinroll report LOG.csv [LOG2.csv ...] -o DIR [--config FILTER.toml] [--settle S]
//                 [--label NAME ...] [--title T] [--zoom T0:T1] [--smooth]
// Runs the magnetometer alone, the gyro alone and the full filter (and with --smooth the
// filter smoothed over the whole log) over each log, scores
// them against the truth and the encoder edges, draws the figures (Fig. 7, Fig. 3, Fig. 6,
// Fig. 2) and writes one self-contained page DIR/report.html with the figures embedded,
// plus the figures as PNG files beside it. Everything is made in a temporary directory
// beside DIR and moved into place at the end (report.html last), so a failure leaves no
// partial output and an existing report as it was.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include "common.hpp"
#include "files.hpp"
#include "json.hpp"
#include "spinroll/config/estimator_config.hpp"
#include "spinroll/eval/allan.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/consistency_data.hpp"
#include "spinroll/eval/plot_data.hpp"
#include "spinroll/io/staged_output.hpp"
#include "spinroll/io/temporary_files.hpp"
#include "spinroll/report/figure.hpp"
#include "spinroll/report/figures.hpp"
#include "spinroll/report/gnuplot.hpp"
#include "spinroll/report/report.hpp"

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

/// A file-name stem from a log's label: its letters, digits, '.', '_' and '-', made unique.
std::string unique_stem(const std::string& name, std::set<std::string>& taken) {
  std::string stem;
  for (const char c : name) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '-';
    stem += safe ? c : '_';
  }
  if (stem.empty()) stem = "log";
  if (stem[0] == '.') stem[0] = '_';  // not a hidden file
  std::string unique = stem;
  for (int k = 2; !taken.insert(unique).second; ++k) unique = stem + "-" + std::to_string(k);
  return unique;
}

std::optional<std::string> read_binary(const std::string& path, std::string& data) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return "cannot read " + path + ": " + std::strerror(errno);
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) data.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) return "cannot read " + path;
  return std::nullopt;
}

/// Draws one figure into the staging directory and reads it back for the page.
class FigureMaker {
 public:
  FigureMaker(const report::TempDir& staging, std::vector<report::ReportFigure>& figures)
      : staging_(staging), figures_(figures) {}

  /// `draw(path)` writes the PNG and returns an exit status.
  template <typename Draw>
  int add(const std::string& file, const std::string& caption, const std::string& alt,
          Draw&& draw) {
    const std::string path = staging_.file(file);
    if (const int status = draw(path); status != kOk) return status;
    report::ReportFigure f{file, caption, alt, {}};
    if (auto e = read_binary(path, f.png)) {
      print_error(*e);
      return kFailure;
    }
    figures_.push_back(std::move(f));
    return kOk;
  }

 private:
  const report::TempDir& staging_;
  std::vector<report::ReportFigure>& figures_;
};

int zoom_error(const eval::TimeWindow& zoom, const eval::TimeWindow& run, const std::string& log) {
  if (auto e = report::zoom_range_error(zoom, run)) {
    print_error(log + ": " + *e);
    return kUsage;
  }
  return kOk;
}

/// The figures of one log, in the order of the page.
int make_figures(const report::LogReport& log, const std::string& stem,
                 const eval::PlotOptions& options, const report::TempDir& staging,
                 report::LogSection& section) {
  FigureMaker figures(staging, section.figures);
  const report::SourceScores* filter = log.find(report::ReportSource::filter);
  const report::SourceScores* mag = log.find(report::ReportSource::magnetometer_only);
  const std::string mag_path = mag != nullptr ? mag->estimate_path : std::string();
  const report::SourceScores* smoothed = log.find(report::ReportSource::smoothed);
  const std::string smoothed_path = smoothed != nullptr ? smoothed->estimate_path : std::string();
  const std::string& label = log.label;

  const bool reference = log.has_truth || log.has_encoder;
  if (reference) {  // Fig. 7
    eval::ComplexFigure data;
    if (auto e = eval::read_complex_figure(filter->estimate_path, mag_path, smoothed_path,
                                           log.log_path, options, data))
      return report(*e);
    if (const int z = zoom_error(data.zoom, data.run, log.log_path)) return z;
    std::string references = data.has_truth ? "the truth" : "";
    if (data.has_encoder) references += std::string(data.has_truth ? " and " : "") + "the encoder";
    const int status = figures.add(
        stem + "-complex.png",
        "Fig. 7: the roll from the magnetometer alone and from the complex sensor (gyro "
        "corrected by every source, the full filter) against " +
            references +
            (smoothed != nullptr ? ", and the complex sensor smoothed offline over the whole log"
                                 : "") +
            ": over a few revolutions, then each one's error over the whole run with its "
            "constant offset removed.",
        "Roll of " + label + " from the magnetometer alone and the complex sensor against " +
            references,
        [&](const std::string& path) {
          return print_outcome(report::draw_complex(
              data, options, "Fig. 7 · " + label + ": magnetometer alone and complex sensor",
              path));
        });
    if (status != kOk) return status;
  }
  {  // Fig. 3
    eval::EstimateFigure data;
    if (auto e = eval::read_estimate_figure(filter->estimate_path, log.log_path, mag_path, options,
                                            data))
      return report(*e);
    if (const int z = zoom_error(data.zoom, data.run, log.log_path)) return z;
    const int status = figures.add(
        stem + "-estimate.png",
        "Fig. 3: the full filter's roll, its error with the 3-sigma band and its estimates of "
        "the gyro's zero bias and scale-factor error" +
            std::string(data.has_truth ? ", against the truth." : "."),
        "Roll estimate of " + label + " with its error and the gyro error states",
        [&](const std::string& path) {
          return print_outcome(report::draw_estimate(data, options, "magnetometer alone",
                                                     "Fig. 3 · " + label + ": full filter", path));
        });
    if (status != kOk) return status;
  }
  {  // the self-consistency of the full filter
    eval::ConsistencyFigure data;
    if (auto e = eval::read_consistency_figure(filter->estimate_path, log.settings.gate.sigma,
                                               options, data))
      return report(*e);
    const int status = figures.add(
        stem + "-consistency.png",
        "Self-consistency of the full filter: each source's innovations with their ±3√S "
        "bounds and their NIS (ν²/S, block means) against the 99 % chi-square bounds of a "
        "consistent filter, the share of the rows each source corrected over time, and the "
        "gyro error estimates with their 3σ bands.",
        "Innovations, NIS, sources and gyro error estimates of " + label,
        [&](const std::string& path) {
          return print_outcome(report::draw_consistency(
              data, "Self-consistency · " + label + ": full filter", path));
        });
    if (status != kOk) return status;
  }
  if (log.has_magnetometer) {  // Fig. 6
    eval::MagnetometerCalibrationResult data;
    if (auto e = eval::magnetometer_calibration(log.log_path, eval::kCalibrationSamples, data))
      return report(*e);
    if (!data.picture.calibration)
      print_warning(log.log_path + ": no magnetometer calibration: " +
                    to_string(*data.picture.failure) + "; the figure shows the raw samples only");
    const int status = figures.add(
        stem + "-calibration.png",
        "Fig. 6: the magnetometer calibration picture of the whole log: the raw samples with "
        "the fitted ellipse, and the calibrated samples with the unit circle; verdict " +
            std::string(to_string(data.picture.adequacy.verdict)) + ".",
        "Magnetometer calibration of " + label, [&](const std::string& path) {
          return print_outcome(report::draw_calibration(
              data, "Fig. 6 · " + label + ": magnetometer calibration", path));
        });
    if (status != kOk) return status;
    section.calibration = std::move(data);
  }
  {  // Fig. 2
    eval::PlotOptions signal_options = options;
    if (!options.zoom) signal_options.zoom_start_s = options.settle_s;
    eval::SignalsFigure data;
    if (auto e = eval::read_signals_figure(log.log_path, signal_options, data)) return report(*e);
    if (const int z = zoom_error(data.zoom, data.run, log.log_path)) return z;
    const int status = figures.add(
        stem + "-signals.png",
        "Fig. 2: the log's angular rate over the run and its sensors over a few revolutions.",
        "Sensor signals of " + label, [&](const std::string& path) {
          return print_outcome(report::draw_signals(
              data, signal_options, "Fig. 2 · " + label + ": sensor signals", path));
        });
    if (status != kOk) return status;
  }
  {  // the gyro's Allan deviation, from the log's steady part
    if (auto e = eval::log_gyro_allan(log.log_path, {}, section.allan)) return report(*e);
    if (!section.allan) {
      print_warning(log.log_path +
                    ": no steady part of the gyro long enough for an Allan deviation");
      return kOk;
    }
    const eval::GyroAllan& data = *section.allan;
    const int status = figures.add(
        stem + "-allan.png",
        "The gyro's overlapping Allan deviation from " + eval::part_text(data) +
            ", with the angle random walk's −½ slope (read at τ = 1 s) and the bias "
            "instability at the minimum.",
        "Allan deviation of the gyro of " + label, [&](const std::string& path) {
          return print_outcome(report::draw_allan(data, "Gyro Allan deviation · " + label, path));
        });
    if (status != kOk) return status;
  }
  return kOk;
}

/// Moves the finished report into place: the staging directory becomes DIR when there
/// is none yet; else its files replace their namesakes in DIR (io::StagedOutput: all of
/// them checked first), report.html last.
std::optional<std::string> commit(report::TempDir& staging, const fs::path& out,
                                  const std::vector<std::string>& files) {
  std::error_code ec;
  if (!fs::exists(out, ec)) {
    // mkdtemp made it 0700; give it the permissions a plain mkdir would.
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::chmod(staging.path().c_str(), 0777 & ~mask);
    // Renamed and forgotten as one step: a signal finds it either staged or in place.
    if (const int err = io::rename_temporary(staging.path(), out.string()); err != 0)
      return "cannot move the report into place as " + out.string() + ": " + std::strerror(err);
    staging.release();
    return std::nullopt;
  }
  io::StagedOutput staged;
  for (const std::string& f : files) staged.adopt(staging.file(f), (out / f).string());
  if (auto e = staged.commit()) return e->to_string();
  return std::nullopt;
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

/// The directories made for the output, removed again (when empty) unless the report is
/// committed.
class MadeDirectories {
 public:
  MadeDirectories() = default;
  ~MadeDirectories() {
    std::error_code ec;
    for (auto it = made_.rbegin(); it != made_.rend(); ++it) fs::remove(*it, ec);  // only if empty
  }
  MadeDirectories(const MadeDirectories&) = delete;
  MadeDirectories& operator=(const MadeDirectories&) = delete;

  /// Creates `dir` and its missing parents, remembering which were missing.
  void create(const fs::path& dir, std::error_code& ec) {
    std::vector<fs::path> missing;
    for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      missing.push_back(p);
      if (p == p.parent_path()) break;
    }
    fs::create_directories(dir, ec);
    if (ec) return;
    made_.assign(missing.rbegin(), missing.rend());
  }
  void keep() noexcept { made_.clear(); }

 private:
  std::vector<fs::path> made_;  // outermost first
};

int run_report(const ReportCommandOptions& o, const ReportCommandOptions& as_given) {
  EstimatorSettings settings;
  if (!o.config.empty())
    if (auto e = config::load_estimator_config(o.config, settings)) return report(*e);

  // The output directory: there already (a directory) or to be made.
  fs::path out = fs::path(o.output).lexically_normal();
  if (out.has_relative_path() && out.filename().empty()) out = out.parent_path();  // "dir/"
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    print_error("report: " + out.string() + " exists and is not a directory");
    return kFailure;
  }
  fs::path parent = out.parent_path();
  if (parent.empty()) parent = ".";
  MadeDirectories made;
  made.create(parent, ec);
  if (ec) {
    print_error("report: cannot create the directory " + parent.string() + ": " + ec.message());
    return kFailure;
  }
  report::TempDir staging;
  // The staging directory's name fits in a file name whatever the output's length.
  std::string staging_stem = out.filename().string();
  if (staging_stem.size() > 240) staging_stem.resize(240);
  if (auto e = staging.create("." + staging_stem + ".tmp.", parent.string())) {
    print_error(*e);
    return kFailure;
  }

  report::ReportOptions report_options;
  report_options.settle_s = o.settle_s;
  report_options.smooth = o.smooth;
  // On a terminal, a report that takes over a second shows how far it is.
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto last_shown = start;
  bool shown = false;
  std::size_t current_log = 0;
  if (show_progress())
    report_options.progress = [&](const char* estimator, double fraction) {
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
  const auto end_progress = [&] {
    if (shown) std::fputc('\n', stderr);
    shown = false;
  };
  eval::PlotOptions plot_options;
  plot_options.settle_s = o.settle_s;
  plot_options.encoder_counts_per_rev = settings.geometry.encoder_counts_per_rev;
  if (!o.zoom.empty()) plot_options.zoom = report::parse_zoom(o.zoom);

  const std::string work = staging.file("work");
  std::vector<report::LogReport> logs(o.logs.size());
  std::vector<report::LogSection> sections(o.logs.size());
  std::set<std::string> stems;
  for (std::size_t i = 0; i < o.logs.size(); ++i) {
    const std::string log_work = work + "/" + std::to_string(i + 1);
    fs::create_directories(log_work, ec);
    if (ec) {
      print_error("report: cannot create " + log_work + ": " + ec.message());
      return kFailure;
    }
    report::LogReport& log = logs[i];
    current_log = i;
    if (auto e = report::build_log_report(o.logs[i], settings, report_options, log_work, log)) {
      end_progress();
      return report(*e);
    }
    warn_unknown(display_name(o.logs[i]), log.unknown_columns);
    log.label = o.labels.empty() ? report::basename(as_given.logs[i]) : o.labels[i];
    sections[i].log = &log;
    if (const int status = make_figures(
            log,
            unique_stem(o.labels.empty() ? fs::path(as_given.logs[i]).stem().string() : log.label,
                        stems),
            plot_options, staging, sections[i]);
        status != kOk)
      return status;
    fs::remove_all(log_work, ec);  // the estimates are not part of the report
  }
  end_progress();
  fs::remove_all(work, ec);

  report::ReportPage page;
  page.title = !o.title.empty()   ? o.title
               : logs.size() == 1 ? "spinroll report: " + logs.front().label
                                  : "spinroll report: " + std::to_string(logs.size()) + " logs";
  page.command = command_line(as_given);
  page.version = SPINROLL_VERSION;
  page.settle_s = o.settle_s;
  page.logs = sections;
  std::vector<std::string> files;
  for (const auto& s : sections)
    for (const auto& f : s.figures) files.push_back(f.file);
  files.push_back("report.html");
  if (auto e = report::write_file(staging.file("report.html"), report::report_html(page))) {
    print_error(*e);
    return kFailure;
  }
  if (auto e = commit(staging, out, files)) {
    print_error(*e);
    return kFailure;
  }
  made.keep();
  if (o.json)
    std::printf("%s\n", report_json((out / "report.html").string(), o, as_given, sections).c_str());
  else
    std::printf("%s\n", (out / "report.html").string().c_str());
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
      ->check(CLI::NonNegativeNumber)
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
