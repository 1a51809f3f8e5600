// spinroll calibrate LOG.csv [-o CAL.toml]: the 2-D magnetometer calibration of a log, its
// quality figures and the adequacy verdict; the file it writes is an estimator
// configuration that `spinroll estimate --config` takes.
#include <cstdio>
#include <string>

#include "common.hpp"
#include "files.hpp"
#include "json.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/number_text.hpp"

namespace spinroll::cli {
namespace {

struct CalibrateOptions {
  std::string log;
  std::string output;
  std::size_t max_samples{200000};
  bool json{false};
};

std::string number(double v) {
  return io::significant_text(v, 10);
}

void print_text(const eval::MagnetometerCalibrationResult& r) {
  const auto& p = r.picture;
  const auto& a = p.adequacy;
  std::printf("samples              %zu (%zu fitted)\n", r.samples, p.samples);
  if (p.calibration) {
    const auto& c = *p.calibration;
    std::printf("hard-iron offset     [%s, %s]\n", number(c.offset[0]).c_str(),
                number(c.offset[1]).c_str());
    std::printf("soft-iron map        [[%s, %s], [%s, %s]]\n", number(c.soft_iron[0]).c_str(),
                number(c.soft_iron[1]).c_str(), number(c.soft_iron[2]).c_str(),
                number(c.soft_iron[3]).c_str());
    std::printf("ellipse              semi-axes %s / %s, axis ratio %.4f, tilt %.2f deg\n",
                number(c.semi_major).c_str(), number(c.semi_minor).c_str(), c.axis_ratio(),
                c.tilt_deg);
    std::printf("field strength       %s (log units)\n", number(c.field_strength()).c_str());
  }
  std::printf("calibrated radius    rms %.5f of 1 (white noise explains %.5f)\n", a.radius_rms,
              a.noise_radius_rms);
  std::printf("coverage             %.0f %% of 36 sectors\n", 100.0 * a.coverage);
  std::printf("verdict              %s (score %.2f): %s\n", to_string(a.verdict), a.score,
              a.reason.c_str());
}

int run(const CalibrateOptions& given) {
  if (const int status = check_files({given.log}, {given.output}); status != kOk) return status;
  CalibrateOptions o = given;  // the log is read twice: standard input is copied once
  if (const int status = copy_stdin({&o.log}); status != kOk) return status;
  eval::MagnetometerCalibrationResult r;
  if (auto e = eval::magnetometer_calibration(o.log, o.max_samples, r)) return report(*e);
  const auto& p = r.picture;
  const auto& a = p.adequacy;
  if (o.json) {
    JsonObject j;
    j.string("log", display_name(o.log)).count("samples", r.samples);
    add_calibration(j, p);
    // On stderr when the calibration itself goes to standard output.
    std::fprintf(o.output == "-" ? stderr : stdout, "%s\n", j.str().c_str());
  } else {
    print_text(r);
  }
  std::fflush(stdout);

  if (o.output.empty()) return kOk;
  if (!p.calibration) {
    print_error(display_name(o.log) + ": no calibration to write: " + a.reason);
    return kFailure;
  }
  const auto& c = *p.calibration;
  std::string text = "# spinroll calibrate " + given.log + "\n# verdict: " + to_string(a.verdict) +
                     " (score " + number(a.score) + "): " + a.reason + "\n# radius rms " +
                     number(a.radius_rms) + ", coverage " + number(a.coverage) + ", axis ratio " +
                     number(c.axis_ratio()) + "\n";
  text += "[magnetometer]\ncalibration = \"fixed\"\n";
  text += "offset = [" + number(c.offset[0]) + ", " + number(c.offset[1]) + "]\n";
  text += "soft_iron = [" + number(c.soft_iron[0]) + ", " + number(c.soft_iron[1]) + ", " +
          number(c.soft_iron[2]) + ", " + number(c.soft_iron[3]) + "]\n";
  io::AtomicFile file;
  if (auto e = file.open(o.output)) return report(*e);
  file.write(text);
  if (auto e = file.commit()) return report(*e);
  return kOk;
}

}  // namespace

void add_calibrate(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Fit the 2-D magnetometer calibration of a log");
  cmd->add_option("LOG", o->log, "Sensor log with mag_y, mag_z (CSV)")->required();
  cmd->add_option("-o,--output", o->output,
                  "Calibration to write (TOML, an estimator configuration)");
  cmd->add_option("--max-samples", o->max_samples,
                  "Samples fitted at most, taken evenly over the log")
      ->check(CLI::Range(std::size_t{16}, std::size_t{100000000}))
      ->capture_default_str();
  cmd->add_flag("--json", o->json,
                "Print the result as one JSON object on stdout (docs/formats.md section 5.5)");
  cmd->callback([o, &exit_code] { exit_code = run(*o); });
}

}  // namespace spinroll::cli
