// spinroll plot signals LOG.csv -o FIG.png [--title T] [--zoom T0:T1]
// spinroll plot estimate EST.csv --truth LOG.csv -o FIG.png [--baseline EST2.csv] [--title T]
//                        [--settle S] [--zoom T0:T1]
// spinroll plot calibration LOG.csv -o FIG.png [--title T] [--max-points N]
// The seed paper's figures, drawn by gnuplot: Fig. 2 (a log's signals), Fig. 3 (an
// estimate against the truth) and Fig. 6 (the magnetometer calibration picture). The eval
// library reads, decimates and calibrates; this file writes the curves with a gnuplot
// script to a temporary directory, runs gnuplot, and moves the PNG into place only when
// gnuplot has finished it.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/plot_data.hpp"
#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/number_format.hpp"

extern char** environ;

namespace spinroll::cli {
namespace {

using eval::Series;
using eval::TimeWindow;

// Colours by role, the same in every figure.
constexpr const char* kTruth = "#202020";
constexpr const char* kEstimate = "#1f77b4";      // also the first (y) component
constexpr const char* kSecond = "#d62728";        // the second (z) component
constexpr const char* kThird = "#2ca02c";         // the axial component, the encoder
constexpr const char* kMagnetometer = "#ff7f0e";  // magnetometer roll, the baseline
constexpr const char* kMarker = "#fbe3b5";        // the zoom window in whole-run panels

constexpr int kWidth_px = 1200;

// ---------------------------------------------------------------------------------------
// Options

struct SignalsOptions {
  std::string log;
  std::string output;
  std::string title;
  std::string zoom;
};

struct EstimatePlotOptions {
  std::string estimate;
  std::string truth;
  std::string baseline;
  std::string output;
  std::string title;
  std::string zoom;
  double settle_s{10.0};
};

/// "T0:T1" in seconds, T0 < T1.
std::optional<TimeWindow> parse_zoom(std::string_view text) {
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return std::nullopt;
  bool bad_begin = false, bad_end = false;
  const auto begin = io::parse_number(text.substr(0, colon), bad_begin);
  const auto end = io::parse_number(text.substr(colon + 1), bad_end);
  if (!begin || !end || !(*begin < *end)) return std::nullopt;
  return TimeWindow{*begin, *end};
}

CLI::Validator zoom_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return parse_zoom(text) ? std::string()
                                : "expected T0:T1, two times in seconds with T0 < T1";
      },
      "T0:T1");
}

/// A whole number of at least 1.
CLI::Validator count_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        unsigned long long n = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, n);
        return ec == std::errc() && ptr == end && n >= 1 ? std::string()
                                                         : "expected a whole number, at least 1";
      },
      "N >= 1");
}

// ---------------------------------------------------------------------------------------
// A figure: panels of curves, turned into a gnuplot script

struct Curve {
  std::string file;    ///< data file in the temporary directory
  std::string using_;  ///< gnuplot `using` columns
  std::string style;   ///< `with ...` and line attributes
  std::string title;   ///< legend entry
};

/// A y axis: the range [lo, hi] in whole tic steps. The script adds room above it for the
/// key, so that the key never hides a curve.
struct Axis {
  double lo{0};
  double hi{1};
  double step{1};
};

/// [lo, hi] padded by 3 % (so that no curve runs along the frame) and widened to whole
/// tic steps: the smallest step of 1, 2 or 5 times a power of ten, and not below
/// `min_step`, that covers the range in at most `max_tics` steps.
Axis nice_axis(double lo, double hi, double min_step = 0.0, int max_tics = 6) {
  const double pad = hi > lo ? 0.03 * (hi - lo) : lo != 0 ? 0.01 * std::fabs(lo) : 1.0;
  lo -= pad;
  hi += pad;
  double magnitude = std::pow(10.0, std::floor(std::log10((hi - lo) / max_tics)));
  for (;; magnitude *= 10.0) {
    for (const double m : {1.0, 2.0, 5.0}) {
      const double step = m * magnitude;
      if (step < min_step) continue;
      const double first = std::floor(lo / step + 1e-9);
      const double last = std::ceil(hi / step - 1e-9);
      if (last - first <= max_tics) return {first * step, last * step, step};
    }
  }
}

/// The smallest and largest value of some curves, from a time on.
struct Extent {
  double lo{HUGE_VAL};
  double hi{-HUGE_VAL};

  void add(const Series& s, double from_t_s = -HUGE_VAL, bool symmetric = false) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.t_s[i] < from_t_s) continue;
      lo = std::min(lo, symmetric ? -std::fabs(s.value[i]) : s.value[i]);
      hi = std::max(hi, symmetric ? std::fabs(s.value[i]) : s.value[i]);
    }
  }
  [[nodiscard]] bool empty() const noexcept { return !(hi >= lo); }
  [[nodiscard]] std::optional<Axis> axis(double min_step = 0.0) const {
    if (empty()) return std::nullopt;
    return nice_axis(lo, hi, min_step);
  }
};

struct Panel {
  std::string title;
  std::string ylabel;
  TimeWindow x;
  std::optional<Axis> y;           ///< nothing: gnuplot's autoscale
  std::vector<std::string> setup;  ///< more commands (markers) for this panel only
  std::vector<Curve> curves;
};

Panel panel(std::string title, std::string ylabel, const TimeWindow& x) {
  Panel p;
  p.title = std::move(title);
  p.ylabel = std::move(ylabel);
  p.x = x;
  return p;
}

struct Figure {
  std::string title;
  std::vector<Panel> panels;
};

std::string number(double v) {
  std::string s;
  io::append_shortest(s, v);
  return s;
}

/// `v` with at most `digits` significant digits (%g), for labels.
std::string g(double v, int digits = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// A gnuplot single-quoted string: no escapes inside except '' for a quote; control
/// characters (a line break would end the command) become spaces.
std::string gp_string(std::string_view s) {
  std::string q = "'";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '\'')
      q += "''";
    else if (u < 0x20 || u == 0x7f)
      q += ' ';
    else
      q += ch;
  }
  return q + "'";
}

std::string line_style(const char* colour, double width_px, const char* extra = "") {
  return std::string("with lines lc rgb '") + colour + "' lw " + g(width_px) + extra;
}

// Layout in pixels.
constexpr int kTop_px = 62;      // figure title
constexpr int kBottom_px = 55;   // last x axis
constexpr int kSpacing_px = 80;  // x axis, its label and the next panel's title
constexpr int kKeyRow_px = 24;   // one row of the key
constexpr double kLeft = 0.1;    // room for tic labels like -0.04996 and the y label
constexpr double kPlotWidth = 0.975 - kLeft;

