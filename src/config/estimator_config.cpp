#include "spinroll/config/estimator_config.hpp"

#include <type_traits>
#include <vector>

#include "io/toml_reader.hpp"
#include "spinroll/config/estimator_keys.hpp"

namespace spinroll::config {
namespace {

using In = io::detail::TomlReader::In;

static_assert(kMaxKeyMagnitude == io::detail::TomlReader::kMaxMagnitude);

/// The other names of the keys (docs/formats.md section 6), from the table.
const std::vector<io::detail::TomlReader::Alias>& aliases() {
  static const std::vector<io::detail::TomlReader::Alias> list = [] {
    std::vector<io::detail::TomlReader::Alias> a;
    for (const EstimatorKey& k : estimator_keys())
      for (const KeyAlias& other : k.aliases)
        a.push_back({k.section, other.name, k.name, other.needs_unit});
    return a;
  }();
  return list;
}

void read_key(io::detail::TomlReader& r, const EstimatorKey& k, EstimatorSettings& s) {
  KeyValue v = k.get(s);
  if (!k.reset_word.empty()) v = std::string(k.reset_word);
  // The calibration is "fixed" by default when the file gives offset or soft_iron.
  if (k.section == "magnetometer" && k.name == "calibration" &&
      (r.has("magnetometer", "offset") || r.has("magnetometer", "soft_iron")))
    v = std::string("fixed");
  const In unit{k.unit_strings ? k.unit : std::string_view()};
  std::visit(
      [&](auto& x) {
        using T = std::remove_cvref_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::optional<double>>) {
          r.get(k.section, k.name, x, unit, k.lo, k.hi, k.lo_open);
        } else if constexpr (std::is_same_v<T, int>) {
          r.get(k.section, k.name, x, static_cast<long>(k.lo), static_cast<long>(k.hi));
        } else if constexpr (std::is_same_v<T, std::string>) {
          r.get(k.section, k.name, x, k.words);
        } else if constexpr (std::is_same_v<T, std::array<bool, 2>>) {
          // Light sensors by number.
          std::vector<double> sensors;
          r.get(k.section, k.name, sensors);
          if (!r.ok() || !r.has(k.section, k.name)) return;
          x = {false, false};
          for (const double n : sensors) {
            if (n != 1.0 && n != 2.0) {
              r.fail(k.section, k.name, "lists light sensors by number: [1], [2] or [1, 2]");
              return;
            }
            x[n == 1.0 ? 0 : 1] = true;
          }
        } else {
          r.get(k.section, k.name, x);  // bool, 2 or 4 numbers
        }
      },
      v);
  k.set(s, v);
}

}  // namespace

std::optional<io::Error> load_estimator_config(const std::string& path, EstimatorSettings& s) {
  io::detail::TomlReader r(path);
  if (!r.ok()) return r.error();
  r.aliases(aliases());
  r.sections(estimator_sections());
  for (const EstimatorKey& k : estimator_keys()) read_key(r, k, s);
  r.finish();
  if (!r.ok()) return r.error();

  if (auto msg = s.timing.validate()) {
    r.fail_check(*msg);
    return r.error();
  }
  if (auto msg = s.validate()) {
    r.fail_check(*msg);
    return r.error();
  }
  return std::nullopt;
}

}  // namespace spinroll::config
