// See json.hpp.
#include "json.hpp"

#include <cmath>
#include <cstdio>

#include "spinroll/io/number_format.hpp"

namespace spinroll::cli {

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

JsonObject& JsonObject::raw(std::string_view key, std::string_view value) {
  if (!body_.empty()) body_ += ", ";
  body_ += io::json_quoted(key);
  body_ += ": ";
  body_ += value;
  return *this;
}

JsonObject& JsonObject::number(std::string_view key, double v) {
  return raw(key, json_number(v));
}

JsonObject& JsonObject::number(std::string_view key, const std::optional<double>& v) {
  return v ? number(key, *v) : *this;
}

JsonObject& JsonObject::count(std::string_view key, std::uint64_t v) {
  return raw(key, std::to_string(v));
}

JsonObject& JsonObject::boolean(std::string_view key, bool v) {
  return raw(key, v ? "true" : "false");
}

JsonObject& JsonObject::string(std::string_view key, std::string_view v) {
  return raw(key, io::json_quoted(v));
}

JsonObject& JsonObject::numbers(std::string_view key, const std::vector<double>& v) {
  std::string a = "[";
  for (std::size_t i = 0; i < v.size(); ++i) a += (i ? ", " : "") + json_number(v[i]);
  return raw(key, a + "]");
}

JsonObject& JsonObject::object(std::string_view key, const JsonObject& v) {
  return raw(key, v.str());
}

JsonObject& JsonObject::objects(std::string_view key, const std::vector<JsonObject>& v) {
  std::string a = "[";
  for (std::size_t i = 0; i < v.size(); ++i) a += (i ? ", " : "") + v[i].str();
  return raw(key, a + "]");
}

JsonObject& JsonObject::null(std::string_view key) {
  return raw(key, "null");
}

void add_calibration(JsonObject& o, const CalibrationPicture& p) {
  o.count("fitted_samples", p.samples);
  if (p.calibration) {
    const EllipseCalibration& c = *p.calibration;
    o.numbers("offset", {c.offset[0], c.offset[1]});
    o.numbers("soft_iron", {c.soft_iron[0], c.soft_iron[1], c.soft_iron[2], c.soft_iron[3]});
    o.number("semi_major", c.semi_major).number("semi_minor", c.semi_minor);
    o.number("axis_ratio", c.axis_ratio()).number("tilt_deg", c.tilt_deg);
    o.number("field_strength", c.field_strength());
  } else if (p.failure) {
    o.string("failure", to_string(*p.failure));
  }
  const MagAdequacy& a = p.adequacy;
  o.string("verdict", to_string(a.verdict)).number("score", a.score).string("reason", a.reason);
  o.number("radius_rms", a.radius_rms).number("noise_radius_rms", a.noise_radius_rms);
  o.number("coverage", a.coverage);
  o.number("strength_ratio", a.strength_ratio);
}

}  // namespace spinroll::cli
