// Internal to the import (include/spinroll/io/import.hpp): what the map loader, the record
// sources (csv_source, binary_source) and the import driver share.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <utility>

#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/error.hpp"
#include "spinroll/io/import.hpp"

namespace spinroll::io::detail {

/// Counters are held in doubles: exact up to 2^53, so a modulus of at most 2^52 leaves
/// room for the unwrapped count.
constexpr int kMaxWrapBits = 52;
constexpr double kMaxWrap = 4503599627370496.0;  // 2^52

[[nodiscard]] inline bool is_whole(double v) noexcept {
  return std::isfinite(v) && v == std::floor(v);
}

/// One raw value of a record: absent (an empty CSV cell) or a number (NaN included).
struct RawValue {
  bool present{false};
  double v{0.0};
};

/// The raw field of a record's value `slot`: slot 0 is the time stamp, slot i > 0 the
/// map's column i - 1.
[[nodiscard]] inline const RawField& slot_field(const ImportMap& map, std::size_t slot) {
  return slot == 0 ? map.time.field : map.columns[slot - 1].field;
}

/// Sets `error` to an error of the raw file `path` (no position).
inline ReadStatus fail_file(Error& error, const std::string& path, std::string message,
                            Error::Kind kind = Error::Kind::data) {
  error = Error{};
  error.kind = kind;
  error.file = path;
  error.message = std::move(message);
  return ReadStatus::error;
}

}  // namespace spinroll::io::detail
