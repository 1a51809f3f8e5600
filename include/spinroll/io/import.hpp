// Import of a logger's own records into the sensor log of docs/formats.md section 2: a map
// file (TOML, docs/import.md) says which raw field (a CSV column, or a typed field of a
// fixed-size binary record) feeds which contract column, with which scale, offset and
// sign, how time-stamp ticks become seconds, and where counters wrap around.
//
// Every raw record becomes one log row or an error that names its position (file, line
// and column for CSV; file, record index and byte offset for binary): nothing is dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/error.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::io {

/// Types of binary record fields: unsigned and signed integers, IEEE floats.
enum class RawType : std::uint8_t { u8, i8, u16, i16, u32, i32, u64, i64, f32, f64 };

[[nodiscard]] std::string_view raw_type_name(RawType t) noexcept;
[[nodiscard]] std::optional<RawType> raw_type_from_name(std::string_view name) noexcept;
[[nodiscard]] std::size_t raw_type_size(RawType t) noexcept;
[[nodiscard]] constexpr bool is_signed_integer(RawType t) noexcept {
  return t == RawType::i8 || t == RawType::i16 || t == RawType::i32 || t == RawType::i64;
}
[[nodiscard]] constexpr bool is_float(RawType t) noexcept {
  return t == RawType::f32 || t == RawType::f64;
}

/// Where one raw value is: a CSV column (by header name or 1-based position) or a field
/// of a binary record (byte offset in the record and type).
struct RawField {
  std::string name;            ///< CSV: header name; empty when located by `column`
  std::size_t column{0};       ///< CSV: 1-based position; 0 when located by `name`
  std::size_t byte_offset{0};  ///< binary: first byte of the field in the record
  RawType type{RawType::f64};  ///< binary
  std::string map_key;         ///< "gyro_x", "time": the map section, for messages
  std::size_t map_line{0};     ///< line of that section in the map, for messages
};

/// A time stamp counter: t_s = (unwrapped_ticks - zero_ticks) / tick_rate_hz.
struct ImportTime {
  RawField field;
  double tick_rate_hz{1.0};
  /// The counter's modulus (2^bits): a tick below the previous one is one wrap-around.
  /// 0: no wrap, time stamps must increase.
  double wrap{0.0};
  /// The tick of t = 0 (on the unwrapped count, which starts at the first raw tick);
  /// absent: the first record is t = 0.
  std::optional<double> zero_ticks;
  /// A longer step between two records is an error (a backwards step read as a wrap).
  std::optional<double> max_step_s;
};

/// One contract column: value = (raw - offset) * scale.
struct ImportColumn {
  Channel channel{Channel::gyro_x};
  RawField field;
  double scale{1.0};
  double offset{0.0};
  std::optional<double> missing;  ///< a raw value that means "no sample" (an empty cell)
  bool missing_nan{false};        ///< NaN (binary float, CSV "nan") means "no sample"
  /// Encoder only: the raw counter's modulus; unwrapped to the nearest count (steps of
  /// less than half a wrap between two samples), before offset and scale. 0: no wrap.
  double wrap{0.0};
};

struct ImportMap {
  enum class Format { csv, binary };
  Format format{Format::csv};
  // CSV input
  char delimiter{','};
  bool header{true};          ///< the first line (after skip_lines and comments) names the columns
  std::string comment;        ///< lines starting with this (after blanks) are skipped; "" none
  std::size_t skip_lines{0};  ///< physical lines skipped before anything else (a preamble)
  // Binary input
  std::size_t record_size{0};
  bool big_endian{false};
  std::uint64_t header_bytes{0};  ///< bytes before the first record

  ImportTime time;
  std::vector<ImportColumn> columns;  ///< in the contract's column order, each at most once
  std::string path;                   ///< the map file, for messages

  /// The contract columns written after `t`, in order.
  [[nodiscard]] std::vector<Channel> channels() const;
  /// Cross-field checks (a map built in code rather than loaded); nullopt when valid.
  [[nodiscard]] std::optional<std::string> validate() const;
};

