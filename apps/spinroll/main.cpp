// spinroll: roll angle of fast-rotating objects. The command line (docs/formats.md section 5).
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "common.hpp"

namespace spinroll::cli {

int report(const io::Error& error) {
  std::cerr << "spinroll: " << error.to_string() << '\n';
  return error.kind == io::Error::Kind::data ? kInvalidData : kFailure;
}
void print_error(const std::string& message) { std::cerr << "spinroll: " << message << '\n'; }
void print_warning(const std::string& message) {
  std::cerr << "spinroll: warning: " << message << '\n';
}

}  // namespace spinroll::cli

int main(int argc, char** argv) {
  using namespace spinroll::cli;
  CLI::App app{
      "spinroll: roll angle of fast-rotating objects from a spin-axis gyro corrected by a\n"
      "magnetometer, light sensors and accelerometers (error-state Kalman filter)."};
  app.set_version_flag("--version", std::string("spinroll ") + SPINROLL_VERSION);
  app.require_subcommand(1);
  int exit_code = kOk;
  add_simulate(app, exit_code);
  add_estimate(app, exit_code);
  add_calibrate(app, exit_code);
  add_evaluate(app, exit_code);
  add_plot(app, exit_code);
  add_import(app, exit_code);
  add_report(app, exit_code);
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
