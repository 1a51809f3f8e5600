#include "spinroll/io/estimate_reader.hpp"

#include "spinroll/core/angle.hpp"
#include "spinroll/io/number_format.hpp"

namespace spinroll::io {
namespace {
std::string seconds(double t_s) {
  std::string s;
  append_shortest(s, t_s);
  return s;
}
}  // namespace

std::optional<Error> EstimateReader::open(const std::string& path, const Options& options) {
  if (auto e = csv_.open(path)) return e;
  options_ = options;
  const bool parse = !options.times_only;
  const auto column = [&](const char* name, bool selected) -> std::optional<std::size_t> {
    const auto c = csv_.find(name);
    if (c && selected) csv_.select(*c);
    return c;
  };
  t_ = column("t", true);
  const char* first = options.unwrapped ? "roll_unwrapped" : "roll";
  const char* second = options.unwrapped ? "roll" : "roll_unwrapped";
  roll_ = column(first, parse);
  roll_is_unwrapped_ = options.unwrapped;
  if (!roll_) {
    roll_ = column(second, parse);
    roll_is_unwrapped_ = !options.unwrapped;
  }
  sigma_ = column("roll_sigma", parse);
  bias_ = column("gyro_bias", parse);
  scale_ = column("gyro_scale_error", parse);
  if (!t_ || !roll_) {
    Error e;
    e.file = path;
    e.line = csv_.line();
    e.column = 1;
    e.message = "not an estimate file: it needs the columns 't' and 'roll' (or 'roll_unwrapped')";
    return e;
  }
  return std::nullopt;
}

bool EstimateReader::next(EstimateSample& s, std::optional<Error>& error) {
  const ReadStatus st = csv_.next();
  if (st == ReadStatus::error) {
    error = csv_.error();
    return false;
  }
  if (st == ReadStatus::end) {
    if (rows_ == 0) {
      Error e;
      e.file = csv_.path();
      e.line = csv_.line() + 1;
      e.column = 1;
      e.message = "the estimate has no data rows";
      error = e;
    }
    return false;
  }
  if (!csv_.present(*t_)) {
    error = csv_.error_at(*t_, "empty cell in an estimate row");
    return false;
  }
  s.t_s = csv_.value(*t_);
  if (last_t_ && !(s.t_s > *last_t_)) {
    error = csv_.error_at(*t_, "time stamp " + seconds(s.t_s) + " s is not after the previous one (" +
                                   seconds(*last_t_) + " s)");
    return false;
  }
  last_t_ = s.t_s;
  ++rows_;
  if (options_.times_only) return true;
  if (!csv_.present(*roll_)) {
    error = csv_.error_at(*roll_, "empty cell in an estimate row");
    return false;
  }
  const double roll = csv_.value(*roll_);
  // A wrapped roll where a continuous one was asked for is the best there is; a continuous
  // one where a wrapped one was asked for is wrapped.
  s.roll_rad = (!options_.unwrapped && roll_is_unwrapped_) ? wrap_pi(roll) : roll;
  const auto optional = [&](const std::optional<std::size_t>& c) -> std::optional<double> {
    if (c && csv_.present(*c)) return csv_.value(*c);
    return std::nullopt;
  };
  s.sigma_rad = optional(sigma_);
  s.bias_rad_s = optional(bias_);
  s.scale_error = optional(scale_);
  return true;
}

Error EstimateReader::error_here(const std::string& message) const { return csv_.error_at(*t_, message); }

}  // namespace spinroll::io
