#include "files.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include "common.hpp"
#include "spinroll/io/error.hpp"
#include "spinroll/io/temporary_files.hpp"
#include "spinroll/report/figure.hpp"

namespace spinroll::cli {
namespace {

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  return set;
}

/// The copy of standard input, when one was made.
std::string& stdin_copy() {
  static std::string* path = new std::string;
  return *path;
}

struct FileId {
  dev_t dev{0};
  ino_t ino{0};
  bool regular{false};
};

bool identify(const std::string& path, bool output, FileId& id) {
  struct stat st {};
  const int r =
      path == "-" ? ::fstat(output ? STDOUT_FILENO : STDIN_FILENO, &st) : ::stat(path.c_str(), &st);
  if (r != 0) return false;
  id.dev = st.st_dev;
  id.ino = st.st_ino;
  id.regular = S_ISREG(st.st_mode);
  return true;
}

}  // namespace

void handle_signals() {
  ::signal(SIGPIPE, SIG_IGN);
  const sigset_t set = stop_signals();
  if (::pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) return;
  std::thread([set] {
    int sig = 0;
    while (::sigwait(&set, &sig) != 0) {
    }
    io::remove_temporaries();
    // End as the signal would have ended the process: its default action, unblocked.
    ::signal(sig, SIG_DFL);
    sigset_t one;
    sigemptyset(&one);
    sigaddset(&one, sig);
    ::pthread_sigmask(SIG_UNBLOCK, &one, nullptr);
    ::raise(sig);
    ::_exit(128 + sig);
  }).detach();
}

int check_files(const std::vector<std::string>& inputs, const std::vector<std::string>& outputs) {
  std::size_t from_stdin = 0;
  for (const std::string& in : inputs) from_stdin += in == "-" ? 1 : 0;
  if (from_stdin > 1) {
    print_error("standard input ('-') can be given as one input only: it is read once");
    return kUsage;
  }
  std::size_t to_stdout = 0;
  for (const std::string& out : outputs) to_stdout += out == "-" ? 1 : 0;
  if (to_stdout > 1) {
    print_error("standard output ('-') can be given as one output only");
    return kUsage;
  }
  for (const std::string& out : outputs) {
    if (out.empty()) continue;
    FileId o;
    // An output that does not exist yet is no input; only a regular file can be replaced
    // (a terminal is both standard input and output).
    if (!identify(out, true, o) || !o.regular) continue;
    for (const std::string& in : inputs) {
      if (in.empty()) continue;
      FileId i;
      if (!identify(in, false, i)) continue;
      if (i.dev == o.dev && i.ino == o.ino) {
        const std::string what = out == "-" ? "standard output" : "the output " + out;
        print_error(what + " is the input " + (in == "-" ? std::string("standard input") : in) +
                    ": it would be replaced before it is read; write to another file");
        return kUsage;
      }
    }
  }
  return kOk;
}

int copy_stdin(std::vector<std::string*> inputs) {
  for (std::string* in : inputs) {
    if (in == nullptr || *in != "-") continue;
    std::error_code ec;
    std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
    if (ec) dir = "/tmp";
    std::string templ = (dir / "spinroll-stdin.XXXXXX").string();
    std::vector<char> name(templ.begin(), templ.end());
    name.push_back('\0');
    const int fd = io::create_temporary_file(name);
    if (fd < 0) {
      print_error(std::string("cannot copy standard input to ") + dir.string() + ": " +
                  std::strerror(errno));
      return kFailure;
    }
    const std::string path = name.data();
    static const bool at_exit = std::atexit([] { io::remove_temporaries(); }) == 0;
    (void)at_exit;
    std::vector<char> buf(std::size_t{1} << 16);
    for (;;) {
      const ssize_t n = ::read(STDIN_FILENO, buf.data(), buf.size());
      if (n < 0 && errno == EINTR) continue;
      int err = n < 0 ? errno : 0;
      if (n > 0) {
        const char* p = buf.data();
        std::size_t left = static_cast<std::size_t>(n);
        while (left > 0) {
          const ssize_t w = ::write(fd, p, left);
          if (w < 0 && errno == EINTR) continue;
          if (w <= 0) {
            err = w < 0 ? errno : ENOSPC;
            break;
          }
          p += w;
          left -= static_cast<std::size_t>(w);
        }
        if (left == 0) continue;
      }
      if (err != 0) {
        ::close(fd);
        print_error(std::string("cannot copy standard input to ") + path + ": " +
                    std::strerror(err));
        return kFailure;
      }
      break;  // end of input
    }
    if (::close(fd) != 0) {
      print_error(std::string("cannot copy standard input to ") + path + ": " +
                  std::strerror(errno));
      return kFailure;
    }
    stdin_copy() = path;
    *in = path;
  }
  return kOk;
}

