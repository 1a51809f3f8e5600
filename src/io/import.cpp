#include "spinroll/io/import.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>

#include "io/toml_reader.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/log_writer.hpp"
#include "spinroll/io/number_format.hpp"

namespace spinroll::io {
namespace {

/// `comment` as the log's leading comment lines, each line prefixed with "# ".
void append_comment_lines(std::string& out, std::string_view comment) {
  for (std::size_t pos = 0; pos < comment.size();) {
    std::size_t nl = comment.find('\n', pos);
    if (nl == std::string_view::npos) nl = comment.size();
    out += "# ";
    out += comment.substr(pos, nl - pos);
    out += '\n';
    pos = nl + 1;
  }
}

constexpr std::array<std::string_view, 10> kTypeNames = {"u8",  "i8",  "u16", "i16", "u32",
                                                         "i32", "u64", "i64", "f32", "f64"};
constexpr std::array<std::size_t, 10> kTypeSizes = {1, 1, 2, 2, 4, 4, 8, 8, 4, 8};

/// Counters are held in doubles: exact up to 2^53, so a modulus of at most 2^52 leaves
/// room for the unwrapped count.
constexpr int kMaxWrapBits = 52;
constexpr double kMaxWrap = 4503599627370496.0;  // 2^52

std::string shortest(double v) {
  std::string s;
  append_shortest(s, v);
  return s;
}

constexpr bool is_blank(char c) noexcept {
  return c == ' ' || c == '\t';
}

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

bool is_nan_text(std::string_view s) noexcept {
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  if (s.size() != 3) return false;
  const auto lower = [](char c) { return static_cast<char>(c >= 'A' && c <= 'Z' ? c + 32 : c); };
  return lower(s[0]) == 'n' && lower(s[1]) == 'a' && lower(s[2]) == 'n';
}

std::string_view delimiter_name(char d) {
  switch (d) {
    case '\t':
      return "tab";
    case ';':
      return "';'";
    case '|':
      return "'|'";
    default:
      return "','";
  }
}

bool is_whole(double v) noexcept {
  return std::isfinite(v) && v == std::floor(v);
}

/// The range a wrapping counter's raw values lie in: [0, m) or, for signed binary
/// fields, [-m/2, m/2).
struct CounterRange {
  double lo;
  double hi;  // exclusive
};
CounterRange counter_range(double modulus, bool is_signed) noexcept {
  return is_signed ? CounterRange{-modulus / 2, modulus / 2} : CounterRange{0.0, modulus};
}

// ---------------------------------------------------------------------------------------
// The map file

std::string channel_list() {
  std::string s;
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    if (i > 0) s += ", ";
    s += channel_name(static_cast<Channel>(i));
  }
  return s;
}

class MapLoader {
 public:
  /// `prefix`: the file's name and a dot in a merged map ("imu."), whose sections are
  /// [imu.input], [imu.time], [imu.gyro_x], ...; the caller then calls r.finish().
  MapLoader(detail::TomlReader& r, const std::string& path, ImportMap& map, std::string prefix = {})
      : r_(r), path_(path), map_(map), prefix_(std::move(prefix)) {}

  std::optional<Error> load() {
    if (!r_.ok()) return r_.error();
    map_ = ImportMap{};
    map_.path = path_;
    if (auto e = check_sections()) return e;
    read_input();
    if (auto e = pending()) return e;
    if (!r_.has(sec("time")))
      return file_error("the map has no [" + sec("time") +
                        "] section (the time-stamp field and tick_rate_hz)");
    read_time();
    if (auto e = pending()) return e;
    for (std::size_t i = 0; i < kChannelCount; ++i) {
      const auto c = static_cast<Channel>(i);
      if (r_.has(sec(channel_name(c)))) read_column(c);
      if (auto e = pending()) return e;
    }
    if (prefix_.empty()) r_.finish();
    if (auto e = pending()) return e;
    if (map_.columns.empty())
      return file_error(
          "the map names no sensor-log column: add one section per column, e.g. "
          "[" +
          sec("gyro_x") + "] (columns: " + channel_list() + ")");
    if (auto msg = map_.validate()) return file_error(*msg);
    return std::nullopt;
  }

 private:
  [[nodiscard]] std::string sec(std::string_view name) const { return prefix_ + std::string(name); }

  [[nodiscard]] std::optional<Error> pending() {
    if (!r_.ok()) return r_.error();
    if (error_) return error_;
    return std::nullopt;
  }

  [[nodiscard]] Error file_error(std::string message) const {
    Error e;
    e.file = path_;
    e.message = std::move(message);
    return e;
  }

  [[nodiscard]] Error located(const toml::source_region& where, std::string message) const {
    Error e = file_error(std::move(message));
    e.line = where.begin.line;
    e.column = where.begin.column;
    return e;
  }

  [[nodiscard]] std::size_t section_line(std::string_view section) const {
    const toml::node* n = r_.root().at_path(section).node();
    return n == nullptr ? 0 : n->source().begin.line;
  }

  /// An error located at the section's header (a required key is absent).
  void section_error(std::string_view section, const std::string& message) {
    if (error_ || !r_.ok()) return;
    if (const toml::node* n = r_.root().at_path(section).node()) {
      error_ = located(n->source(), "[" + std::string(section) + "] " + message);
    } else {
      error_ = file_error("[" + std::string(section) + "] " + message);
    }
  }

