// spinroll report: the HTML writer's escaping and encoding, the effective configuration
// it shows (a file `--config` takes back), the encoder-edge scores against `spinroll
// evaluate`, and the command's exit statuses with no partial output.
#include "spinroll/report/report.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/config/estimator_config.hpp"
#include "spinroll/eval/evaluate.hpp"
#include "spinroll/eval/plot_data.hpp"

namespace spinroll::test {
namespace {

using report::base64_encode;
using report::html_escape;

// ---------------------------------------------------------------------------------------
// Escaping and encoding

TEST(ReportHtml, EscapesMarkupQuotesAndAmpersands) {
  EXPECT_EQ(html_escape("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;");
  EXPECT_EQ(html_escape("&amp;"), "&amp;amp;");  // escaped again: text is never markup
  EXPECT_EQ(html_escape("plain text, tab\tand\nline"), "plain text, tab\tand\nline");
  EXPECT_EQ(html_escape(""), "");
}

TEST(ReportHtml, KeepsValidUtf8AndReplacesControlsAndInvalidBytes) {
  const std::string fffd = "\xEF\xBF\xBD";
  EXPECT_EQ(html_escape("7000–10000 °/s, ω, 😀"), "7000–10000 °/s, ω, 😀");
  EXPECT_EQ(html_escape(std::string("a\0b", 3)), "a" + fffd + "b");
  EXPECT_EQ(html_escape("\x01\x1b\x7f\r"), fffd + fffd + fffd + fffd);
  EXPECT_EQ(html_escape("\xff"), fffd);                                   // never a UTF-8 byte
  EXPECT_EQ(html_escape("\xC0\xAF"), fffd + fffd);                        // overlong '/'
  EXPECT_EQ(html_escape("\xE0\x80\xAF"), fffd + fffd + fffd);             // overlong, 3 bytes
  EXPECT_EQ(html_escape("\xED\xA0\x80"), fffd + fffd + fffd);             // a surrogate
  EXPECT_EQ(html_escape("\xF4\x90\x80\x80"), fffd + fffd + fffd + fffd);  // above U+10FFFF
  EXPECT_EQ(html_escape("x\xE2\x82"), "x" + fffd + fffd);                 // cut short at the end
  EXPECT_EQ(html_escape("\xE2\x82<"), fffd + fffd + "&lt;");              // cut short by markup
}

TEST(ReportBase64, MatchesRfc4648TestVectors) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64_encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode(std::string("\x89PNG\r\n\x1a\n\0\xff", 10)), "iVBORw0KGgoA/w==");
}

/// A page with hostile text everywhere the writer puts text.
report::ReportPage hostile_page(report::LogReport& log, const std::string& evil) {
  log.log_path = "/data/" + evil + ".csv";
  log.label = evil;
  log.has_truth = true;
  log.has_encoder = true;
  log.has_magnetometer = true;
  for (const auto source : {report::ReportSource::magnetometer_only,
                            report::ReportSource::gyro_only, report::ReportSource::filter}) {
    report::SourceScores s;
    s.source = source;
    s.truth = eval::Evaluation{};
    s.truth->samples = 100;
    s.truth->offset_deg = 1.5;
    s.truth->rms_deg = 0.25;
    s.truth->max_deg = 0.75;
    s.truth->gyro_bias_error = 1e-3;
    s.truth->gyro_scale_error_error = -2e-5;
    s.encoder = eval::Evaluation{};
    s.encoder->samples = 24;
    s.encoder->offset_deg = -2.5;
    s.encoder->rms_deg = 0.5;
    s.encoder->max_deg = 1.0;
    log.sources.push_back(s);
  }
  report::ReportPage page;
  page.title = "Title " + evil;
  page.command = "spinroll report " + evil;
  page.version = "0.0-" + evil;
  report::LogSection section;
  section.log = &log;
  section.figures.push_back(
      {evil + ".png", "caption " + evil, "alt " + evil,
       std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x04\xb0\0\0\x03\x20", 24)});
  page.logs.push_back(section);
  return page;
}

TEST(ReportHtml, PageEscapesEveryTextAndEmbedsTheFigures) {
  const std::string evil = "<script>alert(\"x\")</script>&'";
  report::LogReport log;
  const std::string html = report::report_html(hostile_page(log, evil));
  EXPECT_EQ(html.rfind("<!DOCTYPE html>\n<html lang=\"en\">", 0), 0u);
  EXPECT_EQ(html.find("<script"), std::string::npos) << "unescaped markup";
  EXPECT_EQ(html.find(evil), std::string::npos);
  const std::string escaped = html_escape(evil);
  EXPECT_NE(html.find("<title>Title " + escaped + "</title>"), std::string::npos);
  EXPECT_NE(html.find("alt=\"alt " + escaped + "\""), std::string::npos);
  EXPECT_NE(html.find("href=\"" + escaped + ".png\""), std::string::npos);
  // The image as a data URI, with the size from its header (1200 x 800).
  EXPECT_NE(html.find("src=\"data:image/png;base64,iVBORw0KGgo"), std::string::npos);
  EXPECT_NE(html.find("width=\"1200\" height=\"800\""), std::string::npos);
  // One metrics row per source, in order, every cell filled.
  const std::size_t mag = html.find("data-source=\"magnetometer\"");
  const std::size_t gyro = html.find("data-source=\"gyro\"");
  const std::size_t filter = html.find("data-source=\"filter\"");
  ASSERT_NE(mag, std::string::npos);
  EXPECT_LT(mag, gyro);
  EXPECT_LT(gyro, filter);
  EXPECT_NE(html.find("<td class=\"num\">0.2500</td><td class=\"num\">0.7500</td>"
                      "<td class=\"num\">1.5000</td><td class=\"num\">100</td>"),
            std::string::npos);
  // Nothing that loads from elsewhere.
  EXPECT_EQ(html.find("http:"), std::string::npos);
  EXPECT_EQ(html.find("https:"), std::string::npos);
  EXPECT_EQ(html.find("<link rel=\"stylesheet\""), std::string::npos);
  EXPECT_EQ(html.rfind("</html>\n"), html.size() - 8);
}

// ---------------------------------------------------------------------------------------
// The effective configuration

TEST(ReportSettings, MarksOriginsAndGivesAConfigurationThatLoadsBack) {
  EstimatorSettings s;
  s.gyro.scale_rw = 3e-6;                  // configured
  s.magnetometer.noise_sigma = 0.02;       // configured noise
  s.geometry.encoder_counts_per_rev = 36;  // configured geometry
  s.optical.use_sensor = {true, false};
  Tuning t;
  t.gyro_sigma_rad_s = 0.0316;  // measured
  t.gyro_sigma_source = TuningSource::measured;
  t.light_sigma_source = TuningSource::fallback;
  const auto lines = report::effective_settings(s, t);
  const auto origin = [&](const std::string& section, const std::string& key) {
    for (const auto& l : lines)
      if (l.section == section && l.key == key) return l.origin + " " + l.value;
    return std::string("missing");
  };
  EXPECT_EQ(origin("gyro", "scale_rw_per_sqrt_s"), "configured 3e-06");
  EXPECT_EQ(origin("gyro", "bias_rw_rad_s_sqrt_s"), "default 1e-05");
  EXPECT_EQ(origin("gyro", "noise_sigma_rad_s"), "measured 0.0316");
  EXPECT_EQ(origin("magnetometer", "noise_sigma"), "configured 0.02");
  EXPECT_EQ(origin("optical", "noise_sigma").rfind("fallback ", 0), 0u);
  EXPECT_EQ(origin("optical", "sensors"), "configured [1]");
  EXPECT_EQ(origin("encoder", "counts_per_rev"), "configured 36");
  EXPECT_EQ(origin("gate", "sigma"), "default 5.0");

  // The TOML: configured and default keys are keys, what was measured is a comment.
  const std::string toml = report::settings_toml(lines);
  EXPECT_NE(toml.find("\n# noise_sigma_rad_s = 0.0316  # measured\n"), std::string::npos) << toml;
  EXPECT_NE(toml.find("\nscale_rw_per_sqrt_s = 3e-06  # configured\n"), std::string::npos) << toml;
  TempDir dir;
  write_file(dir.file("effective.toml"), toml);
  EstimatorSettings back;
  const auto error = config::load_estimator_config(dir.file("effective.toml"), back);
  ASSERT_FALSE(error) << error->to_string() << "\n" << toml;
  EXPECT_EQ(back.gyro.scale_rw, 3e-6);
  EXPECT_FALSE(back.gyro.noise_sigma_rad_s);  // still measured from the log
  EXPECT_EQ(back.magnetometer.noise_sigma, 0.02);
  EXPECT_EQ(back.geometry.encoder_counts_per_rev, 36);
  EXPECT_EQ(back.optical.use_sensor, (std::array<bool, 2>{true, false}));
  EXPECT_EQ(back.magnetometer.calibration, MagnetometerSettings::Calibration::automatic);
  // Loaded again, the configuration gives the same lines.
  const auto again = report::effective_settings(back, t);
  ASSERT_EQ(again.size(), lines.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(again[i].key, lines[i].key);
    EXPECT_EQ(again[i].value, lines[i].value) << lines[i].key;
    EXPECT_EQ(again[i].origin, lines[i].origin) << lines[i].key;
  }
}

// ---------------------------------------------------------------------------------------
// The command

/// A short run (4 s at 1 kHz) with a magnetometer and a 24-slit encoder.
std::string short_scenario(const std::string& encoder_mode, bool truth) {
  return "[simulation]\nduration_s = 4.0\nrate_hz = 1000.0\nseed = 5\n"
         "[body]\ninertia_kg_m2 = [1.0e-3, 2.0e-3, 2.0e-3]\nfriction_n_m_s = 1.0e-3\n"
         "initial_rate_rad_s = 150.0\n"
         "[torque]\nkind = \"sine\"\nmean_n_m = 0.15\namplitude_n_m = 0.03\nfrequency_hz = 0.5\n"
         "[gyro]\nbias_rad_s = 0.01\nscale_error = -0.05\nnoise_variance = 0.001\n"
         "[magnetometer]\nfield = [0.0, 1.0, 0.0]\nnoise_relative = 0.01\n"
         "[encoder]\ncounts_per_rev = 24\nzero_deg = 7.0\nmode = \"" +
         encoder_mode + "\"\n[output]\ntruth = " + (truth ? "true" : "false") + "\n";
}

std::string simulate(const TempDir& dir, const std::string& name, const std::string& scenario) {
  write_file(dir.file(name + ".toml"), scenario);
  const std::string log = dir.file(name + ".csv");
  const RunResult r = run_spinroll({"simulate", dir.file(name + ".toml"), "-o", log});
  EXPECT_EQ(r.status, 0) << r;
  return log;
}

TEST(ReportFigure, ComplexFigureScoresAgreeWithEvaluate) {
  // Fig. 7 draws each estimate's errors against the truth and at the encoder edges with
  // their offsets removed; its scores must be those of spinroll evaluate --reference (to
  // rounding: evaluate takes the continuous roll, the figure the wrapped one).
  for (const std::string mode : {"edges", "sampled"}) {
    TempDir dir;
    const std::string log = simulate(dir, "log", short_scenario(mode, true));
    const std::string est = dir.file("est.csv"), mag = dir.file("mag.csv");
    ASSERT_EQ(run_spinroll({"estimate", log, "-o", est}).status, 0);
    ASSERT_EQ(run_spinroll({"estimate", log, "-o", mag, "--baseline", "magnetometer"}).status, 0);
    eval::PlotOptions options;
    options.settle_s = 1.0;
    eval::ComplexFigure figure;
    ASSERT_FALSE(eval::read_complex_figure(est, mag, log, options, figure));
    ASSERT_TRUE(figure.has_truth && figure.has_encoder);
    ASSERT_TRUE(figure.magnetometer);
    for (const auto& [path, curves] :
         {std::pair{est, &figure.complex}, std::pair{mag, &*figure.magnetometer}}) {
      for (const std::string reference : {"truth", "encoder"}) {
        eval::EvaluationOptions o;
        o.settle_s = 1.0;
        o.reference = reference;
        eval::Evaluation e;
        ASSERT_FALSE(eval::evaluate(path, log, o, e));
        ASSERT_EQ(e.encoder_anomalies, 0u);
        const auto& s = reference == "truth" ? curves->truth : curves->encoder;
        ASSERT_TRUE(s) << mode << " " << reference;
        EXPECT_EQ(s->samples, e.samples) << mode << " " << reference;
        EXPECT_NEAR(s->offset_deg, e.offset_deg, 1e-6) << mode << " " << reference;
        EXPECT_NEAR(s->rms_deg, e.rms_deg, 1e-6) << mode << " " << reference;
        EXPECT_NEAR(s->max_deg, e.max_deg, 1e-6) << mode << " " << reference;
        EXPECT_GT(e.samples, 500u) << mode << " " << reference;
      }
    }
    EXPECT_FALSE(figure.roll_true_deg.empty());
    EXPECT_FALSE(figure.encoder_deg.empty());
    EXPECT_FALSE(figure.complex.edge_error_deg.empty());
  }
}

TEST(ReportCli, WritesThePageAndTheFiguresAndPrintsThePath) {
  TempDir dir;
  const std::string log = simulate(dir, "short", short_scenario("edges", true));
  const std::string out = dir.file("out/report");  // its parent is made as well
  const RunResult r = run_spinroll({"report", log, "-o", out, "--settle", "1"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(r.out, out + "/report.html\n");
  const std::vector<std::string> expected{"report.html",        "short-calibration.png",
                                          "short-complex.png",  "short-consistency.png",
                                          "short-estimate.png", "short-signals.png"};
  std::vector<std::string> entries;
  for (const auto& e : std::filesystem::directory_iterator(out))
    entries.push_back(e.path().filename().string());
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, expected);
  const std::string html = read_file(out + "/report.html");
  EXPECT_NE(html.find("<title>spinroll report: short.csv</title>"), std::string::npos);
  EXPECT_NE(html.find("data-source=\"magnetometer\""), std::string::npos);
  EXPECT_EQ(html.rfind("</html>\n"), html.size() - 8);
  // No temporary directory left beside it.
  for (const auto& e : std::filesystem::directory_iterator(dir.file("out")))
    EXPECT_EQ(e.path().filename().string(), "report");

  // Again into the same directory: the files are replaced, others left alone.
  write_file(out + "/notes.txt", "mine");
  const RunResult again =
      run_spinroll({"report", log, "-o", out + "/", "--settle", "1", "--label", "second <run>"});
  ASSERT_EQ(again.status, 0) << again;
  EXPECT_NE(read_file(out + "/report.html").find("second &lt;run&gt;"), std::string::npos);
  EXPECT_EQ(read_file(out + "/notes.txt"), "mine");
}

TEST(ReportCli, AnExistingDirectoryOnAnotherFileSystemIsUpdated) {
  // DIR a link to a directory on another file system (or a mount point): the report's
  // files are staged inside DIR, on its own file system, so they can be moved into place.
  TempDir dir;
  std::string templ = "/dev/shm/spinroll-report-XXXXXX";
  std::vector<char> name(templ.begin(), templ.end());
  name.push_back('\0');
  struct stat here {
  }, there{};
  if (::stat(dir.path().c_str(), &here) != 0 || ::mkdtemp(name.data()) == nullptr)
    GTEST_SKIP() << "no /dev/shm to stand for another file system";
  const std::string other = name.data();
  struct Remove {
    std::string path;
    ~Remove() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  } remove{other};
  if (::stat(other.c_str(), &there) != 0 || there.st_dev == here.st_dev)
    GTEST_SKIP() << "/dev/shm is on the same file system as " << dir.path();
  const std::string log = simulate(dir, "short", short_scenario("edges", true));
  std::filesystem::create_directory_symlink(other, dir.file("rep"));
  write_file(other + "/notes.txt", "mine");
  const RunResult r = run_spinroll({"report", log, "-o", dir.file("rep"), "--settle", "1"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_NE(read_file(other + "/report.html").find("</html>"), std::string::npos);
  EXPECT_EQ(read_file(other + "/notes.txt"), "mine");
  for (const auto& e : std::filesystem::directory_iterator(other))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  EXPECT_TRUE(std::filesystem::is_symlink(dir.file("rep")));
}

/// The entries of `dir` other than the inputs.
std::vector<std::string> outputs(const TempDir& dir) {
  std::vector<std::string> names;
  for (const auto& n : dir.entries())
    if (n.find(".csv") == std::string::npos && n.find(".toml") == std::string::npos)
      names.push_back(n);
  return names;
}

TEST(ReportCli, InvalidLogIsInvalidDataWithItsLocationAndNoOutput) {
  TempDir dir;
  write_file(dir.file("bad.csv"), "t,gyro_x,roll_true\n0,1,0\n0.001,x,0\n");
  const RunResult r = run_spinroll({"report", dir.file("bad.csv"), "-o", dir.file("out")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("bad.csv:3:2"), std::string::npos) << r.err;
  EXPECT_EQ(outputs(dir), std::vector<std::string>{}) << "partial output left behind";
}

TEST(ReportCli, FailureLeavesAnExistingReportAsItWas) {
  TempDir dir;
  const std::string good = simulate(dir, "good", short_scenario("edges", true));
  write_file(dir.file("bad.csv"), read_file(good) + "4.5\n");  // one cell: invalid data
  write_file(dir.file("bad.toml"), "[gyro]\nno_such_key = 1.0\n");
  ASSERT_TRUE(std::filesystem::create_directory(dir.file("out")));
  write_file(dir.file("out/report.html"), "old report");

  // The second log is invalid: nothing of the first one's report may appear either.
  RunResult r =
      run_spinroll({"report", good, dir.file("bad.csv"), "-o", dir.file("out"), "--settle", "1"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("bad.csv:"), std::string::npos) << r.err;
  // A configuration with an unknown key.
  r = run_spinroll({"report", good, "-o", dir.file("out"), "--config", dir.file("bad.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("bad.toml:2"), std::string::npos) << r.err;
  // gnuplot not to be found: a failure (1) after the estimates were made.
  r = run_program({"/usr/bin/env", "PATH=/nonexistent", spinroll_binary(), "report", good, "-o",
                   dir.file("out"), "--settle", "1"});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_NE(r.err.find("gnuplot not found"), std::string::npos) << r.err;

  EXPECT_EQ(read_file(dir.file("out/report.html")), "old report");
  std::vector<std::string> in_out;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("out")))
    in_out.push_back(e.path().filename().string());
  EXPECT_EQ(in_out, std::vector<std::string>{"report.html"});
  EXPECT_EQ(outputs(dir), std::vector<std::string>{"out"}) << "temporary files left behind";
}

TEST(ReportCli, LogWithoutAReferenceGetsTheSelfConsistencyFiguresAndNoMetrics) {
  // A field log: neither truth nor encoder. The report has no error metrics and says why;
  // the self-consistency figure takes their place (Fig. 7 needs a reference).
  TempDir dir;
  const std::string scenario =
      "[simulation]\nduration_s = 4.0\nrate_hz = 1000.0\nseed = 5\n"
      "[body]\ninertia_kg_m2 = [1.0e-3, 2.0e-3, 2.0e-3]\nfriction_n_m_s = 1.0e-3\n"
      "initial_rate_rad_s = 150.0\n"
      "[torque]\nkind = \"sine\"\nmean_n_m = 0.15\namplitude_n_m = 0.03\nfrequency_hz = 0.5\n"
      "[gyro]\nbias_rad_s = 0.01\nscale_error = -0.05\nnoise_variance = 0.001\n"
      "[magnetometer]\nfield = [0.0, 1.0, 0.0]\nnoise_relative = 0.01\n"
      "[output]\ntruth = false\n";
  const std::string log = simulate(dir, "field", scenario);
  ASSERT_EQ(read_file(log).find("roll_true"), std::string::npos);
  ASSERT_EQ(read_file(log).find("encoder"), std::string::npos);
  const RunResult r = run_spinroll({"report", log, "-o", dir.file("out"), "--settle", "1"});
  ASSERT_EQ(r.status, 0) << r;
  std::vector<std::string> entries;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("out")))
    entries.push_back(e.path().filename().string());
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries,
            (std::vector<std::string>{"field-calibration.png", "field-consistency.png",
                                      "field-estimate.png", "field-signals.png", "report.html"}));
  const std::string html = read_file(dir.file("out/report.html"));
  EXPECT_NE(html.find("id=\"no-reference-1\""), std::string::npos);
  EXPECT_NE(html.find("no error metrics"), std::string::npos);
  EXPECT_EQ(html.find("table class=\"metrics\""), std::string::npos);
}

TEST(ReportCli, WarnsWhenTheRollNeesIsFarFromOne) {
  // Told a gyro noise 30 times and a magnetometer noise 5 times below the simulated ones,
  // the filter is overconfident: its roll NEES (5.8 on this log) is far above 1 and the
  // report says so. Told a gyro noise of 0.1 rad/s, it does not warn.
  TempDir dir;
  const std::string log = simulate(dir, "short", short_scenario("edges", true));
  write_file(dir.file("over.toml"),
             "[gyro]\nnoise_sigma_rad_s = 0.001\n[magnetometer]\nnoise_sigma = 0.002\n");
  RunResult r = run_spinroll(
      {"report", log, "-o", dir.file("over"), "--settle", "1", "--config", dir.file("over.toml")});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_NE(read_file(dir.file("over/report.html")).find("roll NEES is"), std::string::npos);
  EXPECT_NE(read_file(dir.file("over/report.html")).find("understates"), std::string::npos);
  write_file(dir.file("near.toml"), "[gyro]\nnoise_sigma_rad_s = 0.1\n");
  r = run_spinroll(
      {"report", log, "-o", dir.file("near"), "--settle", "1", "--config", dir.file("near.toml")});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(read_file(dir.file("near/report.html")).find("roll NEES is"), std::string::npos);
}

TEST(ReportCli, LogShorterThanTheSettlingTimeIsScoredWholeAndSaysSo) {
  TempDir dir;
  const std::string log = simulate(dir, "short", short_scenario("edges", true));
  const RunResult r = run_spinroll({"report", log, "-o", dir.file("out"), "--settle", "30"});
  ASSERT_EQ(r.status, 0) << r;
  const std::string html = read_file(dir.file("out/report.html"));
  EXPECT_NE(html.find("shorter than the settling time of 30 s"), std::string::npos);
  EXPECT_NE(html.find("table class=\"metrics\""), std::string::npos);
  // evaluate: the same, with a warning and the JSON key.
  const std::string est = dir.file("est.csv");
  ASSERT_EQ(run_spinroll({"estimate", log, "-o", est}).status, 0);
  RunResult e = run_spinroll({"evaluate", est, "--truth", log, "--settle", "30", "--json"});
  ASSERT_EQ(e.status, 0) << e;
  EXPECT_NE(e.out.find("\"settle_s\": 0,"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("\"shorter_than_settle\": true"), std::string::npos) << e.out;
  EXPECT_NE(e.err.find("shorter than the settling time of 30 s: every row is scored"),
            std::string::npos)
      << e.err;
  e = run_spinroll({"evaluate", est, "--truth", log, "--settle", "1", "--json"});
  ASSERT_EQ(e.status, 0) << e;
  EXPECT_EQ(e.out.find("shorter_than_settle"), std::string::npos) << e.out;
}

TEST(ReportCli, UsageErrorsAndFailuresBeforeAnyWork) {
  TempDir dir;
  const std::string log = simulate(dir, "log", short_scenario("edges", true));
  // Two labels for one log: a usage error.
  RunResult r =
      run_spinroll({"report", log, "-o", dir.file("out"), "--label", "a", "--label", "b"});
  EXPECT_EQ(r.status, 2) << r;
  r = run_spinroll({"report", log});  // no -o
  EXPECT_EQ(r.status, 2) << r;
  r = run_spinroll({"report", log, "-o", dir.file("out"), "--zoom", "2:1"});
  EXPECT_EQ(r.status, 2) << r;
  // A zoom window outside the log.
  r = run_spinroll({"report", log, "-o", dir.file("out"), "--settle", "1", "--zoom", "50:51"});
  EXPECT_EQ(r.status, 2) << r;
  // A log that is not there, an output that is a file: failures.
  r = run_spinroll({"report", dir.file("missing.csv"), "-o", dir.file("out")});
  EXPECT_EQ(r.status, 1) << r;
  write_file(dir.file("file"), "x");
  r = run_spinroll({"report", log, "-o", dir.file("file")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_EQ(read_file(dir.file("file")), "x");
  EXPECT_EQ(outputs(dir), std::vector<std::string>{"file"});
}

}  // namespace
}  // namespace spinroll::test
