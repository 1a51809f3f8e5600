// A whole file read into memory, up to a bound: what every reader of a small file (a TOML
// configuration, scenario, campaign or import map) uses, so that /dev/zero, a FIFO that
// never ends or a log given by mistake fails after `max_bytes` instead of filling the memory.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "spinroll/io/error.hpp"

namespace spinroll::io {

/// The bound of a TOML file (configuration, scenario, campaign, import map).
inline constexpr std::size_t kMaxTomlBytes = std::size_t{16} << 20;

/// Reads the file at `path` ("-": standard input) into `out`. An io error when it cannot be
/// opened or read; a data error naming `what` when it holds more than `max_bytes`.
[[nodiscard]] std::optional<Error> read_bounded(const std::string& path, std::size_t max_bytes,
                                                const std::string& what, std::string& out);

}  // namespace spinroll::io