  /// Keys that belong to the other input format, or to other sections.
  void reject(std::string_view section, std::initializer_list<std::string_view> keys,
              const std::string& why) {
    for (const std::string_view k : keys)
      if (r_.has(section, k)) r_.fail(section, k, why);
  }

  std::optional<Error> check_sections() {
    const toml::table* sections = &r_.root();
    if (!prefix_.empty()) {
      const std::string file = prefix_.substr(0, prefix_.size() - 1);
      sections = r_.root().get_as<toml::table>(file);
      if (sections == nullptr)
        return file_error("the map has no [" + file + ".input] section for the file " + file);
    }
    for (const auto& [k, v] : *sections) {
      const std::string name(k.str());
      if (name == "t")
        return located(k.source(), "the time stamp 't' is mapped in the [time] section, not [t]");
      if (name != "input" && name != "time" && !channel_from_name(name))
        return located(k.source(), "unknown section " + quote_cell(name, 64) +
                                       ": neither [input], [time] nor a sensor-log column (" +
                                       channel_list() + ")");
      if (!v.is_table())
        return located(k.source(), "'" + name + "' must be a table ([" + name + "])");
    }
    if (!r_.has(sec("input")))
      return file_error("the map has no [" + sec("input") +
                        "] section (format = \"csv\" or \"binary\")");
    return std::nullopt;
  }

  void read_input() {
    const std::string in = sec("input");
    std::string format;
    r_.get(in, "format", format, {"csv", "binary"});
    if (format.empty()) {
      section_error(in, "needs format = \"csv\" or \"binary\"");
      return;
    }
    if (format == "csv") {
      map_.format = ImportMap::Format::csv;
      std::string delimiter = ",";
      r_.get(in, "delimiter", delimiter);
      if (delimiter == "," || delimiter == ";" || delimiter == "|" || delimiter == "\t") {
        map_.delimiter = delimiter.front();
      } else if (delimiter == "tab") {
        map_.delimiter = '\t';
      } else {
        r_.fail(in, "delimiter", "must be \",\", \";\", \"|\" or \"\\t\" (or \"tab\")");
      }
      r_.get(in, "header", map_.header);
      r_.get(in, "comment", map_.comment);
      if (r_.has(in, "comment") && map_.comment.empty())
        r_.fail(in, "comment", "must not be empty (leave it out for no comment lines)");
      int skip = 0;
      r_.get(in, "skip_lines", skip, 0, 1000000L);
      map_.skip_lines = static_cast<std::size_t>(skip);
      reject(in, {"record_size", "endian", "header_bytes"},
             "is for binary input (format = \"binary\")");
    } else {
      map_.format = ImportMap::Format::binary;
      int record_size = 0;
      r_.get(in, "record_size", record_size, 1, 1L << 20);
      if (r_.ok() && record_size == 0) section_error(in, "needs record_size (bytes per record)");
      map_.record_size = static_cast<std::size_t>(record_size);
      std::string endian = "little";
      r_.get(in, "endian", endian, {"little", "big"});
      map_.big_endian = endian == "big";
      r_.get(in, "header_bytes", map_.header_bytes);
      reject(in, {"delimiter", "header", "comment", "skip_lines"},
             "is for CSV input (format = \"csv\")");
    }
  }

  void read_field(std::string_view section, RawField& f) {
    f.map_key = std::string(section);
    f.map_line = section_line(section);
    if (map_.format == ImportMap::Format::csv) {
      r_.get(section, "field", f.name);
      int column = 0;
      r_.get(section, "column", column, 1, 1000000L);
      f.column = static_cast<std::size_t>(column);
      reject(section, {"byte_offset", "type"}, "is for binary input (format = \"binary\")");
      if (!r_.ok()) return;
      const bool by_name = r_.has(section, "field");
      if (by_name && f.column > 0) {
        r_.fail(section, "column", "and 'field' locate the same value: give only one");
      } else if (by_name && !map_.header) {
        r_.fail(section, "field",
                "names a header column, but [input] header = false: use column (1-based)");
      } else if (by_name && f.name.empty()) {
        r_.fail(section, "field", "must not be empty");
      } else if (!by_name && f.column == 0) {
        section_error(section, map_.header
                                   ? "needs field (a header name) or column (1-based position)"
                                   : "needs column (1-based position)");
      }
      return;
    }
    std::uint64_t byte_offset = 0;
    r_.get(section, "byte_offset", byte_offset);
    std::string type;
    r_.get(section, "type", type,
           {"u8", "i8", "u16", "i16", "u32", "i32", "u64", "i64", "f32", "f64"});
    reject(section, {"field", "column"}, "is for CSV input (format = \"csv\")");
    if (!r_.ok()) return;
    if (!r_.has(section, "byte_offset") || type.empty()) {
      section_error(section,
                    "needs byte_offset (in the record) and type (u8, i8, u16, i16, u32, "
                    "i32, u64, i64, f32 or f64)");
      return;
    }
    f.type = *raw_type_from_name(type);
    const std::size_t size = raw_type_size(f.type);
    if (byte_offset + size > map_.record_size) {
      r_.fail(section, "byte_offset",
              "= " + std::to_string(byte_offset) + ": its " + type + " (" + std::to_string(size) +
                  " bytes) does not fit in the record (input.record_size = " +
                  std::to_string(map_.record_size) + ")");
      return;
    }
    f.byte_offset = static_cast<std::size_t>(byte_offset);
  }

