// The report library's outcomes: what goes wrong with a figure or a report comes back as a
// report::Outcome (its status, its messages) for the command line to print, and gnuplot's
// messages about a figure it wrote as its warnings; nothing is printed, nothing is left
// behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/report/figure.hpp"
#include "spinroll/report/gnuplot.hpp"
#include "spinroll/report/outcome.hpp"
#include "spinroll/report/runner.hpp"

namespace spinroll::test {
namespace {

TEST(ReportOutcome, FailedOutcomesCarryTheirStatusAndMessage) {
  const report::Outcome failed = report::Outcome::failed("no figure", report::Status::usage);
  EXPECT_FALSE(failed.ok());
  EXPECT_EQ(failed.status, report::Status::usage);
  ASSERT_EQ(failed.errors.size(), 1U);
  EXPECT_EQ(failed.errors[0], "no figure");

  io::Error data;
  data.kind = io::Error::Kind::data;
  data.message = "bad cell";
  EXPECT_EQ(report::Outcome::failed(data).status, report::Status::invalid_data);
  io::Error io_error;
  io_error.kind = io::Error::Kind::io;
  const report::Outcome from_io = report::Outcome::failed(io_error);
  EXPECT_EQ(from_io.status, report::Status::failure);
  EXPECT_TRUE(from_io.error.has_value());
  EXPECT_TRUE(from_io.errors.empty());
  EXPECT_TRUE(report::Outcome{}.ok());
}

TEST(ReportFigureFormat, FromTheOutputsExtension) {
  EXPECT_EQ(report::figure_format("a.PNG"), report::FigureFormat::png);
  EXPECT_EQ(report::figure_format("a.svg"), report::FigureFormat::svg);
  EXPECT_EQ(report::figure_format("dir.x/a.Pdf"), report::FigureFormat::pdf);
  EXPECT_EQ(report::figure_format("-"), report::FigureFormat::png);
  EXPECT_EQ(report::figure_format("/dev/stdout"), report::FigureFormat::png);
  EXPECT_FALSE(report::figure_format("a.bmp").has_value());
  EXPECT_EQ(report::unknown_format_message("a.bmp"),
            "a.bmp: unknown figure format '.bmp': the output's extension names it, one of "
            ".png, .svg, .pdf");
}

TEST(ReportGnuplot, AnUnknownFormatIsAUsageErrorBeforeGnuplotRuns) {
  TempDir out;
  report::TempDir data;
  ASSERT_FALSE(data.create().has_value());
  const report::Outcome o = report::render_script("plot x\n", data, out.file("f.bmp"));
  EXPECT_EQ(o.status, report::Status::usage);
  ASSERT_EQ(o.errors.size(), 1U);
  EXPECT_NE(o.errors[0].find("unknown figure format '.bmp'"), std::string::npos);
  EXPECT_TRUE(out.entries().empty());
}

TEST(ReportGnuplot, AFailingScriptReturnsGnuplotsMessagesAndWritesNothing) {
  TempDir out;
  report::TempDir data;
  ASSERT_FALSE(data.create().has_value());
  const report::Outcome o =
      report::render_script("this is no gnuplot command\n", data, out.file("f.png"));
  EXPECT_EQ(o.status, report::Status::failure);
  ASSERT_GE(o.errors.size(), 2U);
  EXPECT_NE(o.errors[0].find("gnuplot failed"), std::string::npos) << o.errors[0];
  for (std::size_t i = 1; i < o.errors.size(); ++i)
    EXPECT_EQ(o.errors[i].rfind("gnuplot: ", 0), 0U) << o.errors[i];
  EXPECT_TRUE(o.warnings.empty());
  EXPECT_TRUE(out.entries().empty());
}

TEST(ReportRunner, AnOutputThatIsAFileIsAFailureAndNothingRuns) {
  TempDir out;
  const std::string file = out.file("taken");
  std::ofstream(file) << "x";
  report::ReportRequest request;
  request.logs.push_back({out.file("missing.csv"), "missing", "missing"});
  request.output = file;
  bool started = false;
  request.log_started = [&](std::size_t) { started = true; };
  report::ReportResult result;
  const report::Outcome o = report::write_report(request, result);
  EXPECT_EQ(o.status, report::Status::failure);
  ASSERT_EQ(o.errors.size(), 1U);
  EXPECT_EQ(o.errors[0], "report: " + file + " exists and is not a directory");
  EXPECT_FALSE(started);
  EXPECT_EQ(out.entries(), std::vector<std::string>{"taken"});
}

TEST(ReportRunner, AnInvalidLogComesBackAsItsErrorAndLeavesNoOutput) {
  TempDir out;
  const std::string log = out.file("log.csv");
  std::ofstream(log) << "t,gyro_x\n0,nope\n";
  report::ReportRequest request;
  request.logs.push_back({log, "log", "log"});
  request.output = out.file("rep");
  std::vector<std::string> warnings;
  request.warn = [&](const std::string& w) { warnings.push_back(w); };
  report::ReportResult result;
  const report::Outcome o = report::write_report(request, result);
  EXPECT_EQ(o.status, report::Status::invalid_data);
  ASSERT_TRUE(o.error.has_value());
  EXPECT_EQ(o.error->file, log);
  EXPECT_TRUE(result.page.empty());
  EXPECT_EQ(out.entries(), std::vector<std::string>{"log.csv"});
}

}  // namespace
}  // namespace spinroll::test
