// Internal: strict reading of TOML files into settings structs. Every key that is
// read is checked for type and range; any key left unread is reported as unknown,
// with its line, so a typo never goes unnoticed. The first error wins.
#pragma once

#include <toml++/toml.h>

#include <array>
#include <cmath>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spinroll/io/bounded_read.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::io::detail {

class TomlReader {
 public:
  /// The largest magnitude of a number read, unless a key gives its own range: far beyond
  /// any physical value of spinroll's keys, and far from overflow in what they compute.
  static constexpr double kMaxMagnitude = 1e15;

  /// The largest TOML file read.
  static constexpr std::size_t kMaxFileBytes = kMaxTomlBytes;

  /// Parses `path` ("-": standard input); on failure error() is set.
  explicit TomlReader(const std::string& path);

  [[nodiscard]] bool ok() const noexcept { return !error_.has_value(); }
  [[nodiscard]] const std::optional<Error>& error() const noexcept { return error_; }
  [[nodiscard]] const toml::table& root() const noexcept { return root_; }

  /// Sets `dotted` ("section.key") to `value`, replacing the file's value or adding it,
  /// before any getter reads it. The value keeps its source (a campaign's grid), so an
  /// error in it names the file and line it came from. False (error() set) when `dotted`
  /// is not of that form or its section is not a table.
  bool set(std::string_view dotted, toml::node&& value);

  /// Another name of a key: `section.old_key` is read as `section.key` (both are known
  /// keys); giving two names of one key is an error naming both. `needs_unit`: a name
  /// without a unit in it (a datasheet's "arw"), which takes only a string with a unit.
  /// Declared before set() and the getters.
  struct Alias {
    std::string_view section, old_key, key;
    bool needs_unit{false};
  };
  void aliases(std::span<const Alias> list);

  /// The unit of a key's value (a symbol of units::table(), e.g. "rad/s"): a number is
  /// in it, and a string "<number> <unit>" with a unit of the same dimension is
  /// converted to it ("0.5 deg/s").
  struct In {
    std::string_view unit;
  };

  /// Known sections: any other top-level key is an error.
  void sections(std::span<const std::string_view> names);
  void sections(std::initializer_list<std::string_view> names) {
    sections(std::span<const std::string_view>(names.begin(), names.size()));
  }
  [[nodiscard]] bool has(std::string_view section) const;
  [[nodiscard]] bool has(std::string_view section, std::string_view key) const;

  /// Typed getters of `section.key`; the value is left as it is when the key is absent.
  void get(std::string_view section, std::string_view key, double& v, double lo = -kMaxMagnitude,
           double hi = kMaxMagnitude, bool lo_open = false);
  void get(std::string_view section, std::string_view key, std::optional<double>& v,
           double lo = -kMaxMagnitude, double hi = kMaxMagnitude, bool lo_open = false);
  /// The same for a key with a unit; the range is in that unit.
  void get(std::string_view section, std::string_view key, double& v, In unit,
           double lo = -kMaxMagnitude, double hi = kMaxMagnitude, bool lo_open = false);
  void get(std::string_view section, std::string_view key, std::optional<double>& v, In unit,
           double lo = -kMaxMagnitude, double hi = kMaxMagnitude, bool lo_open = false);
  void get(std::string_view section, std::string_view key, int& v, long lo, long hi);
  void get(std::string_view section, std::string_view key, std::uint64_t& v);
  void get(std::string_view section, std::string_view key, bool& v);
  void get(std::string_view section, std::string_view key, std::string& v,
           std::span<const std::string_view> allowed);
  void get(std::string_view section, std::string_view key, std::string& v,
           std::initializer_list<std::string_view> allowed = {}) {
    get(section, key, v, std::span<const std::string_view>(allowed.begin(), allowed.size()));
  }
  template <std::size_t N>
  void get(std::string_view section, std::string_view key, std::array<double, N>& v, In unit = {});
  void get(std::string_view section, std::string_view key, std::vector<double>& v, In unit = {});
  /// An array of N-number arrays, e.g. [[0.0, 1.0], [5.0, 6.0]].
  template <std::size_t N>
  void get(std::string_view section, std::string_view key, std::vector<std::array<double, N>>& v);
  /// An array of inline tables; each is read by `read(TomlReader&, prefix)` where the
  /// table's keys are reachable as section `prefix` (e.g. "magnetometer.disturbances[0]").
  template <typename Fn>
  void each_table(std::string_view section, std::string_view key, const Fn& read);