int figure_height_px(std::size_t panels) {
  return std::clamp(200 + 200 * static_cast<int>(panels), 800, 1400);
}

/// Rows the horizontal key takes. gnuplot gives every column the width of the widest
/// entry; about 8.5 px a character at 11 pt, plus the line sample and gaps.
int key_rows(const Panel& p) {
  double widest_px = 0;
  for (const Curve& c : p.curves) {
    std::size_t chars = 0;
    for (const char ch : c.title)
      if ((static_cast<unsigned char>(ch) & 0xc0) != 0x80) ++chars;  // UTF-8 lead bytes
    widest_px = std::max(widest_px, 8.5 * static_cast<double>(chars) + 70.0);
  }
  const double available_px = kPlotWidth * kWidth_px - 20.0;
  const auto columns = std::max<std::size_t>(1, static_cast<std::size_t>(available_px / widest_px));
  return static_cast<int>((p.curves.size() + columns - 1) / columns);
}

/// The start of every script: the PNG terminal of `width` x `height` pixels, the data
/// file function d(name) and the common look.
std::string script_preamble(int width_px, int height_px) {
  std::string s;
  const auto line = [&s](const std::string& text) {
    s += text;
    s += '\n';
  };
  line("# spinroll plot: written for gnuplot 5");
  line("set encoding utf8");
  const std::string size = std::to_string(width_px) + "," + std::to_string(height_px);
  line("if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {");
  line("  set terminal pngcairo size " + size + " font 'DejaVu Sans,12' noenhanced linewidth 1");
  line("} else {");
  line("  set terminal png size " + size + " truecolor font 'DejaVu Sans,11' noenhanced");
  line("}");
  line("d(name) = ARG1.'/'.name");
  line("set style line 100 lc rgb '#d9d9d9' lw 1 dt solid");
  line("set grid xtics ytics ls 100");
  line("set border lc rgb '#404040'");
  line("set tics textcolor rgb '#202020'");
  return s;
}

/// The script; ARG1 is the data directory (passed on gnuplot's command line, so that no
/// path needs quoting), the PNG goes to standard output.
std::string gnuplot_script(const Figure& figure) {
  const int n = static_cast<int>(figure.panels.size());
  const int height = figure_height_px(figure.panels.size());
  const double px = 1.0 / height;  // one pixel, as a fraction of the screen height
  const double plot_px =
      static_cast<double>(height - kTop_px - kBottom_px - kSpacing_px * (n - 1)) / n;
  std::string s = script_preamble(kWidth_px, height);
  const auto line = [&s](const std::string& text) {
    s += text;
    s += '\n';
  };
  line(
      "set key top center horizontal opaque box lc rgb '#c0c0c0' samplen 2.5 width 1 "
      "font ',11'");
  line("set format x '%g'");
  line("set format y '%g'");
  line("set xlabel 'time (s)' offset 0,0.4");
  line("set style fill transparent solid 0.22 noborder");
  line("set multiplot layout " + std::to_string(n) + ",1 margins " + number(kLeft) + "," +
       number(kLeft + kPlotWidth) + "," + number(kBottom_px * px) + "," + number(1 - kTop_px * px) +
       " spacing 0," + number(kSpacing_px * px) + " title " + gp_string(figure.title) +
       " font 'DejaVu Sans:Bold,15'");
  for (const Panel& p : figure.panels) {
    line("set title " + gp_string(p.title) + " font ',12' offset 0,-0.3");
    line("set ylabel " + gp_string(p.ylabel));
    line("set xrange [" + number(p.x.begin_s) + ":" + number(p.x.end_s) + "]");
    if (p.y) {
      // Room above the data for the key: its rows as a fraction of the plot's height.
      const double key = std::min(0.5, (kKeyRow_px * key_rows(p) + 10) / plot_px);
      const double top = p.y->hi + (p.y->hi - p.y->lo) * key / (1.0 - key);
      line("set yrange [" + number(p.y->lo) + ":" + number(top) + "]");
      // Tics at whole steps, computed here so that zero is exactly zero.
      const auto first = static_cast<long long>(std::llround(p.y->lo / p.y->step));
      const auto last = static_cast<long long>(std::llround(p.y->hi / p.y->step));
      std::string tics;
      for (long long k = first; k <= last; ++k)
        tics += (tics.empty() ? "" : ", ") + number(static_cast<double>(k) * p.y->step);
      line("set ytics (" + tics + ")");
    } else {
      line("set autoscale y");
      line("set ytics autofreq");
    }
    for (const std::string& c : p.setup) line(c);
    std::string plot = "plot ";
    for (std::size_t i = 0; i < p.curves.size(); ++i) {
      const Curve& c = p.curves[i];
      if (i > 0) plot += ", \\\n     ";
      plot += "d(" + gp_string(c.file) + ") using " + c.using_ + " " + c.style + " title " +
              gp_string(c.title);
    }
    line(plot);
    line("unset object");
    line("unset arrow");
    line("unset label");
  }
  line("unset multiplot");
  return s;
}

// ---------------------------------------------------------------------------------------
// Files: the temporary data directory and the output

