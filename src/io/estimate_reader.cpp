#include "spinroll/io/estimate_reader.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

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

std::optional<std::size_t> EstimateReader::column(const char* name, bool selected) {
  if (binary_) return binary_->find(name);
  const auto c = csv_.find(name);
  if (c && selected) csv_.select(*c);
  return c;
}

bool EstimateReader::present(std::size_t column) const noexcept {
  return binary_ ? !std::isnan(binary_->value(column)) : csv_.present(column);
}

double EstimateReader::value(std::size_t column) const noexcept {
  return binary_ ? binary_->value(column) : csv_.value(column);
}

Error EstimateReader::error_at(std::size_t column, const std::string& message) const {
  return binary_ ? binary_->error_at(column, message) : csv_.error_at(column, message);
}

std::optional<Error> EstimateReader::open(const std::string& path, const Options& options) {
  // The first bytes tell a binary estimate from a CSV one; either reader takes them over.
  int fd = -1;
  if (auto e = open_input(path, fd)) return e;
  char magic[kBinaryEstimateMagic.size()];
  std::size_t got = 0;
  while (got < sizeof magic) {
    const ssize_t n = ::read(fd, magic + got, sizeof magic - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      Error e;
      e.kind = Error::Kind::io;
      e.file = path;
      e.message = std::string("read error: ") + std::strerror(errno);
      ::close(fd);
      return e;
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  const std::string_view start(magic, got);
  if (start == kBinaryEstimateMagic) {
    binary_ = std::make_unique<BinaryEstimateReader>();
    if (auto e = binary_->open(fd, input_name(path), start)) return e;
  } else if (auto e = csv_.open(fd, input_name(path), start)) {
    return e;
  }
  options_ = options;
  const bool parse = !options.times_only;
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
  // The health is a word in CSV (read from the cell's text), a code in binary.
  health_ = binary_ ? column("health", parse) : csv_.find("health");
  if (health_ && !binary_ && parse) csv_.select_text(*health_);
  if (!t_ || !roll_) {
    Error e;
    e.file = path;
    e.line = binary_ ? 0 : csv_.line();
    e.column = 1;
    e.message = "not an estimate file: it needs the columns 't' and 'roll' (or 'roll_unwrapped')";
    return e;
  }
  return std::nullopt;
}

bool EstimateReader::next(EstimateSample& s, std::optional<Error>& error) {
  if (binary_) {
    if (!binary_->next(error)) {
      if (!error && rows_ == 0) {
        Error e;
        e.file = binary_->name();
        e.message = "the estimate has no data records";
        error = e;
      }
      return false;
    }
  } else {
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
  }
  if (!present(*t_)) {
    error = error_at(*t_, "empty cell in an estimate row");
    return false;
  }
  s.t_s = value(*t_);
  if (last_t_ && !(s.t_s > *last_t_)) {
    error = error_at(*t_, "time stamp " + seconds(s.t_s) + " s is not after the previous one (" +
                              seconds(*last_t_) + " s)");
    return false;
  }
  last_t_ = s.t_s;
  ++rows_;
  if (options_.times_only) return true;
  if (!present(*roll_)) {
    error = error_at(*roll_, "empty cell in an estimate row");
    return false;
  }
  const double roll = value(*roll_);
  // The roll column as written (wrapped or continuous) must hold a roll.
  if (roll_is_unwrapped_ ? !(std::fabs(roll) <= kMaxUnwrappedRollRad)
                         : !(std::fabs(roll) <= kPi<double> * (1.0 + 1e-12))) {
    error = error_at(*roll_, roll_is_unwrapped_
                                 ? "roll_unwrapped " + seconds(roll) + " rad is beyond " +
                                       seconds(kMaxUnwrappedRollRad) + " rad"
                                 : "roll " + seconds(roll) + " rad is outside [-pi, pi]");
    return false;
  }
  // A wrapped roll where a continuous one was asked for is the best there is; a continuous
  // one where a wrapped one was asked for is wrapped.
  s.roll_rad = (!options_.unwrapped && roll_is_unwrapped_) ? wrap_pi(roll) : roll;
  const auto optional = [&](const std::optional<std::size_t>& c) -> std::optional<double> {
    if (c && present(*c)) return value(*c);
    return std::nullopt;
  };
  s.sigma_rad = optional(sigma_);
  if (s.sigma_rad && !(*s.sigma_rad >= 0.0 && std::isfinite(*s.sigma_rad))) {
    error = error_at(*sigma_, "roll_sigma " + seconds(*s.sigma_rad) +
                                  " rad is not a finite, non-negative number");
    return false;
  }
  s.bias_rad_s = optional(bias_);
  s.scale_error = optional(scale_);
  s.health.reset();
  if (health_) {
    if (binary_) {
      if (present(*health_)) {
        const double code = value(*health_);
        if (!(code >= 0.0 && code < static_cast<double>(kHealthStates))) {
          error = error_at(*health_, "health code " + seconds(code) + " is not 0 to 3");
          return false;
        }
        s.health = static_cast<Health>(static_cast<int>(code));
      }
    } else if (const std::string_view word = csv_.text(*health_); !word.empty()) {
      s.health = health_from_string(word);
      if (!s.health) {
        error = error_at(*health_, "health '" + std::string(word) +
                                       "' is not ok, coasting, inconsistent or lost");
        return false;
      }
    }
  }
  return true;
}

Error EstimateReader::error_here(const std::string& message) const {
  return error_at(*t_, message);
}

}  // namespace spinroll::io
