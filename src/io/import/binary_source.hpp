// Internal: the records of a logger's binary file (docs/import.md): a header of
// input.header_bytes, then fixed-size records whose fields are integers or IEEE floats
// in the map's byte order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "io/import/record.hpp"

namespace spinroll::io::detail {

class BinarySource {
 public:
  /// `in`, `map` and `error` must outlive the source; `path` names the file in messages.
  BinarySource(std::istream& in, const std::string& path, const ImportMap& map, Error& error)
      : in_(in), path_(path), map_(map), error_(error), record_(map.record_size, 0) {}

  /// The next record's raw values, one per slot (record.hpp); skips the header first.
  /// `any_rows`: a record was read before (at the end of a file without any, the end is
  /// an error).
  [[nodiscard]] ReadStatus next(bool any_rows, std::vector<RawValue>& raw);
  /// An error at the current record, naming the field of `slot`.
  ReadStatus fail_slot(std::size_t slot, const std::string& message);

 private:
  [[nodiscard]] std::string record_position() const;

  std::istream& in_;
  const std::string& path_;
  const ImportMap& map_;
  Error& error_;

  std::vector<unsigned char> record_;
  std::uint64_t record_index_{0};
  std::uint64_t record_offset_{0};  // byte offset of the current record in the file
  bool header_skipped_{false};
};

}  // namespace spinroll::io::detail