/// A directory from mkdtemp, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() = default;
  ~TempDir() {
    if (path_.empty()) return;
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  /// An error message, or nothing.
  std::optional<std::string> create() {
    std::error_code ec;
    std::filesystem::path base = std::filesystem::temp_directory_path(ec);
    if (ec) base = "/tmp";
    std::string templ = (base / "spinroll-plot.XXXXXX").string();
    std::vector<char> name(templ.begin(), templ.end());
    name.push_back('\0');
    if (::mkdtemp(name.data()) == nullptr)
      return "cannot create a temporary directory in " + base.string() + ": " +
             std::strerror(errno);
    path_ = name.data();
    return std::nullopt;
  }
  [[nodiscard]] std::string file(const std::string& name) const { return path_ + "/" + name; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

/// Writes `text` to `path`; an error message, or nothing.
std::optional<std::string> write_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return "cannot write " + path + ": " + std::strerror(errno);
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int err = errno;
  if (std::fclose(f) != 0 || !written)
    return "cannot write " + path + ": " + std::strerror(written ? errno : err);
  return std::nullopt;
}

/// Collects the curves' data files of a figure.
class DataFiles {
 public:
  explicit DataFiles(const TempDir& dir) : dir_(dir) {}

  /// Writes `series` as "t value" lines; consecutive values more than `break_jump` apart
  /// (a wrapped angle going round) get a blank line between them, so the line breaks there.
  /// Returns the file name, or nothing for an empty series.
  std::optional<std::string> add(const std::string& stem, const Series& series,
                                 double break_jump = HUGE_VAL) {
    if (series.empty()) return std::nullopt;
    const std::string name = std::to_string(files_++) + "_" + stem + ".dat";
    std::string text;
    text.reserve(series.size() * 32);
    for (std::size_t i = 0; i < series.size(); ++i) {
      if (i > 0 && std::fabs(series.value[i] - series.value[i - 1]) > break_jump) text += '\n';
      io::append_shortest(text, series.t_s[i]);
      text += ' ';
      io::append_shortest(text, series.value[i]);
      text += '\n';
    }
    if (auto e = write_file(dir_.file(name), text)) {
      if (!error_) error_ = *e;
      return std::nullopt;
    }
    return name;
  }
  /// Writes points as "x y" lines; a non-finite point becomes a blank line (a break in
  /// the line through them). Returns the file name, or nothing for no points.
  std::optional<std::string> add_xy(const std::string& stem,
                                    const std::vector<std::array<double, 2>>& points) {
    if (points.empty()) return std::nullopt;
    const std::string name = std::to_string(files_++) + "_" + stem + ".dat";
    std::string text;
    text.reserve(points.size() * 32);
    for (const auto& p : points) {
      if (!std::isfinite(p[0]) || !std::isfinite(p[1])) {
        text += '\n';
        continue;
      }
      io::append_shortest(text, p[0]);
      text += ' ';
      io::append_shortest(text, p[1]);
      text += '\n';
    }
    if (auto e = write_file(dir_.file(name), text)) {
      if (!error_) error_ = *e;
      return std::nullopt;
    }
    return name;
  }
  /// The first write error, if any.
  [[nodiscard]] const std::optional<std::string>& error() const noexcept { return error_; }

 private:
  const TempDir& dir_;
  std::size_t files_{0};
  std::optional<std::string> error_;
};

/// The output's temporary file `<out>.tmp.XXXXXX.png`, removed unless committed.
class TempOutput {
 public:
  TempOutput() = default;
  ~TempOutput() {
    if (fd_ >= 0) ::close(fd_);
    if (!temp_.empty()) ::unlink(temp_.c_str());
  }
  TempOutput(const TempOutput&) = delete;
  TempOutput& operator=(const TempOutput&) = delete;

  std::optional<std::string> open(const std::string& path) {
    path_ = path;
    std::string templ = path + ".tmp.XXXXXX.png";
    std::vector<char> name(templ.begin(), templ.end());
    name.push_back('\0');
    fd_ = ::mkostemps(name.data(), 4, O_CLOEXEC);
    if (fd_ < 0) return "cannot create the output file " + path + ": " + std::strerror(errno);
    temp_ = name.data();
    // mkstemp creates 0600; give the file the permissions a plain creation would get.
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::fchmod(fd_, 0666 & ~mask);
    return std::nullopt;
  }
  [[nodiscard]] int fd() const noexcept { return fd_; }

  /// Checks that the file holds a PNG image and renames it into place.
  std::optional<std::string> commit() {
    unsigned char magic[8] = {};
    const ssize_t n = ::pread(fd_, magic, sizeof magic, 0);
    static constexpr unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (n != static_cast<ssize_t>(sizeof magic) || std::memcmp(magic, kPng, sizeof kPng) != 0)
      return "gnuplot finished but wrote no PNG image";
    const int closed = ::close(fd_);
    fd_ = -1;
    if (closed != 0) return "cannot write the output file " + path_ + ": " + std::strerror(errno);
    if (std::rename(temp_.c_str(), path_.c_str()) != 0)
      return "cannot move the output file into place as " + path_ + ": " + std::strerror(errno);
    temp_.clear();
    return std::nullopt;
  }

 private:
  std::string path_;
  std::string temp_;
  int fd_{-1};
};

std::string read_text(const std::string& path) {
  std::string text;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return text;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0 && text.size() < 65536) text.append(buf, n);
  std::fclose(f);
  return text;
}

/// Non-empty lines of gnuplot's messages, each through `print`.
template <typename Print>
void print_lines(const std::string& text, Print&& print) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::string l = text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
    if (l.find_first_not_of(" \t\r") != std::string::npos) print(l);
    if (nl == std::string::npos) break;
    pos = nl + 1;
  }
}

/// Runs gnuplot on a script and writes the PNG to `output`, all or nothing.
int render_script(const std::string& script_text, const TempDir& dir, const std::string& output) {
  const std::string script = dir.file("figure.gp");
  if (auto e = write_file(script, script_text)) {
    print_error(*e);
    return kFailure;
  }
  TempOutput out;
  if (auto e = out.open(output)) {
    print_error(*e);
    return kFailure;
  }
  const std::string messages_path = dir.file("gnuplot.stderr");
  const int messages_fd =
      ::open(messages_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (messages_fd < 0) {
    print_error("cannot write " + messages_path + ": " + std::strerror(errno));
    return kFailure;
  }

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out.fd(), 1);
  posix_spawn_file_actions_adddup2(&actions, messages_fd, 2);
  // gnuplot -d (no user start-up file) -c SCRIPT ARG1
  std::vector<std::string> args = {"gnuplot", "-d", "-c", script, dir.path()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = ::posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(messages_fd);
  if (spawned != 0) {
    if (spawned == ENOENT)
      print_error(
          "gnuplot not found: spinroll plot needs gnuplot on the PATH (Debian and "
          "Ubuntu: apt-get install gnuplot-nox); no figure written");
    else
      print_error(std::string("cannot run gnuplot: ") + std::strerror(spawned) +
                  "; no figure written");
    return kFailure;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      print_error(std::string("cannot wait for gnuplot: ") + std::strerror(errno));
      return kFailure;
    }
  }
  const std::string messages = read_text(messages_path);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    print_error(WIFEXITED(status)
                    ? "gnuplot failed (exit status " + std::to_string(WEXITSTATUS(status)) +
                          "); no figure written. Its messages:"
                    : "gnuplot was killed by signal " + std::to_string(WTERMSIG(status)) +
                          "; no figure written. Its messages:");
    print_lines(messages, [](const std::string& l) { print_error("gnuplot: " + l); });
    return kFailure;
  }
  if (auto e = out.commit()) {
    print_error(*e);
    print_lines(messages, [](const std::string& l) { print_error("gnuplot: " + l); });
    return kFailure;
  }
  print_lines(messages, [](const std::string& l) { print_warning("gnuplot: " + l); });
  return kOk;
}