/// Reads a map file (docs/import.md). Unknown sections and keys, wrong types, values out
/// of range and fields outside the record are errors with the map's line.
[[nodiscard]] std::optional<Error> load_import_map(const std::string& path, ImportMap& map);

/// Reads raw records one at a time (constant memory) as sensor-log rows.
class ImportReader {
 public:
  ImportReader();
  ~ImportReader();
  ImportReader(const ImportReader&) = delete;
  ImportReader& operator=(const ImportReader&) = delete;

  /// Opens `raw_path`; for CSV reads up to the header and finds the mapped columns.
  /// `map` must outlive the reader.
  [[nodiscard]] std::optional<Error> open(const std::string& raw_path, const ImportMap& map);
  /// The next record as a row (only the mapped channels are set). A file without any
  /// record is an error.
  [[nodiscard]] ReadStatus next(LogRow& row);
  [[nodiscard]] const Error& error() const noexcept;

  [[nodiscard]] std::size_t rows_read() const noexcept;
  /// The first record's raw tick (where the unwrapped count starts).
  [[nodiscard]] double first_tick() const noexcept;
  /// Wrap-arounds of the time counter and of the encoder counter so far.
  [[nodiscard]] std::size_t time_wraps() const noexcept;
  [[nodiscard]] std::size_t encoder_wraps() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ImportSummary {
  std::size_t rows{0};
  double duration_s{0.0};  ///< last time stamp minus the first
  std::size_t time_wraps{0};
  std::size_t encoder_wraps{0};
};

/// Imports `raw_path` into the sensor log `output_path`: `# comment` lines (one per line
/// of `comment`, none when empty), the header `t,<map.channels()>`, one row per record.
/// Numbers are written in shortest round-trip form (the encoder as an integer). The
/// output appears only when complete (AtomicFile): on error no file is left behind and an
/// existing file of that name is untouched.
[[nodiscard]] std::optional<Error> import_log(const ImportMap& map, const std::string& raw_path,
                                              const std::string& output_path,
                                              std::string_view comment, ImportSummary& summary);

/// Several raw files with one map, merged by time into one log: a logger that writes a
/// file per sensor, each with its own time column. The map's `[merge] files` names the
/// files in the order they are given; each file's map is a single-file map whose sections
/// carry the file's name, [imu.input], [imu.time], [imu.gyro_x] (docs/import.md).
struct MergedImportMap {
  std::vector<std::string> names;  ///< the files' names, in command-line order
  std::vector<ImportMap> files;    ///< each file's map; one unnamed map for a single file
  /// The merged log starts at t = 0 (the earliest record of any file); false: the files'
  /// own times (ticks from tick 0 when a file sets no zero_ticks).
  bool start_at_zero{true};
  std::string path;  ///< the map file, for messages

  [[nodiscard]] bool merged() const noexcept { return !names.empty(); }
  /// The contract columns of all files, in the contract's order.
  [[nodiscard]] std::vector<Channel> channels() const;
};

/// Reads a map file: a single-file map (one unnamed file) or a merged one ([merge]).
/// In a merged map a file's `[name.time] zero_ticks` defaults to 0, so that files stamped
/// by one clock stay aligned; a column mapped by two files is an error.
[[nodiscard]] std::optional<Error> load_import_maps(const std::string& path, MergedImportMap& maps);

/// Imports `raw_paths` (one per file of `maps`, in its order) into one log: the records of
/// all files in time order, records of equal time stamps on one row, the columns of all
/// files. Errors name the raw file and its position as import_log() does; the output
/// appears only when complete.
[[nodiscard]] std::optional<Error> import_merged_log(const MergedImportMap& maps,
                                                     const std::vector<std::string>& raw_paths,
                                                     const std::string& output_path,
                                                     std::string_view comment,
                                                     ImportSummary& summary);

}  // namespace spinroll::io
