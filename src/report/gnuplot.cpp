// See gnuplot.hpp.
#include "spinroll/report/gnuplot.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/io/number_text.hpp"
#include "spinroll/io/temporary_files.hpp"

extern char** environ;

namespace spinroll::report {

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

std::string line_style(const char* colour, double width_px, const char* extra) {
  return std::string("with lines lc rgb '") + colour + "' lw " + g(width_px) + extra;
}

namespace {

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

}  // namespace

/// The start of every script: the terminal of the format ARG2 names, `width` x `height`
/// pixels, the data file function d(name) and the common look.
std::string script_preamble(int width_px, int height_px) {
  std::string s;
  const auto line = [&s](const std::string& text) {
    s += text;
    s += '\n';
  };
  line("# spinroll plot: written for gnuplot 5; ARG1 the data directory, ARG2 png, svg or pdf");
  line("set encoding utf8");
  const std::string size = std::to_string(width_px) + "," + std::to_string(height_px);
  // pngcairo sets a point at 96/72 pixels: the PDF page at 96 pixels an inch and the SVG's
  // text and lines scaled by 96/72 keep the PNG's proportions of text to figure.
  const std::string inches = number(width_px / 96.0) + "in," + number(height_px / 96.0) + "in";
  // Nested blocks: gnuplot 5 takes no "else if" chain across lines.
  line("if (ARG2 eq 'svg') {");
  line("  set terminal svg size " + size +
       " fixed font 'DejaVu Sans,12' fontscale 1.333 noenhanced linewidth 1.333 background "
       "rgb 'white'");
  line("} else {");
  line("  if (ARG2 eq 'pdf') {");
  line("    set terminal pdfcairo size " + inches +
       " font 'DejaVu Sans,12' noenhanced linewidth 1");
  line("  } else {");
  line("    if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {");
  line("      set terminal pngcairo size " + size +
       " font 'DejaVu Sans,12' noenhanced linewidth 1");
  line("    } else {");
  line("      set terminal png size " + size + " truecolor font 'DejaVu Sans,11' noenhanced");
  line("    }");
  line("  }");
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
    line(plot_command(p.curves));
    line("unset object");
    line("unset arrow");
    line("unset label");
  }
  line("unset multiplot");
  return s;
}

// ---------------------------------------------------------------------------------------
// Files: the temporary data directory and the output