/// Runs gnuplot on the figure's script and writes the PNG to `output`, all or nothing.
int render(const Figure& figure, const TempDir& dir, const std::string& output) {
  return render_script(gnuplot_script(figure), dir, output);
}

void warn_unknown(const std::string& file, const std::vector<std::string>& unknown) {
  if (unknown.empty()) return;
  std::string list;
  for (const auto& u : unknown) list += (list.empty() ? "" : ", ") + u;
  print_warning(file + ": ignoring unknown column" + (unknown.size() > 1 ? "s: " : ": ") + list);
}

std::string basename(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

/// "1.000–1.125 s" for titles: enough decimals to tell the ends of the window apart.
std::string window_text(const TimeWindow& w) {
  const double length = w.length_s();
  const int decimals =
      length > 0 ? std::clamp(2 - static_cast<int>(std::floor(std::log10(length))), 0, 9) : 3;
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.*f–%.*f s", decimals, w.begin_s, decimals, w.end_s);
  return buf;
}

std::optional<std::string> zoom_range_error(const TimeWindow& zoom, const TimeWindow& run) {
  if (zoom.overlaps(run)) return std::nullopt;
  return "--zoom " + window_text(zoom) + " lies outside the log's time span " + window_text(run);
}

/// A shaded band marking the zoom window in a whole-run panel, at least a few pixels wide.
std::vector<std::string> zoom_marker(const TimeWindow& zoom, const TimeWindow& run) {
  const double min_width = 0.004 * run.length_s();
  const double mid = 0.5 * (zoom.begin_s + zoom.end_s);
  const double half = 0.5 * std::max(zoom.length_s(), min_width);
  return {"set object 1 rect from " + number(mid - half) + ", graph 0 to " + number(mid + half) +
              ", graph 1 behind fc rgb '" + kMarker + "' fs solid 1.0 noborder",
          "set label 1 'zoom' at " + number(mid + half) +
              ", graph 0.07 offset 0.4,0 textcolor rgb '#a06000' font ',10'"};
}

/// A dashed vertical line at the settling time, when it lies inside the run.
std::vector<std::string> settle_marker(double t_s, double settle_s, const TimeWindow& run) {
  if (!(t_s > run.begin_s && t_s < run.end_s)) return {};
  return {"set arrow 1 from " + number(t_s) + ", graph 0 to " + number(t_s) +
              ", graph 1 nohead dt 2 lw 1.2 lc rgb '#606060' front",
          "set label 1 " + gp_string("settle " + g(settle_s) + " s") + " at " + number(t_s) +
              ", graph 0.07 offset 0.4,0 textcolor rgb '#404040' font ',10' front"};
}

// ---------------------------------------------------------------------------------------
// Fig. 2: signals

int run_signals(const SignalsOptions& o) {
  eval::PlotOptions options;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::SignalsFigure data;
  if (auto e = eval::read_signals_figure(o.log, options, data)) return report(*e);
  warn_unknown(o.log, data.unknown_columns);
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }

  TempDir dir;
  if (auto e = dir.create()) {
    print_error(*e);
    return kFailure;
  }
  DataFiles files(dir);
  Figure fig;
  fig.title = o.title.empty() ? "Sensor log " + basename(o.log) + " (" + std::to_string(data.rows) +
                                    " rows, " + window_text(data.run) + ")"
                              : o.title;
  std::string zoom_title = "zoom on " + window_text(data.zoom);
  if (!options.zoom && data.median_rate_rad_s && *data.median_rate_rad_s > 0)
    zoom_title += " (" + g(options.zoom_revolutions) + " revolutions at the median rate of " +
                  g(*data.median_rate_rad_s, 4) + " rad/s)";

  struct Component {
    const Series* series;
    const char* name;
    const char* colour;
  };
  // A panel of zoomed curves, when the log has any of them.
  bool zoom_explained = false;
  const auto zoom_panel = [&](const std::string& what, const std::string& ylabel,
                              std::initializer_list<Component> components, bool steps = false) {
    // The first zoom panel says how the window was chosen; the others give the window only.
    Panel p =
        panel(what + ", " + (zoom_explained ? "zoom on " + window_text(data.zoom) : zoom_title),
              ylabel, data.zoom);
    Extent y;
    for (const Component& c : components) {
      const auto f = files.add(c.name, *c.series);
      if (!f) continue;
      y.add(*c.series);
      const std::string style = steps ? "with steps" : "with linespoints pt 7 ps 0.45";
      p.curves.push_back({*f, "1:2", style + " lc rgb '" + c.colour + "' lw 1.5", c.name});
    }
    p.y = y.axis(steps ? 1.0 : 0.0);
    if (p.curves.empty()) return;
    fig.panels.push_back(std::move(p));
    zoom_explained = true;
  };

  {
    Panel p = panel("Angular rate, whole run", "angular rate (rad/s)", data.run);
    Extent y;
    if (auto f = files.add("gyro_x", data.gyro_x_rad_s)) {
      p.curves.push_back({*f, "1:2", line_style(kEstimate, 1.2), "gyro_x (measured)"});
      y.add(data.gyro_x_rad_s);
    }
    if (auto f = files.add("rate_true", data.rate_true_rad_s)) {
      p.curves.push_back({*f, "1:2", line_style(kTruth, 1.6), "rate_true"});
      y.add(data.rate_true_rad_s);
    }
    p.y = y.axis();
    p.setup = zoom_marker(data.zoom, data.run);
    if (!p.curves.empty()) fig.panels.push_back(std::move(p));
  }
  zoom_panel("Magnetometer", "magnetic field (log units)",
             {{&data.mag_y, "mag_y", kEstimate},
              {&data.mag_z, "mag_z", kSecond},
              {&data.mag_x, "mag_x", kThird}});
  zoom_panel("Accelerometer", "specific force (m/s²)",
             {{&data.acc_y_m_s2, "acc_y", kEstimate}, {&data.acc_z_m_s2, "acc_z", kSecond}});
  zoom_panel("Light sensors", "light sensor output (arb. units)",
             {{&data.light_1, "light_1", kEstimate}, {&data.light_2, "light_2", kSecond}});
  zoom_panel("Encoder", "encoder (counts)", {{&data.encoder_counts, "encoder", kThird}}, true);
  if (files.error()) {
    print_error(*files.error());
    return kFailure;
  }
  if (fig.panels.empty()) {
    print_error(o.log + ": nothing to plot in the zoom window " + window_text(data.zoom));
    return kInvalidData;
  }
  return render(fig, dir, o.output);
}