  /// wrap (a modulus) or wrap_bits (modulus 2^bits) of a counter.
  void read_wrap(std::string_view section, double& wrap) {
    std::optional<double> modulus;
    r_.get(section, "wrap", modulus, 2.0, kMaxWrap);
    if (modulus && !is_whole(*modulus))
      r_.fail(section, "wrap", "must be a whole number of counts");
    int bits = 0;
    r_.get(section, "wrap_bits", bits, 1, kMaxWrapBits);
    if (!r_.ok()) return;
    if (modulus && bits > 0) {
      r_.fail(section, "wrap_bits", "and 'wrap' both give the counter's modulus: give only one");
      return;
    }
    wrap = modulus ? *modulus : bits > 0 ? std::ldexp(1.0, bits) : 0.0;
  }

  void read_time() {
    const std::string time = sec("time");
    ImportTime& t = map_.time;
    read_field(time, t.field);
    std::optional<double> rate;
    r_.get(time, "tick_rate_hz", rate, 0.0, 1e300, true);
    if (r_.ok() && !rate)
      section_error(time, "needs tick_rate_hz (ticks per second; 1 for seconds)");
    if (rate) t.tick_rate_hz = *rate;
    read_wrap(time, t.wrap);
    r_.get(time, "zero_ticks", t.zero_ticks);
    r_.get(time, "max_step_s", t.max_step_s, 0.0, 1e300, true);
    reject(time, {"scale", "offset"},
           "does not apply to the time stamp: t = (ticks - zero_ticks) / tick_rate_hz");
    reject(time, {"missing"}, "does not apply: every record needs a time stamp");
  }

  void read_column(Channel channel) {
    const std::string section = sec(channel_name(channel));
    ImportColumn c;
    c.channel = channel;
    read_field(section, c.field);
    r_.get(section, "scale", c.scale);
    if (r_.ok() && c.scale == 0.0) r_.fail(section, "scale", "must not be 0");
    r_.get(section, "offset", c.offset);
    const toml::node* missing = r_.root().at_path(section + ".missing").node();
    if (missing != nullptr && missing->is_string()) {
      std::string nan;
      r_.get(section, "missing", nan, {"nan"});
      c.missing_nan = true;
    } else {
      r_.get(section, "missing", c.missing);
    }
    if (channel == Channel::encoder) {
      read_wrap(section, c.wrap);
    } else {
      reject(section, {"wrap", "wrap_bits"},
             "is for counters: only [time] and [encoder] wrap around");
    }
    map_.columns.push_back(std::move(c));
  }

  detail::TomlReader& r_;
  std::string path_;
  ImportMap& map_;
  std::string prefix_;
  std::optional<Error> error_;
};

// ---------------------------------------------------------------------------------------
// Reading records

/// One raw value of a record: absent (an empty CSV cell) or a number (NaN included).
struct RawValue {
  bool present{false};
  double v{0.0};
};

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

std::string_view raw_type_name(RawType t) noexcept {
  return kTypeNames[static_cast<std::size_t>(t)];
}

std::optional<RawType> raw_type_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kTypeNames.size(); ++i)
    if (kTypeNames[i] == name) return static_cast<RawType>(i);
  return std::nullopt;
}

std::size_t raw_type_size(RawType t) noexcept {
  return kTypeSizes[static_cast<std::size_t>(t)];
}

std::vector<Channel> ImportMap::channels() const {
  std::vector<Channel> out;
  out.reserve(columns.size());
  for (const ImportColumn& c : columns) out.push_back(c.channel);
  return out;
}

std::optional<std::string> ImportMap::validate() const {
  const auto check_field = [this](const RawField& f,
                                  std::string_view key) -> std::optional<std::string> {
    const std::string k(key);
    if (format == Format::csv) {
      if (f.name.empty() == (f.column == 0))
        return k + ": a CSV field needs either a header name or a 1-based column";
      if (!f.name.empty() && !header) return k + ": a field by name needs the header row";
    } else if (f.byte_offset + raw_type_size(f.type) > record_size) {
      return k + ": the field lies past the end of the record";
    }
    return std::nullopt;
  };
  const auto check_wrap = [](double w, std::string_view key) -> std::optional<std::string> {
    if (w != 0.0 && (!is_whole(w) || w < 2.0 || w > kMaxWrap))
      return std::string(key) + ": wrap must be a whole number in [2, 2^52]";
    return std::nullopt;
  };
  if (format == Format::csv && delimiter != ',' && delimiter != ';' && delimiter != '|' &&
      delimiter != '\t')
    return std::string("input.delimiter must be ',', ';', '|' or a tab");
  if (format == Format::binary && record_size == 0)
    return std::string("input.record_size must be positive");
  if (auto e = check_field(time.field, "time")) return e;
  if (!(std::isfinite(time.tick_rate_hz) && time.tick_rate_hz > 0.0))
    return std::string("time.tick_rate_hz must be positive");
  if (auto e = check_wrap(time.wrap, "time")) return e;
  if (time.zero_ticks && !std::isfinite(*time.zero_ticks))
    return std::string("time.zero_ticks must be finite");
  if (time.max_step_s && !(*time.max_step_s > 0.0))
    return std::string("time.max_step_s must be positive");
  if (columns.empty()) return std::string("the map names no sensor-log column");
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const ImportColumn& c = columns[i];
    const std::string_view name = channel_name(c.channel);
    if (i > 0 && !(columns[i - 1].channel < c.channel))
      return "columns must be in the contract's order, each once (" + std::string(name) + ")";
    if (auto e = check_field(c.field, name)) return e;
    if (!std::isfinite(c.scale) || c.scale == 0.0)
      return std::string(name) + ": scale must be finite and not 0";
    if (!std::isfinite(c.offset)) return std::string(name) + ": offset must be finite";
    if (c.wrap != 0.0 && c.channel != Channel::encoder)
      return std::string(name) + ": only the encoder wraps";
    if (auto e = check_wrap(c.wrap, name)) return e;
  }
  return std::nullopt;
}

