// The import map (docs/import.md): a single-file map or a merged one, read strictly (every
// key checked, unknown ones reported with their line), and the checks of a map built in code.
#include "spinroll/io/import.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "io/import/record.hpp"
#include "io/toml_reader.hpp"

namespace spinroll::io {
namespace {

using detail::is_whole;
using detail::kMaxWrap;
using detail::kMaxWrapBits;

constexpr std::array<std::string_view, 10> kTypeNames = {"u8",  "i8",  "u16", "i16", "u32",
                                                         "i32", "u64", "i64", "f32", "f64"};
constexpr std::array<std::size_t, 10> kTypeSizes = {1, 1, 2, 2, 4, 4, 8, 8, 4, 8};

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

}  // namespace spinroll::io
