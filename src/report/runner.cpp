// See runner.hpp.
#include "spinroll/report/runner.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "spinroll/eval/allan.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/consistency_data.hpp"
#include "spinroll/io/staged_output.hpp"
#include "spinroll/io/temporary_files.hpp"
#include "spinroll/report/figure.hpp"
#include "spinroll/report/figures.hpp"
#include "spinroll/report/gnuplot.hpp"

namespace spinroll::report {
namespace {

namespace fs = std::filesystem;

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
  FigureMaker(const TempDir& staging, std::vector<ReportFigure>& figures,
              const std::function<void(const std::string&)>& warn)
      : staging_(staging), figures_(figures), warn_(warn) {}

  /// `draw(path)` writes the PNG and returns how that went; gnuplot's messages go to `warn`.
  template <typename Draw>
  Outcome add(const std::string& file, const std::string& caption, const std::string& alt,
              Draw&& draw) {
    const std::string path = staging_.file(file);
    Outcome drawn = draw(path);
    if (!drawn.ok()) return drawn;
    if (warn_)
      for (const std::string& w : drawn.warnings) warn_(w);
    ReportFigure f{file, caption, alt, {}};
    if (auto e = read_binary(path, f.png)) return Outcome::failed(*e);
    figures_.push_back(std::move(f));
    return {};
  }

 private:
  const TempDir& staging_;
  std::vector<ReportFigure>& figures_;
  const std::function<void(const std::string&)>& warn_;
};

std::optional<Outcome> zoom_error(const eval::TimeWindow& zoom, const eval::TimeWindow& run,
                                  const std::string& log) {
  if (auto e = zoom_range_error(zoom, run)) return Outcome::failed(log + ": " + *e, Status::usage);
  return std::nullopt;
}

/// The figures of one log, in the order of the page.
Outcome make_figures(const LogReport& log, const std::string& stem,
                     const eval::PlotOptions& options, const TempDir& staging,
                     const std::function<void(const std::string&)>& warn, LogSection& section) {
  FigureMaker figures(staging, section.figures, warn);
  const SourceScores* filter = log.find(ReportSource::filter);
  const SourceScores* mag = log.find(ReportSource::magnetometer_only);
  const std::string mag_path = mag != nullptr ? mag->estimate_path : std::string();
  const SourceScores* smoothed = log.find(ReportSource::smoothed);
  const std::string smoothed_path = smoothed != nullptr ? smoothed->estimate_path : std::string();
  const std::string& label = log.label;

  const bool reference = log.has_truth || log.has_encoder;
  if (reference) {  // Fig. 7
    eval::ComplexFigure data;
    if (auto e = eval::read_complex_figure(filter->estimate_path, mag_path, smoothed_path,
                                           log.log_path, options, data))
      return Outcome::failed(*e);
    if (auto z = zoom_error(data.zoom, data.run, log.log_path)) return *z;
    std::string references = data.has_truth ? "the truth" : "";
    if (data.has_encoder) references += std::string(data.has_truth ? " and " : "") + "the encoder";
    Outcome status = figures.add(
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
          return draw_complex(
              data, options, "Fig. 7 · " + label + ": magnetometer alone and complex sensor", path);
        });
    if (!status.ok()) return status;
  }
  {  // Fig. 3
    eval::EstimateFigure data;
    if (auto e = eval::read_estimate_figure(filter->estimate_path, log.log_path, mag_path, options,
                                            data))
      return Outcome::failed(*e);
    if (auto z = zoom_error(data.zoom, data.run, log.log_path)) return *z;
    Outcome status = figures.add(
        stem + "-estimate.png",
        "Fig. 3: the full filter's roll, its error with the 3-sigma band and its estimates of "
        "the gyro's zero bias and scale-factor error" +
            std::string(data.has_truth ? ", against the truth." : "."),
        "Roll estimate of " + label + " with its error and the gyro error states",
        [&](const std::string& path) {
          return draw_estimate(data, options, "magnetometer alone",
                               "Fig. 3 · " + label + ": full filter", path);
        });
    if (!status.ok()) return status;
  }
  {  // the self-consistency of the full filter
    eval::ConsistencyFigure data;
    if (auto e = eval::read_consistency_figure(filter->estimate_path, log.settings.gate.sigma,
                                               options, data))
      return Outcome::failed(*e);
    Outcome status = figures.add(
        stem + "-consistency.png",
        "Self-consistency of the full filter: each source's innovations with their ±3√S "
        "bounds and their NIS (ν²/S, block means) against the 99 % chi-square bounds of a "
        "consistent filter, the share of the rows each source corrected over time, and the "
        "gyro error estimates with their 3σ bands.",
        "Innovations, NIS, sources and gyro error estimates of " + label,
        [&](const std::string& path) {
          return draw_consistency(data, "Self-consistency · " + label + ": full filter", path);
        });
    if (!status.ok()) return status;
  }
  if (log.has_magnetometer) {  // Fig. 6
    eval::MagnetometerCalibrationResult data;
    if (auto e = eval::magnetometer_calibration(log.log_path, eval::kCalibrationSamples, data))
      return Outcome::failed(*e);
    if (!data.picture.calibration && warn)
      warn(log.log_path + ": no magnetometer calibration: " + to_string(*data.picture.failure) +
           "; the figure shows the raw samples only");
    Outcome status = figures.add(
        stem + "-calibration.png",
        "Fig. 6: the magnetometer calibration picture of the whole log: the raw samples with "
        "the fitted ellipse, and the calibrated samples with the unit circle; verdict " +
            std::string(to_string(data.picture.adequacy.verdict)) + ".",
        "Magnetometer calibration of " + label, [&](const std::string& path) {
          return draw_calibration(data, "Fig. 6 · " + label + ": magnetometer calibration", path);
        });
    if (!status.ok()) return status;
    section.calibration = std::move(data);
  }
  {  // Fig. 2
    eval::PlotOptions signal_options = options;
    if (!options.zoom) signal_options.zoom_start_s = options.settle_s;
    eval::SignalsFigure data;
    if (auto e = eval::read_signals_figure(log.log_path, signal_options, data))
      return Outcome::failed(*e);
    if (auto z = zoom_error(data.zoom, data.run, log.log_path)) return *z;
    Outcome status = figures.add(
        stem + "-signals.png",
        "Fig. 2: the log's angular rate over the run and its sensors over a few revolutions.",
        "Sensor signals of " + label, [&](const std::string& path) {
          return draw_signals(data, signal_options, "Fig. 2 · " + label + ": sensor signals", path);
        });
    if (!status.ok()) return status;
  }
  {  // the gyro's Allan deviation, from the log's steady part
    if (auto e = eval::log_gyro_allan(log.log_path, {}, section.allan)) return Outcome::failed(*e);
    if (!section.allan) {
      if (warn)
        warn(log.log_path + ": no steady part of the gyro long enough for an Allan deviation");
      return {};
    }
    const eval::GyroAllan& data = *section.allan;
    Outcome status =
        figures.add(stem + "-allan.png",
                    "The gyro's overlapping Allan deviation from " + eval::part_text(data) +
                        ", with the angle random walk's −½ slope (read at τ = 1 s) and the bias "
                        "instability at the minimum.",
                    "Allan deviation of the gyro of " + label, [&](const std::string& path) {
                      return draw_allan(data, "Gyro Allan deviation · " + label, path);
                    });
    if (!status.ok()) return status;
  }
  return {};
}