// ---------------------------------------------------------------------------------------
// Fig. 3: estimate against the truth

std::string error_title(const std::string& what, const eval::ErrorSummary& e, double settle_s) {
  if (e.samples == 0) return what;
  return what + ": rms " + g(e.rms_deg, 3) + "°, max " + g(e.max_abs_deg, 3) + "° after " +
         g(settle_s) + " s";
}

int run_estimate(const EstimatePlotOptions& o) {
  eval::PlotOptions options;
  options.settle_s = o.settle_s;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::EstimateFigure data;
  if (auto e = eval::read_estimate_figure(o.estimate, o.truth, o.baseline, options, data))
    return report(*e);
  warn_unknown(o.truth, data.unknown_columns);
  if (!o.baseline.empty() && !data.has_baseline)
    print_warning("--baseline " + o.baseline +
                  " not drawn: the log has no roll_true to score it against");
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }

  TempDir dir;
  if (auto e = dir.create()) {
    print_error(*e);
    return kFailure;
  }
  DataFiles files(dir);
  Figure fig;
  fig.title = o.title.empty() ? "Roll estimate " + basename(o.estimate) +
                                    (data.has_truth ? " against the truth in " : " with the log ") +
                                    basename(o.truth)
                              : o.title;
  // Whole-run y axes are fitted to the data after the settling time (when there are any),
  // so that the start-up transient does not flatten the converged part.
  const double settled = data.settle_time_s;
  const bool fit_after_settle = settled > data.run.begin_s && settled < data.run.end_s;
  const std::string fitted =
      fit_after_settle ? " (y axis fitted to t ≥ " + g(settled) + " s)" : std::string();
  const std::vector<std::string> settle = settle_marker(settled, o.settle_s, data.run);

  {  // (1) roll over the zoom window
    Panel p =
        panel("Roll, zoom on " + window_text(data.zoom) +
                  (data.roll_mag_deg.empty() ? "" : "; magnetometer roll = atan2(-mag_z, mag_y)"),
              "roll (deg)", data.zoom);
    p.y = Axis{-180, 180, 90};
    if (auto f = files.add("roll_true", data.roll_true_deg, 180.0))
      p.curves.push_back({*f, "1:2", line_style(kTruth, 4.0), "truth (roll_true)"});
    if (auto f = files.add("roll", data.roll_deg, 180.0))
      p.curves.push_back({*f, "1:2", line_style(kEstimate, 1.6), "estimate (roll)"});
    if (auto f = files.add("roll_mag", data.roll_mag_deg, 180.0))
      p.curves.push_back({*f, "1:2",
                          std::string("with points pt 7 ps 0.5 lc rgb '") + kMagnetometer + "'",
                          "magnetometer"});
    fig.panels.push_back(std::move(p));
  }
  const auto error_axis = [&](double settled_extent_deg, std::initializer_list<const Series*> all) {
    if (settled_extent_deg > 0)
      return std::optional<Axis>(nice_axis(-settled_extent_deg, settled_extent_deg));
    Extent y;  // nothing scored after the settling time: fit everything
    for (const Series* s : all) y.add(*s, -HUGE_VAL, true);
    return y.axis();
  };
  const auto error_file = files.add("roll_error", data.roll_error_deg);
  if (data.has_truth && data.has_baseline) {  // (2a) the estimate's error against the baseline's
    Panel p = panel("Roll error (estimate − truth, wrapped) against the baseline, whole run",
                    "roll error (deg)", data.run);
    p.y = error_axis(std::max(data.error.max_abs_deg, data.baseline_error.max_abs_deg),
                     {&data.roll_error_deg, &data.baseline_roll_error_deg});
    p.setup = settle;
    if (auto f = files.add("baseline_error", data.baseline_roll_error_deg))
      p.curves.push_back(
          {*f, "1:2", line_style(kMagnetometer, 1.0),
           error_title("baseline " + basename(o.baseline), data.baseline_error, o.settle_s)});
    if (const auto& f = error_file)
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.2), error_title("estimate", data.error, o.settle_s)});
    fig.panels.push_back(std::move(p));
  }
  if (data.has_truth) {  // (2) the estimate's error and its 3-sigma band
    Panel p = panel("Roll error (estimate − truth, wrapped) and its 3σ band, whole run" + fitted,
                    "roll error (deg)", data.run);
    p.y = error_axis(std::max(data.error.max_abs_deg, data.roll_3sigma_max_deg),
                     {&data.roll_error_deg, &data.roll_3sigma_deg});
    p.setup = settle;
    if (auto f = files.add("roll_3sigma", data.roll_3sigma_deg))
      p.curves.push_back({*f, "1:(-$2):2",
                          std::string("with filledcurves lc rgb '") + kEstimate + "'",
                          "±3σ (3 roll_sigma)"});
    if (const auto& f = error_file)
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.2), error_title("estimate", data.error, o.settle_s)});
    fig.panels.push_back(std::move(p));
  }
  // (3), (4) the gyro error states against their truth
  const auto state_panel = [&](const std::string& title, const std::string& ylabel,
                               const char* stem, const Series& estimate, const Series& truth,
                               const char* truth_name) {
    if (estimate.empty()) return;
    Panel p = panel(title + fitted, ylabel, data.run);
    p.setup = settle;
    Extent y;
    const double from = fit_after_settle ? settled : -HUGE_VAL;
    y.add(estimate, from);
    y.add(truth, from);
    p.y = y.axis();
    if (auto f = files.add(std::string(stem) + "_true", truth))
      p.curves.push_back({*f, "1:2", line_style(kTruth, 1.6, " dt 2"), truth_name});
    if (auto f = files.add(stem, estimate))
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.4), std::string("estimate (") + stem + ")"});
    fig.panels.push_back(std::move(p));
  };
  state_panel("Gyro zero bias b", "gyro bias (rad/s)", "gyro_bias", data.gyro_bias_rad_s,
              data.gyro_bias_true_rad_s, "truth (gyro_bias_true)");
  state_panel("Gyro scale-factor error k", "scale-factor error (1)", "gyro_scale_error",
              data.gyro_scale_error, data.gyro_scale_error_true, "truth (gyro_scale_error_true)");
  if (files.error()) {
    print_error(*files.error());
    return kFailure;
  }
  return render(fig, dir, o.output);
}