std::optional<Error> load_import_map(const std::string& path, ImportMap& map) {
  detail::TomlReader r(path);
  return MapLoader(r, path, map).load();
}

struct ImportReader::Impl {
  const ImportMap* map{nullptr};
  std::string path;
  std::ifstream in;
  Error error;
  /// Slot 0 is the time stamp, slot i > 0 the map's column i - 1.
  std::vector<RawValue> raw;

  // CSV
  std::size_t line_no{0};
  std::vector<std::string> header;
  std::size_t cells{0};         // cells per row: the header's, else the first row's
  std::vector<std::size_t> at;  // slot -> 0-based cell
  std::string line;
  std::vector<std::string_view> split;

  // binary
  std::vector<unsigned char> record;
  std::uint64_t record_index{0};
  std::uint64_t record_offset{0};  // byte offset of the current record in the file
  bool header_skipped{false};

  // decoding
  std::size_t rows{0};
  double prev_tick{0.0};
  double ticks{0.0};  // unwrapped
  double zero{0.0};
  double first_tick{0.0};
  double last_t{0.0};
  bool encoder_seen{false};
  double encoder_prev{0.0};
  double encoder_count{0.0};  // unwrapped
  std::size_t time_wraps{0};
  std::size_t encoder_wraps{0};

  [[nodiscard]] const RawField& field(std::size_t slot) const {
    return slot == 0 ? map->time.field : map->columns[slot - 1].field;
  }

  // --- errors --------------------------------------------------------------------------

  ReadStatus fail_file(std::string message, Error::Kind kind = Error::Kind::data) {
    error = Error{};
    error.kind = kind;
    error.file = path;
    error.message = std::move(message);
    return ReadStatus::error;
  }

  /// CSV: at the current line (column 0: the whole line).
  ReadStatus fail_line(std::size_t column, std::string message) {
    fail_file(std::move(message));
    error.line = line_no;
    error.column = column;
    if (column > 0 && column <= header.size()) error.column_name = header[column - 1];
    return ReadStatus::error;
  }

  /// At the current record's value of `slot`.
  ReadStatus fail_slot(std::size_t slot, const std::string& message) {
    const RawField& f = field(slot);
    if (map->format == ImportMap::Format::csv)
      return fail_line(at[slot] + 1, f.map_key + ": " + message);
    return fail_file(record_position() + ", " + f.map_key + " (" +
                     std::string(raw_type_name(f.type)) + " at record byte " +
                     std::to_string(f.byte_offset) + "): " + message);
  }

  [[nodiscard]] std::string record_position() const {
    return "record " + std::to_string(record_index) + " (byte offset " +
           std::to_string(record_offset) + ")";
  }

  [[nodiscard]] std::string map_where(const RawField& f) const {
    return "[" + f.map_key + "] in " + map->path +
           (f.map_line > 0 ? ":" + std::to_string(f.map_line) : "");
  }

  // --- CSV -----------------------------------------------------------------------------

  enum class Line { text, end, error };