/// Moves the finished report into place: the staging directory becomes DIR when there
/// is none yet; else its files replace their namesakes in DIR (io::StagedOutput: all of
/// them checked first), report.html last.
std::optional<std::string> commit(TempDir& staging, const fs::path& out,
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
}  // namespace

Outcome write_report(const ReportRequest& request, ReportResult& result) {
  // The output directory: there already (a directory) or to be made.
  fs::path out = fs::path(request.output).lexically_normal();
  if (out.has_relative_path() && out.filename().empty()) out = out.parent_path();  // "dir/"
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    return Outcome::failed("report: " + out.string() + " exists and is not a directory");
  fs::path parent = out.parent_path();
  if (parent.empty()) parent = ".";
  MadeDirectories made;
  made.create(parent, ec);
  if (ec)
    return Outcome::failed("report: cannot create the directory " + parent.string() + ": " +
                           ec.message());
  TempDir staging;
  // The staging directory's name fits in a file name whatever the output's length. Beside
  // DIR when there is none yet (it becomes DIR); inside an existing DIR, so that its files
  // move on DIR's own file system whatever the parent's (DIR a mount point, or a link to
  // another disk).
  std::string staging_stem = out.filename().string();
  if (staging_stem.size() > 240) staging_stem.resize(240);
  const bool out_exists = fs::is_directory(out, ec);
  if (auto e =
          staging.create("." + staging_stem + ".tmp.", out_exists ? out.string() : parent.string()))
    return Outcome::failed(*e);

  eval::PlotOptions plot_options;
  plot_options.settle_s = request.options.settle_s;
  plot_options.encoder_counts_per_rev = request.settings.geometry.encoder_counts_per_rev;
  plot_options.zoom = request.zoom;

  const std::string work = staging.file("work");
  std::vector<LogReport>& logs = result.logs;
  std::vector<LogSection>& sections = result.sections;
  logs.assign(request.logs.size(), LogReport{});
  sections.assign(request.logs.size(), LogSection{});
  std::set<std::string> stems;
  for (std::size_t i = 0; i < request.logs.size(); ++i) {
    const ReportInput& input = request.logs[i];
    const std::string log_work = work + "/" + std::to_string(i + 1);
    fs::create_directories(log_work, ec);
    if (ec) return Outcome::failed("report: cannot create " + log_work + ": " + ec.message());
    LogReport& log = logs[i];
    if (request.log_started) request.log_started(i);
    if (auto e = build_log_report(input.path, request.settings, request.options, log_work, log))
      return Outcome::failed(*e);
    if (request.log_scored) request.log_scored(i, log);
    log.label = input.label;
    sections[i].log = &log;
    if (Outcome drawn = make_figures(log, unique_stem(input.stem, stems), plot_options, staging,
                                     request.warn, sections[i]);
        !drawn.ok())
      return drawn;
    fs::remove_all(log_work, ec);  // the estimates are not part of the report
  }
  fs::remove_all(work, ec);

  ReportPage page;
  page.title = !request.title.empty() ? request.title
               : logs.size() == 1     ? "spinroll report: " + logs.front().label
                                      : "spinroll report: " + std::to_string(logs.size()) + " logs";
  page.command = request.command;
  page.version = request.version;
  page.settle_s = request.options.settle_s;
  page.logs = sections;
  std::vector<std::string> files;
  for (const auto& s : sections)
    for (const auto& f : s.figures) files.push_back(f.file);
  files.push_back("report.html");
  if (auto e = write_file(staging.file("report.html"), report_html(page)))
    return Outcome::failed(*e);
  if (auto e = commit(staging, out, files)) return Outcome::failed(*e);
  made.keep();
  result.page = (out / "report.html").string();
  return {};
}

}  // namespace spinroll::report