// ---------------------------------------------------------------------------------------
// Fig. 6: the magnetometer calibration picture

struct CalibrationPlotOptions {
  std::string log;
  std::string output;
  std::string title;
  std::size_t max_points{eval::kCalibrationPlotPoints};
};

using Points = std::vector<std::array<double, 2>>;

// Layout in pixels: two square panels side by side.
constexpr int kCalWidth_px = 1400;
constexpr int kCalHeight_px = 840;
constexpr int kCalSquare_px = 560;  // each panel's plot area
constexpr int kCalLeft_px = 100;    // the left panel's tic labels and y label
constexpr int kCalGap_px = 135;     // between the panels: the right panel's tic labels, y label
constexpr int kCalBottom_px = 140;  // x tic labels, x label and two rows of key

/// A square view [cx - half, cx + half] x [cy - half, cy + half].
struct SquareView {
  double cx{0};
  double cy{0};
  double half{1};
};

/// The bounding box of the finite points; empty (lo > hi) without any.
struct Box {
  double lo_y{HUGE_VAL}, hi_y{-HUGE_VAL}, lo_z{HUGE_VAL}, hi_z{-HUGE_VAL};

  void add(const Points& points) {
    for (const auto& p : points) {
      if (!std::isfinite(p[0]) || !std::isfinite(p[1])) continue;
      lo_y = std::min(lo_y, p[0]);
      hi_y = std::max(hi_y, p[0]);
      lo_z = std::min(lo_z, p[1]);
      hi_z = std::max(hi_z, p[1]);
    }
  }
  [[nodiscard]] bool empty() const noexcept { return !(hi_y >= lo_y); }

  /// The square around the box, `margin` of its larger side added on each side.
  [[nodiscard]] SquareView square(double margin) const {
    if (empty()) return {};
    SquareView v;
    v.cx = 0.5 * (lo_y + hi_y);
    v.cy = 0.5 * (lo_z + hi_z);
    v.half = 0.5 * std::max(hi_y - lo_y, hi_z - lo_z) * (1.0 + 2.0 * margin);
    // All points at one place: a view of a per cent of their distance from zero.
    if (!(v.half > 0)) v.half = std::max({0.01 * std::fabs(v.cx), 0.01 * std::fabs(v.cy), 1e-6});
    return v;
  }
};

/// Decimals that resolve a thousandth of `scale` (3 for a unit field, 2 for 20 uT).
int decimals_for(double scale) {
  if (!(scale > 0) || !std::isfinite(scale)) return 3;
  return std::clamp(3 - static_cast<int>(std::floor(std::log10(scale))), 0, 9);
}

/// `v` with `decimals` decimals, no "-0.00".
std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f %%", 100.0 * fraction);
  return buf;
}

/// Lines of text as one gnuplot string expression: 'line 1'."\n".'line 2'.
std::string gp_lines(std::initializer_list<std::string> lines) {
  std::string expr;
  for (const std::string& l : lines) expr += (expr.empty() ? "" : ".\"\\n\".") + gp_string(l);
  return expr;
}

const char* verdict_colour(MagVerdict v) {
  switch (v) {
    case MagVerdict::adequate:
      return "#2ca02c";
    case MagVerdict::degraded:
      return "#d98200";
    case MagVerdict::not_usable:
      break;
  }
  return "#d62728";
}

/// The fitted ellipse {h + W^-1 u : |u| = 1}, closed, or nothing for a singular W.
Points ellipse_points(const EllipseCalibration& cal, int steps = 360) {
  const auto& w = cal.soft_iron;
  const double det = w[0] * w[3] - w[1] * w[2];
  if (!(std::fabs(det) > 0) || !std::isfinite(det)) return {};
  Points points;
  points.reserve(static_cast<std::size_t>(steps) + 1);
  for (int i = 0; i <= steps; ++i) {
    const double a = kTwoPi<double> * i / steps;
    const double u = std::cos(a), v = std::sin(a);
    points.push_back({cal.offset[0] + (w[3] * u - w[1] * v) / det,
                      cal.offset[1] + (-w[2] * u + w[0] * v) / det});
  }
  return points;
}

/// The ellipse's two axes through its centre, as two segments.
Points axis_points(const EllipseCalibration& cal) {
  const double t = cal.tilt_deg * kTwoPi<double> / 360.0;
  const double c = std::cos(t), s = std::sin(t);
  const double hy = cal.offset[0], hz = cal.offset[1];
  const double a = cal.semi_major, b = cal.semi_minor;
  const double gap = std::numeric_limits<double>::quiet_NaN();
  return {{hy - a * c, hz - a * s},
          {hy + a * c, hz + a * s},
          {gap, gap},
          {hy + b * s, hz - b * c},
          {hy - b * s, hz + b * c}};
}

Points unit_circle(int steps = 360) {
  Points points;
  for (int i = 0; i <= steps; ++i) {
    const double a = kTwoPi<double> * i / steps;
    points.push_back({std::cos(a), std::sin(a)});
  }
  return points;
}

/// "set xrange/yrange" of a square view.
std::string view_ranges(const SquareView& v) {
  return "set xrange [" + number(v.cx - v.half) + ":" + number(v.cx + v.half) + "]\n" +
         "set yrange [" + number(v.cy - v.half) + ":" + number(v.cy + v.half) + "]";
}

/// Screen margins of a square plot area from `left_px` across, `kCalBottom_px` up, and
/// its key centred under it.
std::string panel_margins(int left_px) {
  const double w = kCalWidth_px, h = kCalHeight_px;
  return "set lmargin at screen " + number(left_px / w) + "\nset rmargin at screen " +
         number((left_px + kCalSquare_px) / w) + "\nset bmargin at screen " +
         number(kCalBottom_px / h) + "\nset tmargin at screen " +
         number((kCalBottom_px + kCalSquare_px) / h) + "\nset key at screen " +
         number((left_px + 0.5 * kCalSquare_px) / w) + ", screen " +
         number((kCalBottom_px - 62) / h);
}

/// The plot command of a panel; a curve without a title stays out of the key.
std::string plot_command(const std::vector<Curve>& curves) {
  std::string plot = "plot ";
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const Curve& c = curves[i];
    if (i > 0) plot += ", \\\n     ";
    if (c.file.empty()) {  // a key entry only
      plot += "keyentry " + c.style + " title " + gp_string(c.title);
      continue;
    }
    plot += "d(" + gp_string(c.file) + ") using " + c.using_ + " " + c.style +
            (c.title.empty() ? std::string(" notitle") : " title " + gp_string(c.title));
  }
  return plot;
}

