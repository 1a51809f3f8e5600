// spinroll: roll angle of fast-rotating objects. The command line (docs/formats.md section 5).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <string>

#include "common.hpp"
#include "files.hpp"

namespace spinroll::cli {

int report(const io::Error& error) {
  io::Error shown = error;
  shown.file = display_name(error.file);
  std::cerr << "spinroll: " << shown.to_string() << '\n';
  return error.kind == io::Error::Kind::data ? kInvalidData : kFailure;
}
void print_error(const std::string& message) {
  std::cerr << "spinroll: " << message << '\n';
}

int check_smoothing(bool smooth, const EstimatorSettings& settings, const std::string& config) {
  if (!smooth || settings.scalar != EstimatorScalar::single_precision) return kOk;
  print_error("estimator.scalar = \"float\" (" + config +
              "): --smooth smooths the double filter only");
  return kUsage;
}
void print_warning(const std::string& message) {
  if (!quiet()) std::cerr << "spinroll: warning: " << message << '\n';
}
int print_outcome(const report::Outcome& outcome) {
  for (const std::string& w : outcome.warnings) print_warning(w);
  if (outcome.error) report(*outcome.error);
  for (const std::string& e : outcome.errors) print_error(e);
  switch (outcome.status) {
    case report::Status::ok:
      return kOk;
    case report::Status::usage:
      return kUsage;
    case report::Status::invalid_data:
      return kInvalidData;
    case report::Status::failure:
      break;
  }
  return kFailure;
}

namespace {
bool quiet_ = false;
}  // namespace

void set_quiet(bool quiet) noexcept {
  quiet_ = quiet;
}
bool quiet() noexcept {
  return quiet_;
}
bool show_progress() noexcept {
  return !quiet_ && ::isatty(STDERR_FILENO) == 1;
}

}  // namespace spinroll::cli

int main(int argc, char** argv) {
  using namespace spinroll::cli;
  handle_signals();
  CLI::App app{
      "spinroll: roll angle of fast-rotating objects from a spin-axis gyro corrected by a\n"
      "magnetometer, light sensors and accelerometers (error-state Kalman filter)."};
  app.set_version_flag("--version", std::string("spinroll ") + SPINROLL_VERSION);
  app.require_subcommand(1);
  // -q before or after the subcommand: the subcommands, made after this, inherit the
  // fall-through to the application's options.
  app.add_flag_callback(
      "-q,--quiet", [] { set_quiet(true); },
      "No warnings, progress or notes on stderr (errors are still printed)");
  app.fallthrough();
  int exit_code = kOk;
  add_simulate(app, exit_code);
  add_estimate(app, exit_code);
  add_calibrate(app, exit_code);
  add_evaluate(app, exit_code);
  add_plot(app, exit_code);
  add_import(app, exit_code);
  add_report(app, exit_code);
  add_campaign(app, exit_code);
  // A first argument that is no option and no subcommand: named as an unknown subcommand
  // (CLI11 would only say that it was not expected).
  int first_arg = 1;
  while (first_arg < argc &&
         (std::string(argv[first_arg]) == "-q" || std::string(argv[first_arg]) == "--quiet"))
    ++first_arg;
  if (first_arg < argc && argv[first_arg][0] != '-') {
    const std::string first = argv[first_arg];
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      found = found || sub->get_name() == first;
      known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      print_error("unknown subcommand '" + first + "' (the subcommands: " + known +
                  "; see spinroll --help)");
      return kUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kUsage;
  } catch (const std::exception& e) {
    print_error(e.what());
    return kFailure;
  }
  return exit_code;
}
