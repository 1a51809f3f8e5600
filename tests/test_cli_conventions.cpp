// The command line's conventions (docs/formats.md section 5): -q silences warnings and
// progress but not errors; --json on estimate, calibrate and report gives one object that
// a JSON parser reads; a figure's format comes from its output's extension; and the gyro's
// Allan deviation figure.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli_helpers.hpp"

namespace spinroll::test {
namespace {

/// A 12 s simulated log with a magnetometer (the raw-magnetometer scenario, shortened);
/// `steady`: without its torque's sine, so that the spin rate stays at 150 rad/s.
std::string simulated_log(const TempDir& dir, bool steady = false) {
  std::string text = read_file(source_dir() + "/scenarios/raw-magnetometer.toml");
  const auto at = text.find("duration_s = 60.0");
  const auto sine = text.find("amplitude_n_m = 0.03");
  if (at == std::string::npos || sine == std::string::npos) {
    ADD_FAILURE() << "the scenario's duration or torque moved";
    return {};
  }
  if (steady) text.replace(sine, 20, "amplitude_n_m = 0.0");
  text.replace(at, 17, "duration_s = 12.0");
  const std::string name = steady ? "steady" : "log";
  write_file(dir.file(name + ".toml"), text);
  const RunResult r =
      run_spinroll({"simulate", dir.file(name + ".toml"), "-o", dir.file(name + ".csv")});
  EXPECT_EQ(r.status, 0) << r;
  return dir.file(name + ".csv");
}

/// A gyro-only log with an unknown column (a warning), `seconds` long at 500 Hz.
std::string gyro_log(const TempDir& dir, double seconds, double ramp_rad_s2 = 0.0) {
  std::string text = "t,gyro_x,extra\n";
  unsigned state = 12345;
  for (int i = 0; i < static_cast<int>(seconds * 500); ++i) {
    state = state * 1103515245u + 12345u;
    const double noise = 0.01 * (static_cast<double>((state >> 8) & 0xffff) / 65536.0 - 0.5);
    const double t = i / 500.0;
    text += std::to_string(t) + "," + std::to_string(30.0 + ramp_rad_s2 * t + noise) + ",1\n";
  }
  write_file(dir.file("gyro.csv"), text);
  return dir.file("gyro.csv");
}

/// Runs python's json module on `text`, printing `expr` of the parsed object `j`.
RunResult python_json(const TempDir& dir, const std::string& text, const std::string& expr) {
  write_file(dir.file("out.json"), text);
  return run_program({"/usr/bin/python3", "-c",
                      "import json,sys; j = json.load(open(sys.argv[1])); print(" + expr + ")",
                      dir.file("out.json")});
}

// ---------------------------------------------------------------------------------------
// -q

TEST(CliQuiet, SilencesWarningsBeforeAndAfterTheSubcommand) {
  TempDir dir;
  const std::string log = gyro_log(dir, 2.0);
  RunResult r = run_spinroll({"estimate", log, "-o", dir.file("est.csv")});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_NE(r.err.find("warning: "), std::string::npos) << r;  // the unknown column
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"-q", "estimate", log, "-o", dir.file("est.csv")},
           {"estimate", log, "-o", dir.file("est.csv"), "--quiet"},
           {"estimate", log, "-q", "-o", dir.file("est.csv")}}) {
    r = run_spinroll(args);
    EXPECT_EQ(r.status, 0) << r;
    EXPECT_EQ(r.err, "") << r;
  }
  // evaluate's note that the run is shorter than the settling time.
  write_file(dir.file("truth.csv"), "t,gyro_x,roll_true\n0,1,0\n0.1,1,0.1\n");
  write_file(dir.file("e.csv"), "t,roll\n0,0\n0.1,0.1\n");
  r = run_spinroll({"evaluate", dir.file("e.csv"), "--truth", dir.file("truth.csv")});
  EXPECT_NE(r.err.find("shorter than the settling time"), std::string::npos) << r;
  r = run_spinroll({"evaluate", dir.file("e.csv"), "--truth", dir.file("truth.csv"), "-q"});
  EXPECT_EQ(r.status, 0) << r;
  EXPECT_EQ(r.err, "") << r;
  EXPECT_NE(r.out.find("reference"), std::string::npos) << r;
}

