// How a figure or a report came out, for the command line to print: library code returns
// what went wrong (and what gnuplot said about a figure it did write) instead of printing.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "spinroll/io/error.hpp"

namespace spinroll::report {

/// The exit statuses of docs/formats.md section 5 an outcome stands for.
enum class Status : std::uint8_t {
  ok,            ///< 0
  failure,       ///< 1: a file could not be written, gnuplot failed
  usage,         ///< 2: an option does not fit the data (--zoom outside the log)
  invalid_data,  ///< 3: nothing to draw
};

struct Outcome {
  Status status{Status::ok};
  /// An input's error (the eval readers'), its status from its kind; printed before
  /// `errors`.
  std::optional<io::Error> error;
  /// What went wrong, one message each, in the order found.
  std::vector<std::string> errors;
  /// Notes about a result that was written: gnuplot's messages, one line each.
  std::vector<std::string> warnings;

  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }

  /// A failed outcome of one message.
  [[nodiscard]] static Outcome failed(std::string message, Status status = Status::failure) {
    Outcome o;
    o.status = status;
    o.errors.push_back(std::move(message));
    return o;
  }
  /// A failed outcome of an input's error.
  [[nodiscard]] static Outcome failed(io::Error e) {
    Outcome o;
    o.status = e.kind == io::Error::Kind::data ? Status::invalid_data : Status::failure;
    o.error = std::move(e);
    return o;
  }
};

}  // namespace spinroll::report