TempDir::~TempDir() {
  if (path_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
  io::release_temporary(path_);
}

void TempDir::release() noexcept {
  io::release_temporary(path_);
  path_.clear();
}

std::optional<std::string> TempDir::create(const std::string& prefix, const std::string& parent) {
  std::filesystem::path base = parent;
  if (base.empty()) {
    std::error_code ec;
    base = std::filesystem::temp_directory_path(ec);
    if (ec) base = "/tmp";
  }
  std::string templ = (base / (prefix + "XXXXXX")).string();
  std::vector<char> name(templ.begin(), templ.end());
  name.push_back('\0');
  if (!io::create_temporary_directory(name))
    return "cannot create a temporary directory in " + base.string() + ": " + std::strerror(errno);
  path_ = name.data();
  return std::nullopt;
}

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

std::optional<std::string> DataFiles::add(const std::string& stem, const Series& series,
                                          double break_jump) {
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

std::optional<std::string> DataFiles::add_xy(const std::string& stem,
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

namespace {

/// Whether `head`, a file's first bytes, starts as a file of the format does: PNG's
/// signature, SVG's XML declaration or <svg element, PDF's header.
bool starts_as(FigureFormat format, std::string_view head) {
  switch (format) {
    case FigureFormat::svg: {
      const std::size_t at = head.find_first_not_of(" \t\r\n");
      if (at == std::string_view::npos) return false;
      head.remove_prefix(at);
      return head.substr(0, 5) == "<?xml" || head.substr(0, 4) == "<svg";
    }
    case FigureFormat::pdf:
      return head.substr(0, 5) == "%PDF-";
    case FigureFormat::png:
      break;
  }
  return head.substr(0, 8) == std::string_view("\x89PNG\r\n\x1a\n", 8);
}

/// The figure's output, all or nothing (io::AtomicFile): gnuplot writes the figure to the
/// output's temporary file, or, for an output written in place (standard output, a FIFO,
/// a device), to a file in the figure's temporary directory that is copied out once it
/// holds an image of the format.
class TempOutput {
 public:
  TempOutput() = default;
  ~TempOutput() {
    if (staging_fd_ >= 0) ::close(staging_fd_);
  }
  TempOutput(const TempOutput&) = delete;
  TempOutput& operator=(const TempOutput&) = delete;

  std::optional<std::string> open(const std::string& path, FigureFormat format,
                                  const TempDir& dir) {
    format_ = format;
    if (auto e = out_.open(path)) return e->to_string();
    if (!out_.in_place()) return std::nullopt;
    const std::string staging = dir.file(std::string("figure.") + to_string(format));
    staging_fd_ = ::open(staging.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (staging_fd_ < 0) return "cannot write " + staging + ": " + std::strerror(errno);
    return std::nullopt;
  }
  [[nodiscard]] int fd() const noexcept { return staging_fd_ >= 0 ? staging_fd_ : out_.fd(); }

  /// Checks that the file holds an image of the format and moves (or copies) it into place.
  std::optional<std::string> commit() {
    char head[64] = {};
    const ssize_t n = ::pread(fd(), head, sizeof head, 0);
    if (n <= 0 || !starts_as(format_, std::string_view(head, static_cast<std::size_t>(n)))) {
      std::string name = to_string(format_);
      for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      return "gnuplot finished but wrote no " + name + " image";
    }
    if (staging_fd_ >= 0) {
      char buf[65536];
      for (off_t at = 0;;) {
        const ssize_t got = ::pread(staging_fd_, buf, sizeof buf, at);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) return std::string("cannot read the figure back: ") + std::strerror(errno);
        if (got == 0) break;
        out_.write(std::string_view(buf, static_cast<std::size_t>(got)));
        at += got;
      }
    }
    if (auto e = out_.commit()) return e->to_string();
    return std::nullopt;
  }

 private:
  io::AtomicFile out_;
  FigureFormat format_{FigureFormat::png};
  int staging_fd_{-1};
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

/// The non-empty lines of gnuplot's messages, each as "gnuplot: <line>".
void add_lines(const std::string& text, std::vector<std::string>& lines) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::string l = text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
    if (l.find_first_not_of(" \t\r") != std::string::npos) lines.push_back("gnuplot: " + l);
    if (nl == std::string::npos) break;
    pos = nl + 1;
  }
}

}  // namespace

/// Runs gnuplot on a script and writes the figure to `output`, all or nothing.
Outcome render_script(const std::string& script_text, const TempDir& dir,
                      const std::string& output) {
  const std::optional<FigureFormat> format = figure_format(output);
  if (!format) return Outcome::failed(unknown_format_message(output), Status::usage);
  const std::string script = dir.file("figure.gp");
  if (auto e = write_file(script, script_text)) return Outcome::failed(*e);
  TempOutput out;
  if (auto e = out.open(output, *format, dir)) return Outcome::failed(*e);
  const std::string messages_path = dir.file("gnuplot.stderr");
  const int messages_fd =
      ::open(messages_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (messages_fd < 0)
    return Outcome::failed("cannot write " + messages_path + ": " + std::strerror(errno));

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out.fd(), 1);
  posix_spawn_file_actions_adddup2(&actions, messages_fd, 2);
  // gnuplot -d (no user start-up file) -c SCRIPT ARG1 ARG2
  std::vector<std::string> args = {"gnuplot", "-d", "-c", script, dir.path(), to_string(*format)};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // gnuplot gets the signals' defaults back: spinroll blocks some and ignores SIGPIPE.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (const int sig : {SIGPIPE, SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int spawned = ::posix_spawnp(&pid, "gnuplot", &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(messages_fd);
  if (spawned != 0) {
    if (spawned == ENOENT)
      return Outcome::failed(
          "gnuplot not found: spinroll plot needs gnuplot on the PATH (Debian and "
          "Ubuntu: apt-get install gnuplot-nox); no figure written");
    return Outcome::failed(std::string("cannot run gnuplot: ") + std::strerror(spawned) +
                           "; no figure written");
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      return Outcome::failed(std::string("cannot wait for gnuplot: ") + std::strerror(errno));
    }
  }
  const std::string messages = read_text(messages_path);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    Outcome failed = Outcome::failed(
        WIFEXITED(status) ? "gnuplot failed (exit status " + std::to_string(WEXITSTATUS(status)) +
                                "); no figure written. Its messages:"
                          : "gnuplot was killed by signal " + std::to_string(WTERMSIG(status)) +
                                "; no figure written. Its messages:");
    add_lines(messages, failed.errors);
    return failed;
  }
  if (auto e = out.commit()) {
    Outcome failed = Outcome::failed(*e);
    add_lines(messages, failed.errors);
    return failed;
  }
  Outcome done;
  add_lines(messages, done.warnings);
  return done;
}

