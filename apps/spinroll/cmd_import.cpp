// spinroll import RAW [RAW2 ...] -o LOG.csv --map MAP.toml [-v]: a logger's own CSV or
// fixed-size binary records into the sensor log of docs/formats.md section 2 (docs/import.md);
// several files (one per sensor, each with its own time column) merged by time with a
// merged map.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "files.hpp"
#include "spinroll/io/import.hpp"

namespace spinroll::cli {
namespace {

struct ImportOptions {
  std::vector<std::string> raws;
  std::string output;
  std::string map;
  bool verbose{false};
};

int run(const ImportOptions& o) {
  std::vector<std::string> inputs = o.raws;
  inputs.push_back(o.map);
  if (const int status = check_files(inputs, {o.output}); status != kOk) return status;
  io::MergedImportMap maps;
  if (auto e = io::load_import_maps(o.map, maps)) return report(*e);
  if (maps.files.size() != o.raws.size()) {
    std::fprintf(stderr, "spinroll import: %s maps %zu file(s)%s, %zu given\n", o.map.c_str(),
                 maps.files.size(), maps.merged() ? " ([merge] files)" : "", o.raws.size());
    return kUsage;
  }
  io::ImportSummary summary;
  std::string comment = "spinroll import";
  for (const auto& raw : o.raws) comment += " " + raw;
  comment += " --map " + o.map;
  if (!maps.merged()) {
    if (auto e = io::import_log(maps.files.front(), o.raws.front(), o.output, comment, summary))
      return report(*e);
  } else if (auto e = io::import_merged_log(maps, o.raws, o.output, comment, summary)) {
    return report(*e);
  }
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
  cmd->add_option("RAW", o->raws,
                  "The logger's file (CSV or fixed-size binary records); several with a merged "
                  "map ([merge] files, in its order)")
      ->required();
  cmd->add_option("-o,--output", o->output, "Sensor log to write (CSV)")->required();
  cmd->add_option("--map", o->map, "Map of fields, scales, ticks and wraps (TOML, docs/import.md)")
      ->required();
  cmd->add_flag("-v,--verbose", o->verbose, "Print the row count and the counter wrap-arounds");
  cmd->callback([o, &exit_code] { exit_code = run(*o); });
}

}  // namespace spinroll::cli
