// The one JSON writer of the command line's --json outputs (evaluate, estimate, calibrate,
// report; docs/formats.md section 5): an object's keys in the order they are added, on one
// line. Numbers with 17 significant digits (they read back exactly), a value that is not
// finite as null, strings escaped (io::json_quoted).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/calibration/ellipse_fit.hpp"
#include "spinroll/eval/evaluate.hpp"

namespace spinroll::cli {

class JsonObject {
 public:
  JsonObject& number(std::string_view key, double v);
  /// The key only when `v` holds a value.
  JsonObject& number(std::string_view key, const std::optional<double>& v);
  JsonObject& count(std::string_view key, std::uint64_t v);
  JsonObject& boolean(std::string_view key, bool v);
  JsonObject& string(std::string_view key, std::string_view v);
  JsonObject& numbers(std::string_view key, const std::vector<double>& v);
  JsonObject& object(std::string_view key, const JsonObject& v);
  JsonObject& objects(std::string_view key, const std::vector<JsonObject>& v);
  JsonObject& null(std::string_view key);

  /// "{"key": value, ...}".
  [[nodiscard]] std::string str() const { return "{" + body_ + "}"; }

 private:
  JsonObject& raw(std::string_view key, std::string_view value);
  std::string body_;
};

/// The keys of `spinroll evaluate --json` (docs/formats.md section 5.2), in their order.
void add_evaluation(JsonObject& o, const eval::Evaluation& r);

/// A magnetometer calibration picture (docs/formats.md section 5.5): the fitted
/// calibration when there is one (else `failure`), its adequacy verdict and figures.
void add_calibration(JsonObject& o, const CalibrationPicture& p);

/// A JSON number: 17 significant digits, null when not finite.
[[nodiscard]] std::string json_number(double v);

}  // namespace spinroll::cli