/// The key entry of a point cloud: the points are too small to show in the key.
Curve cloud_key(const std::string& title) {
  return {"", "", "with points pt 7 ps 0.9 lc rgb '#1f77b4'", title};
}

int run_calibration(const CalibrationPlotOptions& o) {
  eval::MagnetometerCalibrationResult data;
  if (auto e = eval::magnetometer_calibration(o.log, eval::kCalibrationSamples, o.max_points, data))
    return report(*e);
  const CalibrationPicture& picture = data.picture;
  const MagAdequacy& q = picture.adequacy;
  const std::optional<EllipseCalibration>& cal = picture.calibration;
  if (!cal)
    print_warning(o.log + ": no calibration: " + to_string(*picture.failure) +
                  "; the figure shows the raw samples only");

  TempDir dir;
  if (auto e = dir.create()) {
    print_error(*e);
    return kFailure;
  }
  DataFiles files(dir);
  const std::string raw_title = "Raw samples [mag_y, mag_z] (" +
                                std::to_string(data.raw_points.size()) + " of " +
                                std::to_string(data.samples) + ")";
  // Small, translucent points for a dense cloud; larger, opaque ones for a few samples.
  const std::size_t n_points = std::max<std::size_t>(data.raw_points.size(), 1);
  const bool dense = n_points >= 1000;
  const double point_size =
      std::clamp(0.35 * std::sqrt(2000.0 / static_cast<double>(n_points)), 0.35, 1.0);
  const std::string points_style = "with points pt 7 ps " + g(point_size, 2) + " lc rgb '" +
                                   (dense ? "#701f77b4" : "#1f77b4") + "'";

  std::string s = script_preamble(kCalWidth_px, kCalHeight_px);
  const auto line = [&s](const std::string& text) {
    s += text;
    s += '\n';
  };
  // Each panel's key goes under its x label, clear of the samples: rows of two entries.
  line(
      "set key horizontal maxcols 2 center top Left reverse noopaque nobox samplen 2 width 0 "
      "font ',11'");
  line("set format x '%g'");
  line("set format y '%g'");
  line("set size ratio -1");
  const std::string title =
      o.title.empty() ? "Magnetometer calibration of " + basename(o.log) : o.title;
  line("set multiplot title " + gp_string(title) + " font 'DejaVu Sans:Bold,15'");

  // Left: the raw samples and the fitted ellipse.
  // A tilt means nothing when the axes are (nearly) equal: then no axes are drawn.
  constexpr double kRoundAxisRatio = 1.005;
  const bool round = cal && cal->axis_ratio() < kRoundAxisRatio;
  Points ellipse, axes, centre;
  if (cal) {
    ellipse = ellipse_points(*cal);
    if (!round) axes = axis_points(*cal);
    centre = {cal->offset};
  }
  Box raw_box;
  raw_box.add(data.raw_points);
  Box view_box = raw_box;
  view_box.add(ellipse);
  const SquareView raw_view = view_box.square(0.07);
  line(panel_margins(kCalLeft_px));
  line("set xlabel 'mag_y (log units)' offset 0,0.3");
  line("set ylabel 'mag_z (log units)' offset 0.5,0");
  line(view_ranges(raw_view));
  std::vector<Curve> left;
  if (auto f = files.add_xy("raw", data.raw_points)) {
    left.push_back({*f, "1:2", points_style, ""});
    left.push_back(cloud_key("samples"));
  }
  if (cal) {
    const double field = cal->field_strength();
    const int dec = decimals_for(field);
    line("set title " +
         gp_lines({raw_title + " and the fitted ellipse",
                   "centre h = (" + fixed(cal->offset[0], dec) + ", " + fixed(cal->offset[1], dec) +
                       "), semi-axes " + fixed(cal->semi_major, dec) + " and " +
                       fixed(cal->semi_minor, dec),
                   "axis ratio " + fixed(cal->axis_ratio(), 3) + ", tilt " +
                       fixed(cal->tilt_deg, 1) + (round ? "° (arbitrary: a circle)" : "° from +y") +
                       ", field strength " + fixed(field, dec) + " (log units)"}) +
         " font ',11'");
    if (auto f = files.add_xy("ellipse", ellipse))
      left.push_back({*f, "1:2", line_style(kSecond, 2.5), "fitted ellipse"});
    if (auto f = files.add_xy("axes", axes))
      left.push_back({*f, "1:2", line_style(kSecond, 1.2, " dt 2"), "its axes"});
    if (auto f = files.add_xy("centre", centre))
      left.push_back({*f, "1:2",
                      std::string("with points pt 2 ps 2.2 lw 2.5 lc rgb '") + kTruth + "'",
                      "centre h"});
  } else {
    const int dec = decimals_for(raw_view.half);
    const auto span = [&](double lo, double hi) {
      return fixed(lo, dec) + " to " + fixed(hi, dec);
    };
    line("set title " +
         gp_lines({raw_title, "no ellipse fitted",
                   "spread: mag_y " + span(raw_box.lo_y, raw_box.hi_y) + ", mag_z " +
                       span(raw_box.lo_z, raw_box.hi_z)}) +
         " font ',11'");
    // Where the calibrated picture would be: the statement, in a frame.
    const double w = kCalWidth_px, h = kCalHeight_px;
    const int x0 = kCalLeft_px + kCalSquare_px + kCalGap_px;
    const double mid_x = (x0 + 0.5 * kCalSquare_px) / w;
    const double mid_y = (kCalBottom_px + 0.5 * kCalSquare_px) / h;
    line("set object 1 rect from screen " + number(x0 / w) + "," + number(kCalBottom_px / h) +
         " to screen " + number((x0 + kCalSquare_px) / w) + "," +
         number((kCalBottom_px + kCalSquare_px) / h) +
         " behind fc rgb '#f6f6f6' fs solid 1.0 border lc rgb '#c0c0c0' dt 2");
    const std::string colour = verdict_colour(q.verdict);
    line("set label 1 'not usable:' at screen " + number(mid_x) + "," + number(mid_y + 40 / h) +
         " center font 'DejaVu Sans:Bold,16' textcolor rgb '" + colour + "' front");
    line("set label 2 " + gp_string(to_string(*picture.failure)) + " at screen " + number(mid_x) +
         "," + number(mid_y + 8 / h) + " center font ',13' textcolor rgb '" + colour + "' front");
    const std::string why =
        *picture.failure == FitFailure::too_few_samples
            ? "The fit needs at least " + g(EllipseFitter::kMinSamples) + " samples, the log has " +
                  std::to_string(data.samples) + ","
            : "No ellipse fits the " + std::to_string(picture.samples) + " samples,";
    line("set label 3 " + gp_lines({why, "so there is no calibration and no calibrated picture."}) +
         " at screen " + number(mid_x) + "," + number(mid_y - 36 / h) +
         " center font ',12' textcolor rgb '#404040' front");
  }
  line(plot_command(left));
  line("unset object");
  line("unset label");

  // Right: the calibrated samples and the unit circle.
  if (cal) {
    Points calibrated;
    calibrated.reserve(data.raw_points.size());
    double extent = 1.0;
    for (const auto& p : data.raw_points) {
      const auto m = cal->apply(p[0], p[1]);
      calibrated.push_back(m);
      if (std::isfinite(m[0]) && std::isfinite(m[1]))
        extent = std::max({extent, std::fabs(m[0]), std::fabs(m[1])});
    }
    const SquareView unit_view{0.0, 0.0, std::max(1.3, 1.08 * extent)};
    const double excess = std::sqrt(
        std::max(0.0, q.radius_rms * q.radius_rms - q.noise_radius_rms * q.noise_radius_rms));
    std::string roughness = "radius RMS " + g(q.radius_rms, 3);
    if (q.radius_rms > 0)
      roughness += ": noise " + g(q.noise_radius_rms, 3) + " (" +
                   percent(q.noise_radius_rms / q.radius_rms) + "), excess " + g(excess, 3);
    roughness += "; coverage " + percent(q.coverage);
    std::string verdict = std::string("verdict: ") + to_string(q.verdict) + " (" + q.reason +
                          "), score " + fixed(q.score, 2);
    if (q.strength_ratio) verdict += ", strength ratio " + fixed(*q.strength_ratio, 3);
    line(panel_margins(kCalLeft_px + kCalSquare_px + kCalGap_px));
    line("set title " +
         gp_lines({"Calibrated samples W (m − h) and the unit circle", verdict, roughness}) +
         " font ',11'");
    line("set xlabel 'calibrated y (field = 1)' offset 0,0.3");
    line("set ylabel 'calibrated z (field = 1)' offset 0.5,0");
    line(view_ranges(unit_view));
    line("set label 1 " + gp_string(to_string(q.verdict)) +
         " at graph 0.97, graph 0.955 right font 'DejaVu Sans:Bold,14' textcolor rgb '" +
         verdict_colour(q.verdict) + "' front");
    std::vector<Curve> right;
    if (auto f = files.add_xy("calibrated", calibrated)) {
      right.push_back({*f, "1:2", points_style, ""});
      right.push_back(cloud_key("calibrated samples"));
    }
    if (auto f = files.add_xy("unit_circle", unit_circle()))
      right.push_back({*f, "1:2", line_style(kTruth, 2.0), "unit circle"});
    line(plot_command(right));
    line("unset label");
  }
  line("unset multiplot");
  if (files.error()) {
    print_error(*files.error());
    return kFailure;
  }
  return render_script(s, dir, o.output);
}

}  // namespace