  Line next_line() {
    // A line is read up to a bounded length (memory stays bounded on any input).
    line.clear();
    std::streambuf* const buf = in.rdbuf();
    bool any = false;
    for (;;) {
      const int c = buf->sbumpc();
      if (c == std::char_traits<char>::eof()) break;
      any = true;
      if (c == '\n') break;
      if (line.size() >= CsvReader::kMaxLineBytes) {
        fail_file("line longer than " + std::to_string(CsvReader::kMaxLineBytes >> 20) +
                  " MiB: not the logger's CSV (it starts " +
                  quote_cell(std::string_view(line).substr(0, 32)) + ")");
        error.line = line_no + 1;
        return Line::error;
      }
      line.push_back(static_cast<char>(c));
    }
    if (!any) {
      if (in.bad()) {
        fail_file(std::string("read error: ") + std::strerror(errno), Error::Kind::io);
        error.line = line_no + 1;
        return Line::error;
      }
      return Line::end;
    }
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.size() >= 3 && std::memcmp(line.data(), "\xEF\xBB\xBF", 3) == 0)
      line.erase(0, 3);  // UTF-8 byte order mark
    return Line::text;
  }

  [[nodiscard]] bool skipped(std::string_view text) const {
    const std::string_view s = trim(text);
    if (s.empty()) return true;
    const std::string& c = map->comment;
    return !c.empty() && s.substr(0, c.size()) == c;
  }

  void split_line() {
    split.clear();
    const std::string_view s(line);
    std::size_t pos = 0;
    for (;;) {
      const std::size_t d = s.find(map->delimiter, pos);
      if (d == std::string_view::npos) {
        split.push_back(s.substr(pos));
        return;
      }
      split.push_back(s.substr(pos, d - pos));
      pos = d + 1;
    }
  }

  std::optional<Error> open_csv() {
    for (std::size_t i = 0; i < map->skip_lines; ++i) {
      const Line l = next_line();
      if (l == Line::error) return error;
      if (l == Line::end) {
        fail_file("the file ends within the " + std::to_string(map->skip_lines) +
                  " lines that input.skip_lines skips");
        return error;
      }
    }
    at.assign(1 + map->columns.size(), 0);
    if (!map->header) {
      for (std::size_t slot = 0; slot < at.size(); ++slot) at[slot] = field(slot).column - 1;
      return std::nullopt;
    }
    for (;;) {
      const Line l = next_line();
      if (l == Line::error) return error;
      if (l == Line::end) {
        fail_file("no header line");
        error.line = line_no + 1;
        return error;
      }
      if (!skipped(line)) break;
    }
    split_line();
    for (const std::string_view name : split) header.emplace_back(trim(name));
    cells = header.size();
    for (std::size_t slot = 0; slot < at.size(); ++slot) {
      const RawField& f = field(slot);
      if (f.name.empty()) {
        if (f.column > cells) {
          fail_line(0, "column " + std::to_string(f.column) + " of " + map_where(f) +
                           " is past the header's " + std::to_string(cells) + " columns (" +
                           std::string(delimiter_name(map->delimiter)) + "-separated)");
          return error;
        }
        at[slot] = f.column - 1;
        continue;
      }
      std::size_t found = cells;
      for (std::size_t i = 0; i < cells; ++i) {
        if (header[i] != f.name) continue;
        if (found != cells) {
          fail_line(i + 1, "the header names '" + f.name + "' (of " + map_where(f) +
                               ") twice: columns " + std::to_string(found + 1) + " and " +
                               std::to_string(i + 1));
          return error;
        }
        found = i;
      }
      if (found == cells) {
        fail_line(0, "no column '" + f.name + "' (of " + map_where(f) + ") in the header (" +
                         std::string(delimiter_name(map->delimiter)) + "-separated, " +
                         std::to_string(cells) + " columns)");
        return error;
      }
      at[slot] = found;
    }
    return std::nullopt;
  }

  ReadStatus next_csv() {
    for (;;) {
      const Line l = next_line();
      if (l == Line::error) return ReadStatus::error;
      if (l == Line::end) {
        if (rows > 0) return ReadStatus::end;
        fail_file("no data rows");
        error.line = line_no + 1;
        return ReadStatus::error;
      }
      if (!skipped(line)) break;
    }
    split_line();
    if (cells == 0) {  // no header: the first row sets the width
      cells = split.size();
      for (std::size_t slot = 0; slot < at.size(); ++slot) {
        if (at[slot] < cells) continue;
        const RawField& f = field(slot);
        return fail_line(0, "column " + std::to_string(f.column) + " of " + map_where(f) +
                                " is past the row's " + std::to_string(cells) + " cells (" +
                                std::string(delimiter_name(map->delimiter)) + "-separated)");
      }
    }
    if (split.size() < cells)
      return fail_line(split.size() + 1,
                       "truncated row: " + std::to_string(split.size()) + " cells, " +
                           (map->header ? "the header has " : "the first row has ") +
                           std::to_string(cells));
    if (split.size() > cells)
      return fail_line(cells + 1, "too many cells: " + std::to_string(split.size()) + ", " +
                                      (map->header ? "the header has " : "the first row has ") +
                                      std::to_string(cells));
    for (std::size_t slot = 0; slot < at.size(); ++slot) {
      const std::string_view cell = trim(split[at[slot]]);
      RawValue& v = raw[slot];
      v.present = !cell.empty();
      if (!v.present) continue;
      if (is_nan_text(cell)) {
        v.v = std::nan("");
        continue;
      }
      bool bad = false;
      const std::optional<double> x = parse_number(cell, bad);
      if (bad) return fail_slot(slot, bad_number_message(cell));
      v.v = *x;
    }
    return ReadStatus::row;
  }

  // --- binary --------------------------------------------------------------------------

  ReadStatus next_binary() {
    if (!header_skipped) {
      header_skipped = true;
      std::uint64_t left = map->header_bytes;
      std::array<char, 4096> skip{};
      while (left > 0) {
        const auto n = static_cast<std::streamsize>(std::min<std::uint64_t>(left, skip.size()));
        in.read(skip.data(), n);
        left -= static_cast<std::uint64_t>(in.gcount());
        if (in.gcount() < n) break;
      }
      if (in.bad())
        return fail_file(std::string("read error: ") + std::strerror(errno), Error::Kind::io);
      if (left > 0)
        return fail_file("the file (" + std::to_string(map->header_bytes - left) +
                         " bytes) is shorter than its header (input.header_bytes = " +
                         std::to_string(map->header_bytes) + ")");
      record_offset = map->header_bytes;
    } else {
      record_offset += map->record_size;
      ++record_index;
    }
    in.read(reinterpret_cast<char*>(record.data()), static_cast<std::streamsize>(record.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (in.bad())
      return fail_file(std::string("read error: ") + std::strerror(errno), Error::Kind::io);
    if (got == 0) {
      if (rows > 0) return ReadStatus::end;
      return fail_file("no records after the " + std::to_string(map->header_bytes) +
                       " header bytes");
    }
    if (got < record.size())
      return fail_file(record_position() + ": truncated record: the file ends after " +
                       std::to_string(got) + " of its " + std::to_string(record.size()) + " bytes");
    for (std::size_t slot = 0; slot < raw.size(); ++slot) {
      const RawField& f = field(slot);
      raw[slot] =
          RawValue{true, load_field(record.data() + f.byte_offset, f.type, map->big_endian)};
    }
    return ReadStatus::row;
  }

  // --- raw values to a row -------------------------------------------------------------

  /// A raw value of a counter that wraps at `modulus`: a whole number in its range.
  std::optional<std::string> check_counter(std::size_t slot, double v, double modulus) const {
    const RawField& f = field(slot);
    const bool is_signed = map->format == ImportMap::Format::binary && is_signed_integer(f.type);
    const CounterRange range = counter_range(modulus, is_signed);
    if (!is_whole(v)) return "counter value " + shortest(v) + " is not a whole number";
    if (v < range.lo || v >= range.hi)
      return "counter value " + shortest(v) + " is outside the range [" + shortest(range.lo) +
             ", " + shortest(range.hi) + ") of a counter that wraps at " + shortest(modulus);
    return std::nullopt;
  }

  ReadStatus decode(LogRow& row) {
    const ImportTime& tm = map->time;
    const RawValue& tv = raw[0];
    if (!tv.present) return fail_slot(0, "missing time stamp");
    if (!std::isfinite(tv.v)) return fail_slot(0, "the time stamp is not a finite number");
    const double tick = tv.v;
    if (tm.wrap > 0.0)
      if (auto msg = check_counter(0, tick, tm.wrap)) return fail_slot(0, *msg);
    if (rows == 0) {
      ticks = tick;
      first_tick = tick;
      zero = tm.zero_ticks.value_or(tick);
    } else {
      double step = tick - prev_tick;
      const bool wrapped = tm.wrap > 0.0 && step < 0.0;
      if (wrapped) step += tm.wrap;
      if (step == 0.0)
        return fail_slot(
            0, "tick " + shortest(tick) + " repeats the previous one: time stamps must increase");
      if (step < 0.0)
        return fail_slot(
            0, "tick " + shortest(tick) + " is before the previous one (" + shortest(prev_tick) +
                   "): time goes backwards (if the counter wraps around, set wrap_bits "
                   "or wrap in [time])");
      if (tm.max_step_s && step / tm.tick_rate_hz > *tm.max_step_s)
        return fail_slot(0, "a step of " + shortest(step / tm.tick_rate_hz) + " s after tick " +
                                shortest(prev_tick) +
                                " is longer than time.max_step_s = " + shortest(*tm.max_step_s) +
                                (wrapped ? " s: a backwards step cannot be a single wrap-around"
                                         : " s: records are missing"));
      ticks += step;
      if (wrapped) ++time_wraps;
    }
    prev_tick = tick;
    const double t = (ticks - zero) / tm.tick_rate_hz;
    if (rows > 0 && !(t > last_t))
      return fail_slot(0, "time stamp " + shortest(t) + " s is not after the previous one (" +
                              shortest(last_t) + " s) in double precision");
    last_t = t;

    row.t_s = t;
    row.t_text_size = 0;
    row.mask = 0;
    for (std::size_t i = 0; i < map->columns.size(); ++i) {
      const ImportColumn& c = map->columns[i];
      const std::size_t slot = i + 1;
      const RawValue& v = raw[slot];
      if (!v.present) continue;
      if (std::isnan(v.v)) {
        if (c.missing_nan) continue;
        return fail_slot(slot, "NaN (set missing = \"nan\" in [" +
                                   std::string(channel_name(c.channel)) +
                                   "] if it means no sample)");
      }
      if (c.missing && v.v == *c.missing) continue;
      if (!std::isfinite(v.v)) return fail_slot(slot, "not a finite number");
      double x = v.v;
      if (c.channel == Channel::encoder && c.wrap > 0.0) {
        if (auto msg = check_counter(slot, x, c.wrap)) return fail_slot(slot, *msg);
        if (!encoder_seen) {
          encoder_count = x;
        } else {
          double step = x - encoder_prev;
          if (step >= c.wrap / 2) {
            step -= c.wrap;
            ++encoder_wraps;
          } else if (step < -c.wrap / 2) {
            step += c.wrap;
            ++encoder_wraps;
          }
          encoder_count += step;
        }
        encoder_seen = true;
        encoder_prev = x;
        x = encoder_count;
      }
      const double value = (x - c.offset) * c.scale + 0.0;  // + 0.0: no "-0" in the log
      if (!std::isfinite(value))
        return fail_slot(slot, "raw value " + shortest(v.v) + " overflows with offset and scale");
      if (c.channel == Channel::encoder && value != std::floor(value))
        return fail_slot(slot, "encoder count " + shortest(value) + " (raw " + shortest(v.v) +
                                   ") is not an integer after offset and scale");
      row.set(c.channel, value);
    }
    ++rows;
    return ReadStatus::row;
  }
};

ImportReader::ImportReader() : impl_(std::make_unique<Impl>()) {}
ImportReader::~ImportReader() = default;

std::optional<Error> ImportReader::open(const std::string& raw_path, const ImportMap& map) {
  *impl_ = Impl{};
  Impl& m = *impl_;
  m.map = &map;
  m.path = raw_path == "-" ? std::string("<stdin>") : raw_path;
  if (auto msg = map.validate()) {
    m.error = Error{};
    m.error.file = map.path;
    m.error.message = *msg;
    return m.error;
  }
  m.raw.assign(1 + map.columns.size(), RawValue{});
  m.in.open(raw_path == "-" ? std::string("/dev/stdin") : raw_path, std::ios::binary);
  if (!m.in) {
    m.fail_file(std::string("cannot open: ") + std::strerror(errno), Error::Kind::io);
    return m.error;
  }
  if (map.format == ImportMap::Format::csv) return m.open_csv();
  m.record.assign(map.record_size, 0);
  return std::nullopt;
}

ReadStatus ImportReader::next(LogRow& row) {
  Impl& m = *impl_;
  const ReadStatus s = m.map->format == ImportMap::Format::csv ? m.next_csv() : m.next_binary();
  if (s != ReadStatus::row) return s;
  return m.decode(row);
}

const Error& ImportReader::error() const noexcept {
  return impl_->error;
}
std::size_t ImportReader::rows_read() const noexcept {
  return impl_->rows;
}
double ImportReader::first_tick() const noexcept {
  return impl_->first_tick;
}

std::size_t ImportReader::time_wraps() const noexcept {
  return impl_->time_wraps;
}
std::size_t ImportReader::encoder_wraps() const noexcept {
  return impl_->encoder_wraps;
}

std::optional<Error> import_log(const ImportMap& map, const std::string& raw_path,
                                const std::string& output_path, std::string_view comment,
                                ImportSummary& summary) {
  summary = ImportSummary{};
  ImportReader reader;
  if (auto e = reader.open(raw_path, map)) return e;
  AtomicFile file;  // removed again unless committed
  if (auto e = file.open(output_path)) return e;
  std::string& out = file.buffer();
  append_comment_lines(out, comment);
  const std::vector<Channel> channels = map.channels();
  append_log_header(out, channels);
  LogRow row;
  double first_t = 0.0;
  char number[kMaxNumberChars];
  for (;;) {
    const ReadStatus s = reader.next(row);
    if (s == ReadStatus::error) return reader.error();
    if (s == ReadStatus::end) break;
    if (reader.rows_read() == 1) first_t = row.t_s;
    summary.duration_s = row.t_s - first_t;
    out.append(number, format_shortest(number, row.t_s));
    for (const Channel c : channels) {
      out += ',';
      if (!row.has(c)) continue;
      out.append(number, c == Channel::encoder ? format_fixed(number, row[c], 0)
                                               : format_shortest(number, row[c]));
    }
    out += '\n';
    file.written();
  }
  if (auto e = file.commit()) return e;
  summary.rows = reader.rows_read();
  summary.time_wraps = reader.time_wraps();
  summary.encoder_wraps = reader.encoder_wraps();
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------
// Several files, one map

std::vector<Channel> MergedImportMap::channels() const {
  std::vector<Channel> out;
  for (const ImportMap& m : files)
    for (const ImportColumn& c : m.columns) out.push_back(c.channel);
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<Error> load_import_maps(const std::string& path, MergedImportMap& maps) {
  maps = MergedImportMap{};
  maps.path = path;
  detail::TomlReader r(path);
  if (!r.ok()) return r.error();
  if (!r.has("merge")) {
    maps.files.emplace_back();
    return MapLoader(r, path, maps.files.back()).load();
  }
  const auto at = [&](const toml::node* n, std::string message) {
    Error e;
    e.file = path;
    e.message = std::move(message);
    if (n != nullptr) {
      e.line = n->source().begin.line;
      e.column = n->source().begin.column;
    }
    return e;
  };
  r.get("merge", "files", maps.names);
  r.get("merge", "start_at_zero", maps.start_at_zero);
  if (!r.ok()) return r.error();
  const toml::node* files_node = r.root().at_path("merge.files").node();
  if (maps.names.size() < 2)
    return at(files_node != nullptr ? files_node : r.root().get("merge"),
              "[merge] files must name two or more files, e.g. files = [\"imu\", \"mag\"] "
              "(a single file needs no [merge])");
  for (std::size_t i = 0; i < maps.names.size(); ++i) {
    const std::string& n = maps.names[i];
    const bool word = !n.empty() && std::all_of(n.begin(), n.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
             c == '_' || c == '-';
    });
    if (!word || n == "merge")
      return at(files_node, "[merge] files: '" + n +
                                "' is not a file name (letters, digits, '_', '-'; not 'merge')");
    for (std::size_t j = 0; j < i; ++j)
      if (maps.names[j] == n) return at(files_node, "[merge] files names '" + n + "' twice");
  }
  for (const auto& [k, v] : r.root()) {
    const std::string name(k.str());
    if (name == "merge") continue;
    if (std::find(maps.names.begin(), maps.names.end(), name) == maps.names.end())
      return at(
          &v,
          "section " + quote_cell(name, 64) +
              " is not a file of [merge] files (in a merged map every section is [file.section])");
  }
  for (const std::string& n : maps.names) r.group(n);
  for (const std::string& n : maps.names) {
    maps.files.emplace_back();
    if (auto e = MapLoader(r, path, maps.files.back(), n + ".").load()) return e;
    ImportMap& m = maps.files.back();
    // Files stamped by one clock stay aligned: ticks count from tick 0, not each file's first.
    if (!m.time.zero_ticks) m.time.zero_ticks = 0.0;
  }
  r.finish();
  if (!r.ok()) return r.error();
  for (std::size_t i = 0; i < maps.files.size(); ++i)
    for (const ImportColumn& c : maps.files[i].columns)
      for (std::size_t j = 0; j < i; ++j)
        for (const ImportColumn& d : maps.files[j].columns)
          if (c.channel == d.channel) {
            const std::string col(channel_name(c.channel));
            return at(r.root().at_path(maps.names[i] + "." + col).node(),
                      "[" + maps.names[i] + "." + col + "]: column " + col +
                          " is mapped by the file " + maps.names[j] +
                          " too; a column comes from one file");
          }
  return std::nullopt;
}

std::optional<Error> import_merged_log(const MergedImportMap& maps,
                                       const std::vector<std::string>& raw_paths,
                                       const std::string& output_path, std::string_view comment,
                                       ImportSummary& summary) {
  summary = ImportSummary{};
  if (raw_paths.size() != maps.files.size()) {
    Error e;
    e.file = maps.path;
    e.message = "the map is for " + std::to_string(maps.files.size()) + " file(s), " +
                std::to_string(raw_paths.size()) + " given";
    return e;
  }
  const std::size_t n = raw_paths.size();
  // With start_at_zero, each file's zero tick is moved to the earliest first record's
  // instant, so that every t is a difference of ticks over the file's own tick rate.
  std::vector<ImportMap> files = maps.files;
  std::vector<std::unique_ptr<ImportReader>> readers;
  std::vector<LogRow> head(n);
  std::vector<bool> live(n, false);
  const auto advance = [&](std::size_t i) -> std::optional<Error> {
    const ReadStatus s = readers[i]->next(head[i]);
    if (s == ReadStatus::error) return readers[i]->error();
    live[i] = s == ReadStatus::row;
    return std::nullopt;
  };
  const auto open_all = [&]() -> std::optional<Error> {
    readers.clear();
    for (std::size_t i = 0; i < n; ++i) {
      readers.push_back(std::make_unique<ImportReader>());
      if (auto e = readers[i]->open(raw_paths[i], files[i])) return e;
      if (auto e = advance(i)) return e;
    }
    return std::nullopt;
  };
  if (auto e = open_all()) return e;
  if (maps.start_at_zero) {
    std::optional<std::size_t> earliest;
    for (std::size_t i = 0; i < n; ++i)
      if (live[i] && (!earliest || head[i].t_s < head[*earliest].t_s)) earliest = i;
    if (earliest) {
      const ImportTime& k = files[*earliest].time;
      const double first = readers[*earliest]->first_tick();
      const double since_zero = first - k.zero_ticks.value_or(0.0);  // ticks of file k
      for (std::size_t i = 0; i < n; ++i) {
        ImportTime& ti = files[i].time;
        ti.zero_ticks = i == *earliest ? first
                                       : ti.zero_ticks.value_or(0.0) +
                                             since_zero * ti.tick_rate_hz / k.tick_rate_hz;
      }
      if (auto e = open_all()) return e;
    }
  }
  AtomicFile file;  // removed again unless committed
  if (auto e = file.open(output_path)) return e;
  std::string& out = file.buffer();
  append_comment_lines(out, comment);
  const std::vector<Channel> channels = maps.channels();
  append_log_header(out, channels);
  char number[kMaxNumberChars];
  bool first = true;
  double first_t = 0.0;
  for (;;) {
    // The earliest head; every file whose head has that time stamp joins its row.
    std::optional<std::size_t> next;
    for (std::size_t i = 0; i < n; ++i)
      if (live[i] && (!next || head[i].t_s < head[*next].t_s)) next = i;
    if (!next) break;
    const double t_raw = head[*next].t_s;
    LogRow row;
    row.mask = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!live[i] || head[i].t_s != t_raw) continue;
      for (const Channel c : channels)
        if (head[i].has(c)) row.set(c, head[i][c]);
      if (auto e = advance(i)) return e;
    }
    const double t = t_raw;
    if (first) first_t = t;
    first = false;
    summary.duration_s = t - first_t;
    ++summary.rows;
    out.append(number, format_shortest(number, t));
    for (const Channel c : channels) {
      out += ',';
      if (!row.has(c)) continue;
      out.append(number, c == Channel::encoder ? format_fixed(number, row[c], 0)
                                               : format_shortest(number, row[c]));
    }
    out += '\n';
    file.written();
  }
  if (auto e = file.commit()) return e;
  for (const auto& r : readers) {
    summary.time_wraps += r->time_wraps();
    summary.encoder_wraps += r->encoder_wraps();
  }
  return std::nullopt;
}

}  // namespace spinroll::io
