// Hostile use of the command line (docs/limits.md): outputs that are inputs, links,
// FIFOs and devices, standard input and output, signals, implausible numbers and inputs
// that once hung or filled the memory. The real binary runs on files in a temporary
// directory; a hang fails through run_program's timeout (no timings are asserted).
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "cli_helpers.hpp"

namespace spinroll::test {
namespace {

/// A short scenario (0.2 s of gyro, magnetometer and light).
const char* kSmallScenario = R"([simulation]
duration_s = 0.2
rate_hz = 1000.0
seed = 5
[body]
inertia_kg_m2 = [1.0e-3, 2.0e-3, 2.0e-3]
friction_n_m_s = 1.0e-3
initial_rate_rad_s = 150.0
[light]
enabled = true
)";

/// Writes the small scenario and simulates it: dir/s.toml and dir/log.csv.
std::string small_log(const TempDir& dir) {
  write_file(dir.file("s.toml"), kSmallScenario);
  const RunResult r = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")});
  EXPECT_EQ(r.status, 0) << r;
  return dir.file("log.csv");
}

RunResult shell(const std::string& command, int timeout_s = 60) {
  return run_program({"/bin/sh", "-c", command}, timeout_s);
}

bool has_temporary(const TempDir& dir) {
  for (const auto& name : dir.entries())
    if (name.find(".tmp.") != std::string::npos) return true;
  return false;
}

// ---------------------------------------------------------------------------------------
// Outputs

TEST(HardenOutput, AnOutputThatIsAnInputIsRefusedBeforeAnythingIsRead) {
  TempDir dir;
  const std::string log = small_log(dir);
  const std::string before = read_file(log);
  ASSERT_EQ(::symlink(log.c_str(), dir.file("link.csv").c_str()), 0);
  ASSERT_EQ(::link(log.c_str(), dir.file("hard.csv").c_str()), 0);
  write_file(dir.file("c.toml"), "[gate]\nsigma = 5.0\n");
  const std::vector<std::vector<std::string>> cases = {
      {"estimate", log, "-o", log},
      {"estimate", dir.file("link.csv"), "-o", log},
      {"estimate", log, "-o", dir.file("link.csv")},
      {"estimate", dir.file("hard.csv"), "-o", log},
      {"estimate", log, "--config", dir.file("c.toml"), "-o", dir.file("c.toml")},
      {"calibrate", log, "-o", log},
      {"simulate", dir.file("s.toml"), "-o", dir.file("s.toml")},
      {"import", log, "--map", dir.file("c.toml"), "-o", log},
      {"import", log, "--map", dir.file("c.toml"), "-o", dir.file("c.toml")},
      {"plot", "signals", log, "-o", log},
  };
  for (const auto& args : cases) {
    const RunResult r = run_spinroll(args);
    EXPECT_EQ(r.status, 2) << args[0] << " " << args.back() << "\n" << r;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r;
  }
  EXPECT_EQ(read_file(log), before);
  EXPECT_EQ(read_file(dir.file("c.toml")), "[gate]\nsigma = 5.0\n");
  struct stat st {};
  ASSERT_EQ(::lstat(dir.file("link.csv").c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  // Standard output redirected onto the input (it would read what it writes, for ever).
  const RunResult r = shell(spinroll_binary() + " estimate " + log + " -o - >> " + log);
  EXPECT_EQ(r.status, 2) << r;
  EXPECT_EQ(read_file(log), before);
  EXPECT_FALSE(has_temporary(dir));
}

TEST(HardenOutput, AFileTheUserMayNotWriteIsNotReplaced) {
  // A 0444 file the shell refuses to write was replaced through the rename (which needs
  // only the directory). Run as an unprivileged user (root may write any file, as in the
  // shell): as nobody when the tests run as root.
  TempDir dir;
  const std::string log = small_log(dir);
  ::chmod(dir.path().c_str(), 0777);
  ::chmod(log.c_str(), 0644);
  std::vector<std::string> prefix;
  if (::geteuid() == 0) {
    if (::access("/usr/bin/setpriv", X_OK) != 0) GTEST_SKIP() << "no setpriv to drop root";
    prefix = {"/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"};
  }
  const auto estimate_to = [&](const std::string& out) {
    std::vector<std::string> args = prefix;
    for (const std::string& a : {spinroll_binary(), std::string("estimate"), log, std::string("-o"),
                                 out, std::string("-q")})
      args.push_back(a);
    return run_program(args);
  };
  const std::string ro = dir.file("read-only.csv");
  write_file(ro, "keep\n");
  ::chmod(ro.c_str(), 0444);
  RunResult r = estimate_to(ro);
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_NE(r.err.find("Permission denied"), std::string::npos) << r;
  EXPECT_EQ(read_file(ro), "keep\n");
  EXPECT_FALSE(has_temporary(dir));
  // A file the user may write is replaced as before.
  const std::string rw = dir.file("writable.csv");
  write_file(rw, "old\n");
  ::chmod(rw.c_str(), 0666);
  r = estimate_to(rw);
  EXPECT_EQ(r.status, 0) << r;
  EXPECT_EQ(read_file(rw).rfind("t,roll", 0), 0u);
}

TEST(HardenOutput, ASymbolicLinkIsFollowedAndStays) {
  TempDir dir;
  const std::string log = small_log(dir);
  ASSERT_EQ(::mkdir(dir.file("sub").c_str(), 0755), 0);
  ASSERT_EQ(::symlink("sub/target.csv", dir.file("out.csv").c_str()), 0);  // dangling, relative
  const RunResult r = run_spinroll({"estimate", log, "-o", dir.file("out.csv")});
  ASSERT_EQ(r.status, 0) << r;
  struct stat st {};
  ASSERT_EQ(::lstat(dir.file("out.csv").c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  const std::string first = read_file(dir.file("sub/target.csv"));
  EXPECT_EQ(first.rfind("t,roll,", 0), 0u);
  // Again through the link, now to an existing file: replaced atomically, link kept.
  const RunResult again =
      run_spinroll({"estimate", log, "-o", dir.file("out.csv"), "--baseline", "gyro"});
  ASSERT_EQ(again.status, 0) << again;
  ASSERT_EQ(::lstat(dir.file("out.csv").c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  EXPECT_NE(read_file(dir.file("sub/target.csv")), first);
  EXPECT_FALSE(has_temporary(dir));
}

TEST(HardenOutput, AFifoIsWrittenInPlace) {
  TempDir dir;
  const std::string log = small_log(dir);
  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const RunResult r =
      shell("cat " + fifo + " > " + dir.file("got.csv") + " & " + spinroll_binary() + " estimate " +
            log + " -o " + fifo + "; status=$?; wait; exit $status");
  ASSERT_EQ(r.status, 0) << r;
  const RunResult direct = run_spinroll({"estimate", log, "-o", dir.file("direct.csv")});
  ASSERT_EQ(direct.status, 0) << direct;
  EXPECT_EQ(read_file(dir.file("got.csv")), read_file(dir.file("direct.csv")));
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_FALSE(has_temporary(dir));
}

TEST(HardenOutput, CharacterDevicesAreWrittenInPlaceAndAFullOneIsAFailure) {
  TempDir dir;
  const std::string log = small_log(dir);
  // Device nodes of our own (as root): /dev/null and /dev/full's numbers.
  if (::mknod(dir.file("full").c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0 ||
      ::mknod(dir.file("null").c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0)
    GTEST_SKIP() << "mknod needs root: " << std::strerror(errno);
  const RunResult full = run_spinroll({"estimate", log, "-o", dir.file("full")});
  EXPECT_EQ(full.status, 1) << full;
  EXPECT_NE(full.err.find("no space"), std::string::npos) << full;
  const RunResult null = run_spinroll({"estimate", log, "-o", dir.file("null")});
  EXPECT_EQ(null.status, 0) << null;
  const RunResult sim = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("full")});
  EXPECT_EQ(sim.status, 1) << sim;
  for (const char* name : {"full", "null"}) {
    struct stat st {};
    ASSERT_EQ(::lstat(dir.file(name).c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << name << " was replaced";
  }
  EXPECT_FALSE(has_temporary(dir));
}

TEST(HardenOutput, ALegalLongOutputNameIsWritten) {
  TempDir dir;
  const std::string log = small_log(dir);
  const std::string name = dir.file(std::string(250, 'e'));
  const RunResult r = run_spinroll({"estimate", log, "-o", name});
  EXPECT_EQ(r.status, 0) << r;
  EXPECT_TRUE(file_exists(name));
  EXPECT_FALSE(has_temporary(dir));
}

TEST(HardenOutput, AFailedReportLeavesNoDirectoryBehind) {
  TempDir dir;
  write_file(dir.file("bad.csv"), "t,gyro_x,roll_true\n0,1,0\n0.001,x,0\n");
  const RunResult r =
      run_spinroll({"report", dir.file("bad.csv"), "-o", dir.file("new1/new2/rep")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_FALSE(file_exists(dir.file("new1")));
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"bad.csv"});
}

// ---------------------------------------------------------------------------------------
// Standard input and output

TEST(HardenStdio, DashIsStandardInputAndOutput) {
  TempDir dir;
  const std::string log = small_log(dir);
  const std::string bin = spinroll_binary();
  ASSERT_EQ(run_spinroll({"estimate", log, "-o", dir.file("file.csv")}).status, 0);
  // A pipe: read once, no second pass.
  const RunResult piped = shell("cat " + log + " | " + bin + " estimate - -o -");
  ASSERT_EQ(piped.status, 0) << piped;
  EXPECT_EQ(piped.out, read_file(dir.file("file.csv")));
  const RunResult redirected = shell(bin + " estimate - -o - < " + log);
  ASSERT_EQ(redirected.status, 0) << redirected;
  EXPECT_EQ(redirected.out, read_file(dir.file("file.csv")));
  // simulate to standard output: the same log as to a file.
  const RunResult sim = run_spinroll({"simulate", dir.file("s.toml"), "-o", "-"});
  ASSERT_EQ(sim.status, 0) << sim;
  EXPECT_EQ(sim.out, read_file(log));
  // A scenario, a configuration and an import map from standard input.
  const RunResult sim_in =
      shell(bin + " simulate - -o " + dir.file("sim2.csv") + " < " + dir.file("s.toml"));
  ASSERT_EQ(sim_in.status, 0) << sim_in;
  write_file(dir.file("c.toml"), "[gate]\nsigma = 5.0\n");
  const RunResult cfg =
      shell(bin + " estimate " + log + " --config - -o - < " + dir.file("c.toml"));
  EXPECT_EQ(cfg.status, 0) << cfg;
  // Commands that read a file twice (evaluate, calibrate, plot, report) copy it once.
  const RunResult eval =
      shell(bin + " evaluate " + dir.file("file.csv") + " --truth - --settle 0 --json < " + log);
  EXPECT_EQ(eval.status, 0) << eval;
  EXPECT_NE(eval.out.find("\"reference\": \"truth\""), std::string::npos) << eval;
  const RunResult cal = shell(bin + " calibrate - < " + log);
  EXPECT_EQ(cal.status, 0) << cal;
  // Errors name standard input.
  const RunResult bad = shell("printf 't,gyro_x\\n0,1\\n0.001,x\\n' | " + bin + " estimate - -o " +
                              dir.file("o.csv"));
  EXPECT_EQ(bad.status, 3) << bad;
  EXPECT_NE(bad.err.find("<stdin>:3:2"), std::string::npos) << bad;
  EXPECT_FALSE(file_exists(dir.file("o.csv")));
  // Standard input twice is a usage error: it is read once.
  const RunResult twice = shell(bin + " evaluate - --truth - < " + log);
  EXPECT_EQ(twice.status, 2) << twice;
  EXPECT_FALSE(has_temporary(dir));
}

TEST(HardenStdio, AClosedPipeIsAWriteFailure) {
  TempDir dir;
  const std::string log = small_log(dir);
  const RunResult r =
      shell(spinroll_binary() + " estimate " + log + " -o - | head -c 10 > /dev/null; exit 0");
  EXPECT_EQ(r.status, 0) << r;
  // stderr on a closed pipe (the warning about an unknown column goes nowhere).
  write_file(dir.file("u.csv"), "t,gyro_x,other\n0,1,2\n0.001,1,2\n0.002,1,2\n");
  const RunResult e = shell("exec 3>&1; " + spinroll_binary() + " estimate " + dir.file("u.csv") +
                            " -o " + dir.file("e.csv") + " 2>&1 >&3 | true");
  EXPECT_TRUE(file_exists(dir.file("e.csv"))) << e;
  EXPECT_FALSE(has_temporary(dir));
}

// ---------------------------------------------------------------------------------------
// Signals

/// Starts spinroll with `args`, waits until `appeared(dir)` (at most 20 s), sends `sig`,
/// and returns the exit status (128 + signal).
int interrupt(const TempDir& dir, const std::vector<std::string>& args, int sig,
              bool (*appeared)(const TempDir&)) {
  std::vector<std::string> full{spinroll_binary()};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_RDWR);
    ::dup2(null_fd, 0);
    ::dup2(null_fd, 1);
    ::dup2(null_fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!appeared(dir) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(appeared(dir)) << "no temporary output appeared";
  ::kill(pid, sig);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
}

TEST(HardenSignals, NoTemporaryFileIsLeftBehind) {
  TempDir dir;
  // A long run: 60 s of the throughput scenario is over a hundred megabytes of log.
  const std::string long_scenario =
      std::string(kSmallScenario)
          .replace(std::string(kSmallScenario).find("duration_s = 0.2"), 16, "duration_s = 600");
  write_file(dir.file("long.toml"), long_scenario);
  for (const int sig : {SIGTERM, SIGINT, SIGHUP}) {
    const int status = interrupt(
        dir, {"simulate", dir.file("long.toml"), "-o", dir.file("sim.csv")}, sig, has_temporary);
    EXPECT_EQ(status, 128 + sig);
    EXPECT_FALSE(has_temporary(dir)) << "signal " << sig;
    EXPECT_FALSE(file_exists(dir.file("sim.csv")));
  }
  // estimate, on a log long enough to be interrupted.
  write_file(
      dir.file("mid.toml"),
      std::string(kSmallScenario)
          .replace(std::string(kSmallScenario).find("duration_s = 0.2"), 16, "duration_s = 400"));
  ASSERT_EQ(run_spinroll({"simulate", dir.file("mid.toml"), "-o", dir.file("log.csv")}).status, 0);
  const int status = interrupt(dir, {"estimate", dir.file("log.csv"), "-o", dir.file("est.csv")},
                               SIGTERM, has_temporary);
  EXPECT_EQ(status, 128 + SIGTERM);
  EXPECT_FALSE(has_temporary(dir));
  EXPECT_FALSE(file_exists(dir.file("est.csv")));
  // report: its staging directory with the work files in it.
  const int report_status = interrupt(dir, {"report", dir.file("log.csv"), "-o", dir.file("rep")},
                                      SIGTERM, has_temporary);
  EXPECT_EQ(report_status, 128 + SIGTERM);
  EXPECT_FALSE(has_temporary(dir));
  EXPECT_FALSE(file_exists(dir.file("rep")));
}

// ---------------------------------------------------------------------------------------
// Numbers on the command line

TEST(HardenNumbers, CommandLineNumbersAreChecked) {
  TempDir dir;
  const std::string log = small_log(dir);
  ASSERT_EQ(run_spinroll({"estimate", log, "-o", dir.file("e.csv")}).status, 0);
  for (const char* settle : {"nan", "inf", "-inf", "1e400"}) {
    const RunResult r =
        run_spinroll({"evaluate", dir.file("e.csv"), "--truth", log, "--settle", settle, "--json"});
    EXPECT_EQ(r.status, 2) << settle << "\n" << r;
    EXPECT_EQ(r.out, "");
  }
  for (const char* seed : {"-1", "18446744073709551616", "1e3", "+5", ""}) {
    const RunResult r =
        run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("x.csv"), "--seed", seed});
    EXPECT_EQ(r.status, 2) << seed << "\n" << r;
  }
  for (const char* counts : {"-5", "0", "1e400", "99999999999"}) {
    const RunResult r =
        run_spinroll({"evaluate", dir.file("e.csv"), "--truth", log, "--counts-per-rev", counts});
    EXPECT_EQ(r.status, 2) << counts << "\n" << r;
    EXPECT_LT(r.err.size(), 300u) << r;
  }
  const RunResult max = run_spinroll(
      {"simulate", dir.file("s.toml"), "-o", dir.file("x.csv"), "--seed", "18446744073709551615"});
  EXPECT_EQ(max.status, 0) << max;
  EXPECT_NE(read_file(dir.file("x.csv")).find("seed 18446744073709551615"), std::string::npos);
}

// ---------------------------------------------------------------------------------------
// Hostile logs: each finishes quickly with a clear error

struct HostileLog {
  const char* name;
  std::string text;
  const char* message;  // a part of the error
};

std::string rows(std::size_t n, const std::string& cells) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i)
    s += std::to_string(static_cast<double>(i) / 1000.0) + cells + "\n";
  return s;
}

TEST(HardenLog, ImplausibleValuesAreInvalidData) {
  TempDir dir;
  const std::vector<HostileLog> logs = {
      {"gyro-1e14", "t,gyro_x,light_1\n0,1e14,1\n0.001,1e14,2\n", "gyro_x value 1e+14"},
      {"gyro-4e16", "t,gyro_x\n" + rows(300, ",41234567890123456"), "beyond the plausible"},
      {"gyro-1e30", "t,gyro_x\n0,1e30\n0.001,1e30\n", "limits.rate_rad_s"},
      {"gyro-1.7e308", "t,gyro_x,mag_y,mag_z\n" + rows(100, ",150,1,0") + "0.2,1.7e308,1,0\n",
       "gyro_x value"},
      {"time-1e300", "t,gyro_x\n1e300,1\n2e300,1\n", "time stamp 1e+300"},
      {"acc-huge", "t,gyro_x,acc_y,acc_z\n0,1,1e9,0\n", "limits.acceleration_m_s2"},
      {"number-1e400", "t,gyro_x\n0,1\n0.001,1e400\n", "out of range"},
  };
  for (const auto& l : logs) {
    write_file(dir.file("hostile.csv"), l.text);
    const RunResult r =
        run_spinroll({"estimate", dir.file("hostile.csv"), "-o", dir.file("out.csv")});
    EXPECT_EQ(r.status, 3) << l.name << "\n" << r;
    EXPECT_NE(r.err.find(l.message), std::string::npos) << l.name << "\n" << r;
    EXPECT_NE(r.err.find("hostile.csv:"), std::string::npos) << l.name << "\n" << r;
    EXPECT_FALSE(file_exists(dir.file("out.csv")));
  }
}

TEST(HardenLog, RaisedLimitsStillFinishWithFiniteRows) {
  TempDir dir;
  // The optical event search once stepped by 2 pi toward a roll of 1e14 rad: a closed form now.
  write_file(dir.file("c.toml"), "[limits]\nrate_rad_s = 1e8\n");
  std::string log = "t,gyro_x,light_1,light_2\n";
  for (int i = 0; i < 3000; ++i) {
    const double t = i / 1000.0;
    const double g = i == 2 ? 1e8 : 150.0;
    log += std::to_string(t) + "," + std::to_string(g) + "," +
           std::to_string(1.0 + std::cos(150.0 * t)) + "," +
           std::to_string(1.0 + std::sin(150.0 * t)) + "\n";
  }
  write_file(dir.file("spike.csv"), log);
  const RunResult r = run_spinroll(
      {"estimate", dir.file("spike.csv"), "--config", dir.file("c.toml"), "-o", dir.file("e.csv")});
  ASSERT_EQ(r.status, 0) << r;
  const auto lines = split_lines(read_file(dir.file("e.csv")));
  ASSERT_EQ(lines.size(), 3001u);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto cells = split_cells(lines[i]);
    const double roll = std::stod(cells[1]);
    ASSERT_TRUE(std::isfinite(roll) && std::fabs(roll) <= 3.1415927) << lines[i];
  }
}

TEST(HardenLog, ConfigurationValuesAreBounded) {
  TempDir dir;
  const std::string log = small_log(dir);
  for (const char* cfg :
       {"[gyro]\ninitial_bias_rad_s = 1e300\n", "[gyro]\nnoise_sigma_rad_s = 1e300\n",
        "[gyro]\nbias_rw_rad_s = 1e300\n", "[magnetometer]\noffset = [1e300, 0.0]\n",
        "[limits]\nrate_rad_s = 1e300\n", "[limits]\ntime_s = -1\n"}) {
    write_file(dir.file("c.toml"), cfg);
    const RunResult r =
        run_spinroll({"estimate", log, "--config", dir.file("c.toml"), "-o", dir.file("e.csv")});
    EXPECT_EQ(r.status, 3) << cfg << r;
    EXPECT_NE(r.err.find("c.toml:"), std::string::npos) << r;
  }
}

/// Runs a command and returns its peak resident memory (kB) with its exit status.
std::pair<int, long> run_measured(const std::vector<std::string>& args) {
  std::vector<std::string> full{spinroll_binary()};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_RDWR);
    ::dup2(null_fd, 0);
    ::dup2(null_fd, 1);
    ::dup2(null_fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  rusage usage{};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), usage.ru_maxrss};
}

TEST(HardenLog, BinaryInputStaysInBoundedMemory) {
  TempDir dir;
  const auto [status, kb] = run_measured({"estimate", "/dev/zero", "-o", dir.file("e.csv")});
  EXPECT_EQ(status, 3);
  EXPECT_LT(kb, 400 * 1024) << "peak memory on /dev/zero";
  // 200 MB of NUL bytes: the first megabyte tells.
  {
    const int fd = ::open(dir.file("zeros.csv").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, 200 << 20), 0);
    ::close(fd);
  }
  const auto [status2, kb2] =
      run_measured({"estimate", dir.file("zeros.csv"), "-o", dir.file("e.csv")});
  EXPECT_EQ(status2, 3);
  EXPECT_LT(kb2, 400 * 1024);
  const RunResult r = run_spinroll({"estimate", dir.file("zeros.csv"), "-o", dir.file("e.csv")});
  EXPECT_NE(r.err.find("zeros.csv:1:1: binary data (a NUL byte)"), std::string::npos) << r;
  // A line longer than 64 MiB: refused while it is read.
  {
    const int fd = ::open(dir.file("long-line.csv").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    const std::string head = "t,gyro_x\n0,";
    ASSERT_EQ(::write(fd, head.data(), head.size()), static_cast<ssize_t>(head.size()));
    const std::string ones(1 << 20, '1');
    for (int i = 0; i < 65; ++i)
      ASSERT_EQ(::write(fd, ones.data(), ones.size()), static_cast<ssize_t>(ones.size()));
    ::close(fd);
  }
  const auto [status3, kb3] =
      run_measured({"estimate", dir.file("long-line.csv"), "-o", dir.file("e.csv")});
  EXPECT_EQ(status3, 3);
  EXPECT_LT(kb3, 400 * 1024);
  const RunResult line =
      run_spinroll({"estimate", dir.file("long-line.csv"), "-o", dir.file("e.csv")});
  EXPECT_NE(line.err.find("long-line.csv:2:1: line longer than 64 MiB"), std::string::npos) << line;
  // A configuration from /dev/zero: bounded too.
  const RunResult cfg = run_spinroll(
      {"estimate", dir.file("zeros.csv"), "--config", "/dev/zero", "-o", dir.file("e.csv")});
  EXPECT_EQ(cfg.status, 3) << cfg;
  EXPECT_FALSE(file_exists(dir.file("e.csv")));
}

TEST(HardenLog, MessagesQuoteAShortExcerpt) {
  TempDir dir;
  // A 10 MB header without a t column.
  write_file(dir.file("header.csv"), std::string(10 << 20, 'a') + "\n1\n");
  const RunResult r = run_spinroll({"estimate", dir.file("header.csv"), "-o", dir.file("e.csv")});
  EXPECT_EQ(r.status, 3);
  EXPECT_LT(r.err.size(), 1000u) << r.err.substr(0, 300);
  // A million unknown columns: one short warning.
  std::string header = "t,gyro_x";
  std::string row = "0,1";
  for (int i = 0; i < 1000000; ++i) {
    header += ",u" + std::to_string(i);
    row += ",";
  }
  write_file(dir.file("wide.csv"), header + "\n" + row + "\n");
  const RunResult w = run_spinroll(
      {"estimate", dir.file("wide.csv"), "-o", dir.file("e.csv"), "--baseline", "gyro"});
  EXPECT_EQ(w.status, 0) << w.err.substr(0, 300);
  EXPECT_LT(w.err.size(), 1000u) << w.err.substr(0, 300);
  EXPECT_NE(w.err.find("and 999990 more"), std::string::npos) << w.err.substr(0, 300);
}

// ---------------------------------------------------------------------------------------
// Hostile scenarios: refused with the key, or simulated quickly and finite

TEST(HardenScenario, UnboundedOrNonFiniteRunsAreRefused) {
  TempDir dir;
  const std::string base = "[simulation]\nduration_s = 0.5\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {base + "[body]\nmax_step_rad = 1e-9\n", "max_step_rad"},
      {base + "[body]\ninitial_rate_rad_s = 1e6\n", "initial_rate_rad_s"},
      {base + "[body]\ninitial_rate_rad_s = 1e9\n", "initial_rate_rad_s"},
      {base + "[body]\ninertia_kg_m2 = [1e-300, 1e-300, 1e-300]\n", "inertia_kg_m2"},
      {base + "[body]\ninertia_kg_m2 = [1e300, 1e300, 1e300]\n", "inertia_kg_m2"},
      {base + "[gyro]\nlowpass_hz = 1e-320\n", "lowpass_hz"},
      {base + "[gyro]\nlsb = 1e-320\n", "lsb"},
      {base + "[torque]\nkind = \"constant\"\nmean_n_m = 1e300\n", "mean_n_m"},
      {base + "[torque]\nkind = \"constant\"\nmean_n_m = 1e5\n", "could spin at up to"},
      {base + "[light]\nenabled = true\npulse_width_deg = 1e-300\n", "pulse_width_deg"},
      {base + "[torque]\nnoise_n_m = 1e300\n", "noise_n_m"},
  };
  for (const auto& [text, key] : cases) {
    write_file(dir.file("s.toml"), text);
    const RunResult r = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")});
    EXPECT_EQ(r.status, 3) << text << r;
    EXPECT_NE(r.err.find(key), std::string::npos) << text << r;
    EXPECT_NE(r.err.find("s.toml"), std::string::npos) << r;
    EXPECT_FALSE(file_exists(dir.file("log.csv")));
  }
}

TEST(HardenScenario, StiffFrictionIsIntegratedStably) {
  TempDir dir;
  // Friction 100 N m s against 1e-3 kg m^2: a 10 us time constant, 0.05 s of run.
  write_file(dir.file("s.toml"),
             "[simulation]\nduration_s = 0.05\n[body]\nfriction_n_m_s = 100.0\n[torque]\nkind = "
             "\"constant\"\nmean_n_m = 0.15\n");
  const RunResult r = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")});
  ASSERT_EQ(r.status, 0) << r;
  const auto lines = split_lines(read_file(dir.file("log.csv")));
  ASSERT_GT(lines.size(), 40u);
  const auto header = split_cells(lines[1]);
  const auto rate = static_cast<std::size_t>(std::find(header.begin(), header.end(), "rate_true") -
                                             header.begin());
  ASSERT_LT(rate, header.size());
  // The rate settles at torque / friction = 1.5e-3 rad/s within a few time constants.
  const double last = std::stod(split_cells(lines.back())[rate]);
  EXPECT_NEAR(last, 0.15 / 100.0, 1e-6);
  for (std::size_t i = 2; i < lines.size(); ++i)
    for (const auto& c : split_cells(lines[i]))
      if (!c.empty()) {
        ASSERT_TRUE(std::isfinite(std::stod(c))) << lines[i];
      }
}

}  // namespace
}  // namespace spinroll::test
