// spinroll simulate SCENARIO.toml -o LOG.csv [--seed N]
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "batch_writer.hpp"
#include "common.hpp"
#include "files.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/log_writer.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll::cli {
namespace {

struct SimulateOptions {
  std::string scenario;
  std::string output;
  std::optional<std::uint64_t> seed;
};

}  // namespace

std::string default_wmm_file() {
  const std::string rel = "/wmm2025/WMM.COF";
  if (const char* env = std::getenv("SPINROLL_DATA_DIR")) return env + rel;
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "spinroll";
    if (std::filesystem::exists(installed / "wmm2025" / "WMM.COF", ec))
      return installed.string() + rel;
  }
  return std::string(SPINROLL_DATA_DIR) + rel;
}

namespace {

int run(const SimulateOptions& o) {
  if (const int status = check_files({o.scenario}, {o.output}); status != kOk) return status;
  sim::Scenario scenario;
  if (auto e = config::load_scenario(o.scenario, scenario)) return report(*e);
  const std::string wmm =
      scenario.magnetometer.field_source == sim::MagnetometerModel::FieldSource::wmm
          ? (scenario.magnetometer.wmm_file.empty() ? default_wmm_file()
                                                    : scenario.magnetometer.wmm_file)
          : std::string();
  if (const int status = check_files({o.scenario, wmm}, {o.output}); status != kOk) return status;
  const std::uint64_t seed = o.seed.value_or(scenario.seed);
  sim::ReferenceFields fields;
  if (auto e = sim::reference_fields(scenario, default_wmm_file(), fields)) return report(*e);
  sim::Simulator simulator(scenario, seed, fields);
  const auto columns = simulator.columns();

  io::AtomicFile file;
  if (auto e = file.open(o.output)) return report(*e);
  file.write("# spinroll simulate " + (o.scenario == "-" ? std::string(kStdinName) : o.scenario) +
             " seed " + std::to_string(seed) + "\n");
  io::append_log_header(file.buffer(), columns);
  {
    // The rows are formatted and written on a thread of their own while the next are made.
    BatchWriter<io::LogRow> writer([&file, &columns](const std::vector<io::LogRow>& rows) {
      for (const io::LogRow& r : rows) {
        io::append_log_row(file.buffer(), r, columns);
        file.written();
      }
    });
    io::LogRow row;
    while (simulator.next(row)) {
      // The scenario's limits keep every value finite; should one not be, nothing is written.
      bool finite = std::isfinite(row.t_s);
      for (const io::Channel c : columns) finite = finite && (!row.has(c) || std::isfinite(row[c]));
      if (!finite) {
        writer.finish();
        file.discard();
        print_error(display_name(o.scenario) +
                    ": the simulation produced a value that is not finite at t = " +
                    std::to_string(row.t_s) + " s; no log written");
        return kFailure;
      }
      writer.push(row);
    }
  }
  if (auto e = file.commit()) return report(*e);
  return kOk;
}

}  // namespace

void add_simulate(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate a scenario into a sensor log");
  cmd->add_option("SCENARIO", o->scenario, "Scenario (TOML, docs/scenario.md)")->required();
  cmd->add_option("-o,--output", o->output, "Sensor log to write (CSV)")->required();
  cmd->add_option("--seed", o->seed, "Noise seed (default: the scenario's own, or 0)")
      ->check(unsigned_integer());
  cmd->callback([o, &exit_code] { exit_code = run(*o); });
}

}  // namespace spinroll::cli
