// Internal: strict reading of TOML files into settings structs. Every key that is
// read is checked for type and range; any key left unread is reported as unknown,
// with its line, so a typo never goes unnoticed. The first error wins.
#pragma once

#include <toml++/toml.h>

#include <array>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/io/error.hpp"

namespace spinroll::io::detail {

class TomlReader {
 public:
  /// Parses `path`; on failure error() is set.
  explicit TomlReader(const std::string& path);

  [[nodiscard]] bool ok() const noexcept { return !error_.has_value(); }
  [[nodiscard]] const std::optional<Error>& error() const noexcept { return error_; }
  [[nodiscard]] const toml::table& root() const noexcept { return root_; }

  /// Known sections: any other top-level key is an error.
  void sections(std::initializer_list<std::string_view> names);
  [[nodiscard]] bool has(std::string_view section) const;
  [[nodiscard]] bool has(std::string_view section, std::string_view key) const;

  /// Typed getters of `section.key`; the value is left as it is when the key is absent.
  void get(std::string_view section, std::string_view key, double& v,
           double lo = -1e300, double hi = 1e300, bool lo_open = false);
  void get(std::string_view section, std::string_view key, std::optional<double>& v,
           double lo = -1e300, double hi = 1e300, bool lo_open = false);
  void get(std::string_view section, std::string_view key, int& v, long lo, long hi);
  void get(std::string_view section, std::string_view key, std::uint64_t& v);
  void get(std::string_view section, std::string_view key, bool& v);
  void get(std::string_view section, std::string_view key, std::string& v,
           std::initializer_list<std::string_view> allowed = {});
  template <std::size_t N>
  void get(std::string_view section, std::string_view key, std::array<double, N>& v);
  void get(std::string_view section, std::string_view key, std::vector<double>& v);

  /// After all getters: reports the first key that no getter asked for.
  void finish();

  /// An error located at `section.key` (or the file when not found).
  void fail(std::string_view section, std::string_view key, const std::string& message);

 private:
  const toml::node* node(std::string_view section, std::string_view key);
  [[nodiscard]] std::optional<double> number(const toml::node& n) const;
  void fail_at(const toml::source_region& where, const std::string& message);

  std::string path_;
  toml::table root_;
  std::optional<Error> error_;
  std::set<std::string> seen_;
  std::vector<std::string> sections_;
};

template <std::size_t N>
void TomlReader::get(std::string_view section, std::string_view key, std::array<double, N>& v) {
  std::vector<double> tmp;
  const auto before = error_.has_value();
  get(section, key, tmp);
  if (error_.has_value() != before || !has(section, key)) return;
  if (tmp.size() != N) {
    fail(section, key, "expects an array of " + std::to_string(N) + " numbers");
    return;
  }
  for (std::size_t i = 0; i < N; ++i) v[i] = tmp[i];
}

}  // namespace spinroll::io::detail
