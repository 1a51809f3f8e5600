#include "io/import/binary_source.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstring>

namespace spinroll::io::detail {
namespace {

/// The value of a binary field: its bytes in the record's byte order, as a double.
double load_field(const unsigned char* p, RawType type, bool big_endian) noexcept {
  const std::size_t n = raw_type_size(type);
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < n; ++i) bits = (bits << 8) | p[big_endian ? i : n - 1 - i];
  switch (type) {
    case RawType::u8:
    case RawType::u16:
    case RawType::u32:
    case RawType::u64:
      return static_cast<double>(bits);
    case RawType::i8:
      return static_cast<double>(static_cast<std::int8_t>(static_cast<std::uint8_t>(bits)));
    case RawType::i16:
      return static_cast<double>(static_cast<std::int16_t>(static_cast<std::uint16_t>(bits)));
    case RawType::i32:
      return static_cast<double>(static_cast<std::int32_t>(static_cast<std::uint32_t>(bits)));
    case RawType::i64:
      return static_cast<double>(static_cast<std::int64_t>(bits));
    case RawType::f32:
      return static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(bits)));
    case RawType::f64:
      return std::bit_cast<double>(bits);
  }
  return 0.0;
}

}  // namespace

std::string BinarySource::record_position() const {
  return "record " + std::to_string(record_index_) + " (byte offset " +
         std::to_string(record_offset_) + ")";
}

ReadStatus BinarySource::fail_slot(std::size_t slot, const std::string& message) {
  const RawField& f = slot_field(map_, slot);
  return fail_file(error_, path_,
                   record_position() + ", " + f.map_key + " (" +
                       std::string(raw_type_name(f.type)) + " at record byte " +
                       std::to_string(f.byte_offset) + "): " + message);
}

ReadStatus BinarySource::next(bool any_rows, std::vector<RawValue>& raw) {
  if (!header_skipped_) {
    header_skipped_ = true;
    std::uint64_t left = map_.header_bytes;
    std::array<char, 4096> skip{};
    while (left > 0) {
      const auto n = static_cast<std::streamsize>(std::min<std::uint64_t>(left, skip.size()));
      in_.read(skip.data(), n);
      left -= static_cast<std::uint64_t>(in_.gcount());
      if (in_.gcount() < n) break;
    }
    if (in_.bad())
      return fail_file(error_, path_, std::string("read error: ") + std::strerror(errno),
                       Error::Kind::io);
    if (left > 0)
      return fail_file(error_, path_,
                       "the file (" + std::to_string(map_.header_bytes - left) +
                           " bytes) is shorter than its header (input.header_bytes = " +
                           std::to_string(map_.header_bytes) + ")");
    record_offset_ = map_.header_bytes;
  } else {
    record_offset_ += map_.record_size;
    ++record_index_;
  }
  in_.read(reinterpret_cast<char*>(record_.data()), static_cast<std::streamsize>(record_.size()));
  const auto got = static_cast<std::size_t>(in_.gcount());
  if (in_.bad())
    return fail_file(error_, path_, std::string("read error: ") + std::strerror(errno),
                     Error::Kind::io);
  if (got == 0) {
    if (any_rows) return ReadStatus::end;
    return fail_file(error_, path_,
                     "no records after the " + std::to_string(map_.header_bytes) + " header bytes");
  }
  if (got < record_.size())
    return fail_file(error_, path_,
                     record_position() + ": truncated record: the file ends after " +
                         std::to_string(got) + " of its " + std::to_string(record_.size()) +
                         " bytes");
  for (std::size_t slot = 0; slot < raw.size(); ++slot) {
    const RawField& f = slot_field(map_, slot);
    raw[slot] = RawValue{true, load_field(record_.data() + f.byte_offset, f.type, map_.big_endian)};
  }
  return ReadStatus::row;
}

}  // namespace spinroll::io::detail
