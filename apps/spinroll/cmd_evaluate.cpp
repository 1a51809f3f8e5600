// spinroll evaluate EST.csv --truth LOG.csv [--json] [--settle S]
#include <cstdio>

#include "common.hpp"
#include "spinroll/eval/evaluate.hpp"

namespace spinroll::cli {
namespace {

struct EvaluateOptions {
  std::string estimate;
  std::string truth;
  bool json{false};
  eval::EvaluationOptions eval;
};

void print_json(const eval::Evaluation& r) {
  std::printf("{\"reference\": \"%s\", \"settle_s\": %.17g, \"samples\": %zu, ", r.reference.c_str(),
              r.settle_s, r.samples);
  std::printf("\"offset_deg\": %.17g, \"rms_deg\": %.17g, \"max_deg\": %.17g, ", r.offset_deg,
              r.rms_deg, r.max_deg);
  std::printf("\"raw_rms_deg\": %.17g, \"raw_max_deg\": %.17g", r.raw_rms_deg, r.raw_max_deg);
  const auto opt = [](const char* key, const std::optional<double>& v) {
    if (v) std::printf(", \"%s\": %.17g", key, *v);
  };
  opt("gyro_bias_error", r.gyro_bias_error);
  opt("gyro_scale_error_error", r.gyro_scale_error_error);
  opt("final_gyro_bias", r.final_gyro_bias);
  opt("final_gyro_scale_error", r.final_gyro_scale_error);
  opt("roll_nees_mean", r.roll_nees_mean);
  opt("edge_uncertainty_deg", r.edge_uncertainty_deg);
  if (r.reference == "encoder") std::printf(", \"encoder_anomalies\": %zu", r.encoder_anomalies);
  std::printf("}\n");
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
  if (r.edge_uncertainty_deg)
    std::printf("edge uncertainty     %.4f deg, %zu encoder anomalies\n", *r.edge_uncertainty_deg,
                r.encoder_anomalies);
}

}  // namespace

void add_evaluate(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<EvaluateOptions>();
  CLI::App* cmd = app.add_subcommand("evaluate", "Score an estimate against the truth or the encoder");
  cmd->add_option("ESTIMATE", o->estimate, "Estimate (CSV) written by spinroll estimate")->required();
  cmd->add_option("--truth", o->truth, "The sensor log: roll_true when simulated, else encoder")
      ->required();
  cmd->add_flag("--json", o->json, "Print one JSON object (CONTRACT.md section 5)");
  cmd->add_option("--settle", o->eval.settle_s, "Seconds from the first time stamp not scored")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--counts-per-rev", o->eval.encoder_counts_per_rev, "Encoder counts per revolution")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([o, &exit_code] {
    eval::Evaluation r;
    if (auto e = eval::evaluate(o->estimate, o->truth, o->eval, r)) {
      exit_code = report(*e);
      return;
    }
    if (o->json)
      print_json(r);
    else
      print_text(r);
    exit_code = kOk;
  });
}

}  // namespace spinroll::cli