  /// An array of strings.
  void get(std::string_view section, std::string_view key, std::vector<std::string>& v);
  /// A top-level table whose tables are sections of their own, named "group.name"
  /// (e.g. [imu.input]); finish() checks their keys.
  void group(std::string_view name) { groups_.insert(std::string(name)); }

  /// After all getters: reports the first key that no getter asked for.
  void finish();

  /// An error located at `section.key` (or the file when not found).
  void fail(std::string_view section, std::string_view key, const std::string& message);
  /// A cross-key check that failed, e.g. a settings struct's validate(): `message` names
  /// the keys it is about as "section.key". Located at the first of those keys that the
  /// file holds (so the message has a line and column), else at the file.
  void fail_check(const std::string& message);

 private:
  const toml::node* node(std::string_view section, std::string_view key);
  [[nodiscard]] const toml::table* table(std::string_view section) const;
  [[nodiscard]] std::optional<double> number(const toml::node& n) const;
  /// A number, or a string with a unit converted to `unit`; nothing (and error() set when
  /// it was a string that does not convert) otherwise.
  [[nodiscard]] std::optional<double> number(const toml::node& n, const std::string& name, In unit);
  /// The other name of `section.key` that the file uses, if it uses one.
  [[nodiscard]] const Alias* alias_used(std::string_view section, std::string_view key) const;
  /// "section.key" as the file writes it: the old name when the file uses it.
  [[nodiscard]] std::string written(std::string_view section, std::string_view key) const;
  void fail_at(const toml::source_region& where, const std::string& message);

  std::string path_;
  toml::table root_;
  std::optional<Error> error_;
  std::set<std::string> seen_;
  std::vector<std::string> sections_;
  std::set<std::string> groups_;
  std::vector<std::pair<std::string, const toml::table*>> nested_;  // tables of each_table()
  std::vector<Alias> aliases_;
  const Alias* used_{nullptr};  // the name node() found its key under, when another one
};

template <std::size_t N>
void TomlReader::get(std::string_view section, std::string_view key, std::array<double, N>& v,
                     In unit) {
  std::vector<double> tmp;
  const auto before = error_.has_value();
  get(section, key, tmp, unit);
  if (error_.has_value() != before || !has(section, key)) return;
  if (tmp.size() != N) {
    fail(section, key, "expects an array of " + std::to_string(N) + " numbers");
    return;
  }
  for (std::size_t i = 0; i < N; ++i) v[i] = tmp[i];
}

template <std::size_t N>
void TomlReader::get(std::string_view section, std::string_view key,
                     std::vector<std::array<double, N>>& v) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const std::string name = written(section, key);
  const auto* outer = n->as_array();
  if (outer == nullptr) {
    fail_at(n->source(),
            "'" + name + "' must be an array of arrays of " + std::to_string(N) + " numbers");
    return;
  }
  std::vector<std::array<double, N>> out;
  for (const toml::node& e : *outer) {
    const auto* inner = e.as_array();
    if (inner == nullptr || inner->size() != N) {
      fail_at(e.source(), "'" + name + "' must hold arrays of " + std::to_string(N) + " numbers");
      return;
    }
    std::array<double, N> row{};
    for (std::size_t i = 0; i < N; ++i) {
      const std::optional<double> x = number(*inner->get(i));
      if (!x || !std::isfinite(*x)) {
        fail_at(inner->get(i)->source(), "'" + name + "' must hold only numbers");
        return;
      }
      if (std::fabs(*x) > kMaxMagnitude) {
        fail_at(inner->get(i)->source(), "'" + name + "' holds a number beyond +-1e15");
        return;
      }
      row[i] = *x;
    }
    out.push_back(row);
  }
  v = std::move(out);
}

template <typename Fn>
void TomlReader::each_table(std::string_view section, std::string_view key, const Fn& read) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const std::string name = std::string(section) + "." + std::string(key);
  const auto* a = n->as_array();
  if (a == nullptr) {
    fail_at(n->source(), "'" + name + "' must be an array of tables, e.g. [{ ... }, { ... }]");
    return;
  }
  for (std::size_t i = 0; i < a->size() && ok(); ++i) {
    const toml::table* t = a->get(i)->as_table();
    if (t == nullptr) {
      fail_at(a->get(i)->source(), "'" + name + "' must hold tables { key = value, ... }");
      return;
    }
    const std::string prefix = name + "[" + std::to_string(i) + "]";
    nested_.emplace_back(prefix, t);
    read(*this, prefix);
  }
}

}  // namespace spinroll::io::detail