std::string display_name(const std::string& path) {
  const std::string& copy = stdin_copy();
  if (!copy.empty() && path == copy) return kStdinName;
  return path;
}

}  // namespace spinroll::cli

namespace spinroll::cli {

std::string unknown_columns_message(const std::string& file,
                                    const std::vector<std::string>& unknown) {
  constexpr std::size_t kShown = 10;
  std::string list;
  for (std::size_t i = 0; i < unknown.size() && i < kShown; ++i) {
    const std::string& u = unknown[i];
    const bool plain =
        u.size() <= 32 && u.find_first_of(",'\\") == std::string::npos &&
        std::all_of(u.begin(), u.end(), [](char c) {
          return static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f;
        });
    list += (i == 0 ? "" : ", ") + (plain ? u : io::quote_cell(u));
  }
  if (unknown.size() > kShown) list += " and " + std::to_string(unknown.size() - kShown) + " more";
  return display_name(file) + ": ignoring unknown column" + (unknown.size() > 1 ? "s: " : ": ") +
         list;
}

void warn_unknown(const std::string& file, const std::vector<std::string>& unknown) {
  if (unknown.empty()) return;
  print_warning(unknown_columns_message(file, unknown));
}

int check_figure_files(const std::vector<std::string>& inputs, const std::string& output) {
  if (const int status = check_files(inputs, {output}); status != kOk) return status;
  if (report::figure_format(output)) return kOk;
  print_error(report::unknown_format_message(output));
  return kUsage;
}

CLI::Validator zoom_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return report::parse_zoom(text) ? std::string()
                                        : "expected T0:T1, two times in seconds with T0 < T1";
      },
      "T0:T1");
}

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

CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(begin, &end);
        if (end == begin || *end != '\0') return "'" + text + "' is not a number";
        if (!std::isfinite(v) || errno == ERANGE)
          return "'" + text + "' is not a finite number within the range of double";
        return std::string();
      },
      "FINITE");
}

namespace {

CLI::Validator bounded_below(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        const double v = std::strtod(begin, &end);
        if (end == begin || *end != '\0' || std::isnan(v)) return "'" + text + "' is not a number";
        if (zero_allowed ? v < 0.0 : !(v > 0.0))
          return "'" + text + (zero_allowed ? "' is below 0" : "' is not above 0");
        return std::string();
      },
      zero_allowed ? "NONNEGATIVE" : "POSITIVE");
}

}  // namespace

CLI::Validator non_negative() {
  return bounded_below(true);
}
CLI::Validator positive() {
  return bounded_below(false);
}

CLI::Validator unsigned_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
          return "'" + text + "' is not an unsigned integer (digits only, no sign)";
        const std::string_view max = "18446744073709551615";
        const std::size_t first = std::min(text.find_first_not_of('0'), text.size());
        const std::string_view digits = std::string_view(text).substr(first);
        if (digits.size() > max.size() || (digits.size() == max.size() && digits > max))
          return "'" + text + "' is out of range: at most 18446744073709551615";
        return std::string();
      },
      "UINT64");
}

}  // namespace spinroll::cli