/// Runs gnuplot on the figure's script and writes the figure to `output`, all or nothing.
Outcome render(const Figure& figure, const TempDir& dir, const std::string& output) {
  return render_script(gnuplot_script(figure), dir, output);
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

/// The colour of a health state's band.
const char* health_colour(Health h) noexcept {
  switch (h) {
    case Health::coasting:
      return kCoasting;
    case Health::inconsistent:
      return kInconsistent;
    case Health::lost:
      return kLost;
    case Health::ok:
      break;
  }
  return "#ffffff";
}

std::vector<std::string> health_marker(const std::vector<eval::HealthSpan>& spans,
                                       const TimeWindow& run) {
  std::vector<std::string> lines;
  const double min_width = 0.002 * run.length_s();
  int object = 10;  // 1 is the zoom marker's
  for (const auto& s : spans) {
    const double mid = 0.5 * (s.begin_s + s.end_s);
    const double half = 0.5 * std::max(s.end_s - s.begin_s, min_width);
    lines.push_back("set object " + std::to_string(object++) + " rect from " + number(mid - half) +
                    ", graph 0 to " + number(mid + half) + ", graph 1 behind fc rgb '" +
                    health_colour(s.state) + "' fs solid 1.0 noborder");
  }
  return lines;
}

std::vector<Curve> health_keys(const std::vector<eval::HealthSpan>& spans) {
  std::vector<Curve> keys;
  for (const Health h : {Health::coasting, Health::inconsistent, Health::lost})
    if (std::any_of(spans.begin(), spans.end(), [&](const auto& s) { return s.state == h; }))
      keys.push_back(
          {"", "",
           std::string("with boxes fs solid 1.0 noborder fc rgb '") + health_colour(h) + "'",
           std::string("health: ") + std::string(to_string(h))});
  return keys;
}

/// A dashed vertical line at the settling time, when it lies inside the run.
std::vector<std::string> settle_marker(double t_s, double settle_s, const TimeWindow& run) {
  if (!(t_s > run.begin_s && t_s < run.end_s)) return {};
  return {"set arrow 1 from " + number(t_s) + ", graph 0 to " + number(t_s) +
              ", graph 1 nohead dt 2 lw 1.2 lc rgb '#606060' front",
          "set label 1 " + gp_string("settle " + g(settle_s) + " s") + " at " + number(t_s) +
              ", graph 0.07 offset 0.4,0 textcolor rgb '#404040' font ',10' front"};
}

/// Lines of text as one gnuplot string expression: 'line 1'."\n".'line 2'.
std::string gp_lines(std::initializer_list<std::string> lines) {
  std::string expr;
  for (const std::string& l : lines) expr += (expr.empty() ? "" : ".\"\\n\".") + gp_string(l);
  return expr;
}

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

}  // namespace spinroll::report