void add_plot(CLI::App& app, int& exit_code) {
  CLI::App* plot =
      app.add_subcommand("plot", "Draw the seed paper's figures as PNG images (needs gnuplot)");
  plot->require_subcommand(1);

  auto s = std::make_shared<SignalsOptions>();
  CLI::App* signals = plot->add_subcommand(
      "signals", "Fig. 2: a log's angular rate over the run and its sensors over a zoom window");
  signals->add_option("LOG", s->log, "Sensor log (CSV, CONTRACT.md section 2)")->required();
  signals->add_option("-o,--output", s->output, "Figure to write (PNG)")->required();
  signals->add_option("--title", s->title, "Figure title (default: from the file name)");
  signals
      ->add_option("--zoom", s->zoom,
                   "Zoom window T0:T1 in seconds (default: 3 revolutions at the median "
                   "rate, from 1 s after the start)")
      ->check(zoom_validator());
  signals->callback([s, &exit_code] { exit_code = run_signals(*s); });

  auto e = std::make_shared<EstimatePlotOptions>();
  CLI::App* estimate = plot->add_subcommand(
      "estimate", "Fig. 3: roll, roll error with its 3-sigma band, gyro bias and scale factor");
  estimate->add_option("ESTIMATE", e->estimate, "Estimate (CSV) written by spinroll estimate")
      ->required();
  estimate->add_option("--truth", e->truth, "The sensor log the estimate was made from")
      ->required();
  estimate->add_option("-o,--output", e->output, "Figure to write (PNG)")->required();
  estimate->add_option("--baseline", e->baseline,
                       "A second estimate whose roll error is drawn for comparison, e.g. "
                       "spinroll estimate --baseline magnetometer");
  estimate->add_option("--title", e->title, "Figure title (default: from the file names)");
  estimate
      ->add_option("--settle", e->settle_s,
                   "Seconds from the log's first time stamp until the filter counts as "
                   "settled: the error is summarised, the y axes fitted and the zoom "
                   "window starts from then on")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  estimate
      ->add_option("--zoom", e->zoom,
                   "Zoom window T0:T1 in seconds for the roll panel (default: 3 "
                   "revolutions at the median rate, from the settling time)")
      ->check(zoom_validator());
  estimate->callback([e, &exit_code] { exit_code = run_estimate(*e); });

  auto c = std::make_shared<CalibrationPlotOptions>();
  CLI::App* calibration = plot->add_subcommand(
      "calibration",
      "Fig. 6: the magnetometer calibration picture, raw samples with the fitted ellipse and "
      "the calibrated samples with the unit circle");
  calibration->add_option("LOG", c->log, "Sensor log (CSV) with mag_y and mag_z")->required();
  calibration->add_option("-o,--output", c->output, "Figure to write (PNG)")->required();
  calibration->add_option("--title", c->title, "Figure title (default: from the file name)");
  calibration
      ->add_option("--max-points", c->max_points,
                   "Samples drawn in each panel, taken evenly over the log (the fit uses "
                   "up to " +
                       std::to_string(eval::kCalibrationSamples) + ")")
      ->check(count_validator())
      ->capture_default_str();
  calibration->callback([c, &exit_code] { exit_code = run_calibration(*c); });
}

}  // namespace spinroll::cli