TEST(CliQuiet, ErrorsAndExitStatusesStay) {
  TempDir dir;
  RunResult r = run_spinroll({"-q", "estimate", dir.file("none.csv"), "-o", dir.file("e.csv")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_NE(r.err.find("spinroll: "), std::string::npos) << r;
  write_file(dir.file("bad.csv"), "t,gyro_x\n0,1\n0,1\n");  // time not increasing
  r = run_spinroll({"estimate", dir.file("bad.csv"), "-o", dir.file("e.csv"), "-q"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("bad.csv:3"), std::string::npos) << r;
  r = run_spinroll({"-q", "estimate", "--no-such-option"});
  EXPECT_EQ(r.status, 2) << r;
  EXPECT_NE(r.err, "") << r;
}

// ---------------------------------------------------------------------------------------
// --json

TEST(CliJson, EstimateSummaryGoesToStdoutOrToStderrWithTheEstimateOnStdout) {
  TempDir dir;
  const std::string log = simulated_log(dir);
  RunResult r = run_spinroll({"estimate", log, "-o", dir.file("est.csv"), "--json"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(split_lines(r.out).size(), 1u) << r.out;
  const std::size_t rows = split_lines(read_file(dir.file("est.csv"))).size() - 1;
  RunResult p = python_json(dir, r.out,
                            "j['counts']['gyro_rows'], j['gyro_sigma_source'], "
                            "j['mag_calibration']['verdict'], type(j['final_gyro_bias']).__name__, "
                            "len(j['light_sigma'])");
  ASSERT_EQ(p.status, 0) << p << r.out;
  EXPECT_EQ(p.out, std::to_string(rows) + " measured adequate float 2\n") << r.out;
  // -o -: the estimate on stdout, the summary on stderr.
  r = run_spinroll({"estimate", log, "-o", "-", "--json"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(r.out, read_file(dir.file("est.csv")));
  p = python_json(dir, r.err, "j['counts']['gyro_rows']");
  ASSERT_EQ(p.status, 0) << p << r.err;
  EXPECT_EQ(p.out, std::to_string(rows) + "\n");
}

TEST(CliJson, CalibrateGivesTheCalibrationAndVerdict) {
  TempDir dir;
  const std::string log = simulated_log(dir);
  const RunResult r = run_spinroll({"calibrate", log, "--json", "-o", dir.file("cal.toml")});
  ASSERT_EQ(r.status, 0) << r;
  const RunResult p =
      python_json(dir, r.out,
                  "j['verdict'], len(j['offset']), len(j['soft_iron']), "
                  "j['samples'] >= j['fitted_samples'] > 0, 0 < j['coverage'] <= 1");
  ASSERT_EQ(p.status, 0) << p << r.out;
  EXPECT_EQ(p.out, "adequate 2 4 True True\n") << r.out;
  EXPECT_TRUE(file_exists(dir.file("cal.toml")));
}

TEST(CliJson, ReportGivesItsMetricsAndTheAllanDeviation) {
  TempDir dir;
  const std::string steady = simulated_log(dir, true);
  const std::string varying = simulated_log(dir);  // its spin rate changes all the time
  RunResult r = run_spinroll(
      {"report", steady, varying, "-o", dir.file("rep"), "--json", "--settle", "2", "-q"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(r.err, "") << r;
  const RunResult p = python_json(
      dir, r.out,
      "j['report'].endswith('report.html'), j['settle_s'], len(j['logs']), "
      "[s['source'] for s in j['logs'][0]['sources']], "
      "j['logs'][0]['sources'][-1]['truth']['reference'], j['logs'][0]['has_truth'], "
      "j['logs'][0]['allan']['whole_log'], j['logs'][0]['allan']['arw_rad_sqrt_s'] > 0, "
      "j['logs'][1]['allan'], j['logs'][1]['mag_calibration']['verdict']");
  ASSERT_EQ(p.status, 0) << p << r.out;
  EXPECT_EQ(p.out,
            "True 2 2 ['magnetometer', 'gyro', 'filter'] truth True True True None adequate\n")
      << r.out;
  const std::string page = read_file(dir.file("rep/report.html"));
  EXPECT_NE(page.find("Gyro noise: Allan deviation"), std::string::npos);
  EXPECT_NE(page.find("no steady part long enough"), std::string::npos);
  EXPECT_TRUE(file_exists(dir.file("rep/steady-allan.png")));
  EXPECT_FALSE(file_exists(dir.file("rep/log-allan.png")));
  // Without -q the log without a steady part is warned about.
  r = run_spinroll({"report", varying, "-o", dir.file("rep2"), "--settle", "2"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_NE(r.err.find("no steady part"), std::string::npos) << r;
  EXPECT_EQ(r.out, dir.file("rep2") + "/report.html\n");
}

// ---------------------------------------------------------------------------------------
// Figure formats and the Allan deviation figure

TEST(CliFigureFormat, TheExtensionPicksPngSvgOrPdf) {
  TempDir dir;
  const std::string log = gyro_log(dir, 20.0);
  const std::vector<std::pair<std::string, std::string>> cases = {{"fig.png", "\x89PNG\r\n\x1a\n"},
                                                                  {"fig.svg", "<?xml"},
                                                                  {"FIG.SVG", "<?xml"},
                                                                  {"fig.pdf", "%PDF-"}};
  for (const auto& [name, magic] : cases) {
    const RunResult r = run_spinroll({"plot", "allan", log, "-o", dir.file(name), "-q"});
    ASSERT_EQ(r.status, 0) << name << "\n" << r;
    const std::string data = read_file(dir.file(name));
    EXPECT_EQ(data.substr(0, magic.size()), magic) << name;
    if (magic == "<?xml") {
      EXPECT_NE(data.find("<svg"), std::string::npos) << name;
    }
  }
  // Standard output gets PNG.
  const RunResult out = run_spinroll({"plot", "allan", log, "-o", "-", "-q"});
  ASSERT_EQ(out.status, 0) << out.err;
  EXPECT_EQ(out.out.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // The other figures too.
  const RunResult r = run_spinroll({"plot", "signals", log, "-o", dir.file("signals.pdf"), "-q"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(read_file(dir.file("signals.pdf")).substr(0, 5), "%PDF-");
}

TEST(CliFigureFormat, AnUnknownExtensionIsAUsageError) {
  TempDir dir;
  const std::string log = gyro_log(dir, 2.0);
  for (const std::string name : {"fig.jpg", "fig.png.txt", "fig.eps"}) {
    const RunResult r = run_spinroll({"plot", "signals", log, "-o", dir.file(name)});
    EXPECT_EQ(r.status, 2) << name << "\n" << r;
    EXPECT_NE(r.err.find("unknown figure format"), std::string::npos) << r;
    EXPECT_NE(r.err.find(".png, .svg, .pdf"), std::string::npos) << r;
    EXPECT_FALSE(file_exists(dir.file(name)));
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"gyro.csv"});
}

TEST(CliAllan, NamesThePartUsedAndRefusesARateThatNeverSettles) {
  TempDir dir;
  const std::string log = gyro_log(dir, 20.0);
  RunResult r = run_spinroll({"plot", "allan", log, "-o", dir.file("a.svg"), "-q"});
  ASSERT_EQ(r.status, 0) << r;
  const std::string svg = read_file(dir.file("a.svg"));
  EXPECT_NE(svg.find("the whole log (steady throughout)"), std::string::npos);
  EXPECT_NE(svg.find("ARW"), std::string::npos);
  EXPECT_NE(svg.find("bias instability"), std::string::npos);
  // A spin-up throughout: no steady part.
  const std::string ramp = gyro_log(dir, 20.0, 5.0);
  r = run_spinroll({"plot", "allan", ramp, "-o", dir.file("b.png"), "-q"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("no steady part"), std::string::npos) << r;
  EXPECT_FALSE(file_exists(dir.file("b.png")));
}

TEST(CliOptions, ACampaignDoesNotWriteToADirectoryNamedDash) {
  TempDir dir;
  const RunResult r = run_program({spinroll_binary(), "campaign", dir.file("c.toml"), "-o", "-"});
  EXPECT_EQ(r.status, 2) << r;
  EXPECT_NE(r.err.find("writes a directory"), std::string::npos) << r;
  EXPECT_FALSE(file_exists("-"));
}

TEST(CliOptions, AValueBelowItsRangeIsSaidInALine) {
  // CLI11's own range checks printed the top of the range with 309 digits.
  TempDir dir;
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"evaluate", dir.file("e.csv"), "--truth", dir.file("l.csv"),
                                 "--settle", "-5"},
        std::vector<std::string>{"campaign", dir.file("c.toml"), "-o", dir.file("out"), "-j", "0"},
        std::vector<std::string>{"campaign", dir.file("c.toml"), "-o", dir.file("out"), "-j", "-1"},
        std::vector<std::string>{"report", dir.file("l.csv"), "-o", dir.file("r"), "--settle",
                                 "-5"}}) {
    const RunResult r = run_spinroll(args);
    EXPECT_EQ(r.status, 2) << r;
    EXPECT_LT(r.err.size(), 200u) << r;
    EXPECT_NE(r.err.find(args.back()), std::string::npos) << r;
    EXPECT_EQ(r.err.find("179769"), std::string::npos) << r;
  }
}

}  // namespace
}  // namespace spinroll::test
