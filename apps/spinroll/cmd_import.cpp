// spinroll import RAW -o LOG.csv --map MAP.toml [-v]: a logger's own CSV or fixed-size
// binary records into the sensor log of docs/formats.md section 2 (docs/import.md).
#include <cstdio>
#include <memory>
#include <string>

#include "common.hpp"
#include "spinroll/io/import.hpp"

namespace spinroll::cli {
namespace {

struct ImportOptions {
  std::string raw;
  std::string output;
  std::string map;
  bool verbose{false};
};

int run(const ImportOptions& o) {
  io::ImportMap map;
  if (auto e = io::load_import_map(o.map, map)) return report(*e);
  io::ImportSummary summary;
  const std::string comment = "spinroll import " + o.raw + " --map " + o.map;
  if (auto e = io::import_log(map, o.raw, o.output, comment, summary)) return report(*e);
  if (o.verbose)
    std::fprintf(stderr,
                 "spinroll: %zu rows over %.6g s; wrap-arounds: time counter %zu, encoder "
                 "counter %zu\n",
                 summary.rows, summary.duration_s, summary.time_wraps, summary.encoder_wraps);
  return kOk;
}

}  // namespace

void add_import(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "import", "Convert a logger's own CSV or binary records into a sensor log");
  cmd->add_option("RAW", o->raw, "The logger's file (CSV or fixed-size binary records)")
      ->required();
  cmd->add_option("-o,--output", o->output, "Sensor log to write (CSV)")->required();
  cmd->add_option("--map", o->map, "Map of fields, scales, ticks and wraps (TOML, docs/import.md)")
      ->required();
  cmd->add_flag("-v,--verbose", o->verbose, "Print the row count and the counter wrap-arounds");
  cmd->callback([o, &exit_code] { exit_code = run(*o); });
}

}  // namespace spinroll::cli
