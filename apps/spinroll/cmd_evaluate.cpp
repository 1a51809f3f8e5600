// spinroll evaluate EST.csv --truth LOG.csv [--json] [--settle S]
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "common.hpp"
#include "files.hpp"
#include "json.hpp"
#include "spinroll/eval/evaluate.hpp"
#include "spinroll/io/number_text.hpp"

namespace spinroll::cli {
namespace {

struct EvaluateOptions {
  std::vector<std::string> estimates;
  std::vector<std::string> labels;
  std::string truth;
  bool json{false};
  eval::EvaluationOptions eval;
};

void print_json(const eval::Evaluation& r, const std::string* estimate) {
  JsonObject o;
  if (estimate) o.string("estimate", *estimate);
  add_evaluation(o, r);
  std::printf("%s\n", o.str().c_str());
}

/// One line per estimate, for comparing sources on the same log.
void print_table(const std::vector<std::string>& labels, const std::vector<eval::Evaluation>& rs) {
  std::size_t w = 6;
  for (const auto& l : labels) w = std::max(w, l.size());
  const int iw = static_cast<int>(w);
  std::printf("%-*s  %12s  %12s  %12s  %14s  %14s\n", iw, "source", "rms [deg]", "max [deg]",
              "offset [deg]", "bias err", "scale err");
  for (std::size_t i = 0; i < rs.size(); ++i) {
    const auto& r = rs[i];
    const std::string bias = r.gyro_bias_error ? io::exponent_text(*r.gyro_bias_error, 2) : "-";
    const std::string scale =
        r.gyro_scale_error_error ? io::exponent_text(*r.gyro_scale_error_error, 2) : "-";
    std::printf("%-*s  %12.4f  %12.4f  %12.4f  %14s  %14s\n", iw, labels[i].c_str(), r.rms_deg,
                r.max_deg, r.offset_deg, bias.c_str(), scale.c_str());
  }
}

void print_text(const eval::Evaluation& r) {
  std::printf("reference            %s (%zu %s after %.3g s)\n", r.reference.c_str(), r.samples,
              r.reference == "truth" ? "rows" : "edges", r.settle_s);
  std::printf("roll error offset    %.6f deg\n", r.offset_deg);
  std::printf("roll error rms / max %.6f / %.6f deg (offset removed)\n", r.rms_deg, r.max_deg);
  std::printf("raw rms / max        %.6f / %.6f deg\n", r.raw_rms_deg, r.raw_max_deg);
  if (r.gyro_bias_error)
    std::printf("gyro bias error      %.6g rad/s (estimate %.6g)\n", *r.gyro_bias_error,
                *r.final_gyro_bias);
  if (r.gyro_scale_error_error)
    std::printf("scale-factor error   %.6g (estimate %.6g)\n", *r.gyro_scale_error_error,
                *r.final_gyro_scale_error);
  if (r.roll_nees_mean) std::printf("roll NEES mean       %.3f\n", *r.roll_nees_mean);
  if (r.reference == "encoder") {
    if (r.edge_uncertainty_deg && *r.edge_uncertainty_deg > 0.0)
      std::printf("edge uncertainty     %.4f deg (sampled edges: half the interval between rows)\n",
                  *r.edge_uncertainty_deg);
    if (r.edge_jitter_s) std::printf("edge-time jitter     %.3g s\n", *r.edge_jitter_s);
    std::printf(
        "encoder anomalies    %zu missed and %zu doubled counts (corrected), %zu edge rows lost, "
        "%zu changes of several counts not scored\n",
        r.encoder_missed, r.encoder_doubled, r.encoder_lost_rows, r.encoder_unscored);
  }
}

}  // namespace

void add_evaluation(JsonObject& o, const eval::Evaluation& r) {
  o.string("reference", r.reference).number("settle_s", r.settle_s).count("samples", r.samples);
  o.number("offset_deg", r.offset_deg).number("rms_deg", r.rms_deg).number("max_deg", r.max_deg);
  o.number("raw_rms_deg", r.raw_rms_deg).number("raw_max_deg", r.raw_max_deg);
  if (r.shorter_than_settle) o.boolean("shorter_than_settle", true);
  o.number("gyro_bias_error", r.gyro_bias_error);
  o.number("gyro_scale_error_error", r.gyro_scale_error_error);
  o.number("final_gyro_bias", r.final_gyro_bias);
  o.number("final_gyro_scale_error", r.final_gyro_scale_error);
  o.number("roll_nees_mean", r.roll_nees_mean);
  o.number("edge_uncertainty_deg", r.edge_uncertainty_deg);
  if (r.reference == "encoder") {
    o.count("encoder_anomalies", r.encoder_anomalies).count("encoder_missed", r.encoder_missed);
    o.count("encoder_doubled", r.encoder_doubled).count("encoder_unscored", r.encoder_unscored);
    o.count("encoder_lost_rows", r.encoder_lost_rows);
    o.number("edge_jitter_s", r.edge_jitter_s);
  }
}

void add_evaluate(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<EvaluateOptions>();
  CLI::App* cmd =
      app.add_subcommand("evaluate", "Score an estimate against the truth or the encoder");
  cmd->add_option("ESTIMATE", o->estimates,
                  "Estimate (CSV) written by spinroll estimate; several give a comparison table")
      ->required();
  cmd->add_option("--label", o->labels, "Name of each estimate in the table (in order)");
  cmd->add_option("--truth", o->truth, "The sensor log: roll_true when simulated, else encoder")
      ->required();
  cmd->add_flag("--json", o->json, "Print one JSON object (docs/formats.md section 5)");
  cmd->add_option("--settle", o->eval.settle_s, "Seconds from the first time stamp not scored")
      ->check(finite_number())
      ->check(non_negative())
      ->capture_default_str();
  cmd->add_option("--reference", o->eval.reference,
                  "What to score against: auto (roll_true when the log has it, else the encoder), "
                  "truth, encoder")
      ->check(CLI::IsMember({"auto", "truth", "encoder"}))
      ->capture_default_str();
  cmd->add_option("--counts-per-rev", o->eval.encoder_counts_per_rev,
                  "Encoder counts per revolution")
      ->check(CLI::Range(1, 1000000000))
      ->capture_default_str();
  cmd->callback([o, &exit_code] {
    if (!o->labels.empty() && o->labels.size() != o->estimates.size()) {
      print_error("evaluate: " + std::to_string(o->labels.size()) + " labels for " +
                  std::to_string(o->estimates.size()) + " estimates");
      exit_code = kUsage;
      return;
    }
    std::vector<std::string> inputs = o->estimates;
    inputs.push_back(o->truth);
    if (const int status = check_files(inputs, {}); status != kOk) {
      exit_code = status;
      return;
    }
    // The log is read once per estimate and twice for each: standard input is copied once.
    std::vector<std::string> estimates = o->estimates;
    std::string truth = o->truth;
    std::vector<std::string*> reread{&truth};
    for (auto& e : estimates) reread.push_back(&e);
    if (const int status = copy_stdin(reread); status != kOk) {
      exit_code = status;
      return;
    }
    std::vector<eval::Evaluation> results;
    for (const auto& est : estimates) {
      eval::Evaluation r;
      if (auto e = eval::evaluate(est, truth, o->eval, r)) {
        exit_code = report(*e);
        return;
      }
      if (r.shorter_than_settle)
        print_warning(est + ": the run is shorter than the settling time of " +
                      io::significant_text(o->eval.settle_s, 6) + " s: every " +
                      (r.reference == "truth" ? "row" : "encoder edge") + " is scored");
      results.push_back(r);
    }
    const bool single = results.size() == 1;
    if (o->json) {
      for (std::size_t i = 0; i < results.size(); ++i)
        print_json(results[i], single ? nullptr : &o->estimates[i]);
    } else if (single) {
      print_text(results.front());
    } else {
      print_table(o->labels.empty() ? o->estimates : o->labels, results);
    }
    exit_code = kOk;
  });
}

}  // namespace spinroll::cli
