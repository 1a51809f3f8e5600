// Helpers of the `spinroll import` tests (tests/import/, docs/import.md): numbers as text,
// binary fields written in either byte order, a map loaded and a raw file read row by row,
// a sensor log read back through the contract reader, and the small CSV and binary maps
// that the error and command-line tests share.
#pragma once

#include <gtest/gtest.h>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/io/import.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::test::import {

using io::Channel;
inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDeg = kPi / 180.0;

// ---------------------------------------------------------------------------------------
// Helpers

inline std::string shortest(double v) {
  std::string s;
  io::append_shortest(s, v);
  return s;
}

/// `v` with `decimals` decimals (printf %.*f).
inline std::string fmt(double v, int decimals) {
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return std::string(buf, static_cast<std::size_t>(n));
}

inline std::string integer(long long v) {
  return std::to_string(v);
}

/// Writes `bits`' low `n` bytes at `at`, in the given byte order.
inline void put(std::string& rec, std::size_t at, std::uint64_t bits, std::size_t n, bool big) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t shift = 8 * (big ? n - 1 - i : i);
    rec[at + i] = static_cast<char>((bits >> shift) & 0xffu);
  }
}
inline void put_int(std::string& rec, std::size_t at, long long v, std::size_t n,
                    bool big = false) {
  put(rec, at, static_cast<std::uint64_t>(v), n, big);
}
inline void put_f32(std::string& rec, std::size_t at, float v, bool big) {
  put(rec, at, std::bit_cast<std::uint32_t>(v), 4, big);
}
inline void put_f64(std::string& rec, std::size_t at, double v, bool big) {
  put(rec, at, std::bit_cast<std::uint64_t>(v), 8, big);
}

inline io::ImportMap load_map(const std::string& path) {
  io::ImportMap map;
  const auto e = io::load_import_map(path, map);
  EXPECT_FALSE(e) << (e ? e->to_string() : "");
  return map;
}

struct Imported {
  std::vector<io::LogRow> rows;
  std::optional<io::Error> error;
  std::size_t time_wraps{0};
  std::size_t encoder_wraps{0};
};

/// Every row the reader gives, or its error.
inline Imported read_all(const io::ImportMap& map, const std::string& raw) {
  Imported out;
  io::ImportReader reader;
  if (auto e = reader.open(raw, map)) {
    out.error = e;
    return out;
  }
  io::LogRow row;
  for (;;) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) {
      out.error = reader.error();
      break;
    }
    if (s == io::ReadStatus::end) break;
    out.rows.push_back(row);
  }
  out.time_wraps = reader.time_wraps();
  out.encoder_wraps = reader.encoder_wraps();
  return out;
}

/// A map and a raw file written into `dir`, imported; the error when there is one.
inline Imported import_text(const TempDir& dir, const std::string& map_text, const std::string& raw,
                            const std::string& raw_name = "raw.csv") {
  write_file(dir.file("map.toml"), map_text);
  write_file(dir.file(raw_name), raw);
  io::ImportMap map;
  if (auto e = io::load_import_map(dir.file("map.toml"), map)) {
    Imported out;
    out.error = e;
    return out;
  }
  return read_all(map, dir.file(raw_name));
}

/// A sensor log as the contract reader sees it.
inline std::vector<io::LogRow> read_log(const std::string& path) {
  io::SensorLogReader reader;
  std::vector<io::LogRow> rows;
  if (auto e = reader.open(path)) {
    ADD_FAILURE() << e->to_string();
    return rows;
  }
  io::LogRow row;
  for (;;) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) ADD_FAILURE() << reader.error().to_string();
    if (s != io::ReadStatus::row) break;
    rows.push_back(row);
  }
  EXPECT_TRUE(reader.unknown_columns().empty());
  return rows;
}

inline constexpr std::uint64_t kTwo32 = std::uint64_t{1} << 32;

inline const char* const kCsvMap = R"([input]
format = "csv"
comment = "#"
[time]
field = "tick"
tick_rate_hz = 1e6
[gyro_x]
field = "gz"
scale = 0.0174532925199432958
)";

inline const char* const kBinaryMap = R"([input]
format = "binary"
record_size = 12
header_bytes = 4
[time]
byte_offset = 0
type = "u32"
tick_rate_hz = 1000
[gyro_x]
byte_offset = 4
type = "f64"
)";

inline std::string binary_records(std::size_t n) {
  std::string raw = "HDR1";
  for (std::size_t k = 0; k < n; ++k) {
    std::string rec(12, '\0');
    put_int(rec, 0, static_cast<long long>(10 * k), 4);
    put_f64(rec, 4, 0.5 * static_cast<double>(k), false);
    raw += rec;
  }
  return raw;
}

}  // namespace spinroll::test::import
