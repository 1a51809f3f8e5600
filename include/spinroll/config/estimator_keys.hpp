// The keys of the estimator configuration (docs/formats.md section 4), in one table: each
// key's section, name, other names, unit, range and place in EstimatorSettings. The loader
// (estimator_config.hpp) reads the keys it lists, in its order; the report writes its
// effective configuration from it; a test checks the key tables of docs/formats.md against it.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "spinroll/estimation/settings.hpp"

namespace spinroll::config {

/// A key's value as EstimatorSettings holds it: a number, an optional number (absent:
/// measured or not used), an integer, a bool, a word (string keys), 2 or 4 numbers, or
/// a choice of the two light sensors (written as the list of their numbers).
using KeyValue = std::variant<double, std::optional<double>, int, bool, std::string,
                              std::array<double, 2>, std::array<double, 4>, std::array<bool, 2>>;

/// Another name of a key (docs/formats.md section 6.2).
struct KeyAlias {
  std::string_view name{};
  bool needs_unit{false};  ///< takes only a string with a unit (a datasheet's "arw")
};

/// The largest magnitude of a number key that gives no range of its own.
inline constexpr double kMaxKeyMagnitude = 1e15;

struct EstimatorKey {
  std::string_view section{};
  std::string_view name{};
  /// The value's unit as docs/formats.md section 4 lists it ("" none).
  std::string_view unit{};
  /// A string "<number> <unit>" of the same kind is converted to `unit`, a symbol of
  /// units::table() (docs/formats.md section 6.3).
  bool unit_strings{false};
  /// Range of a number or integer: [lo, hi], (lo, hi] with lo_open.
  double lo{-kMaxKeyMagnitude};
  double hi{kMaxKeyMagnitude};
  bool lo_open{false};
  /// A string key's words.
  std::span<const std::string_view> words{};
  std::span<const KeyAlias> aliases{};
  /// The word a string key takes when the file does not give it ("": the value it has).
  std::string_view reset_word{};
  /// Place in the report's effective configuration (1, 2, ...); 0: not listed there.
  int report_order{0};
  KeyValue (*get)(const EstimatorSettings&){nullptr};
  /// Sets the value; `v` holds the alternative get() returns.
  void (*set)(EstimatorSettings&, const KeyValue& v){nullptr};

  /// "section.key".
  [[nodiscard]] std::string dotted() const {
    return std::string(section) + "." + std::string(name);
  }
};

/// Every key, in the order the loader reads them (the first error in that order is the
/// one reported).
[[nodiscard]] std::span<const EstimatorKey> estimator_keys() noexcept;
/// The sections of the configuration.
[[nodiscard]] std::span<const std::string_view> estimator_sections() noexcept;
/// The key `section.name` (not an alias), or nullptr.
[[nodiscard]] const EstimatorKey* find_estimator_key(std::string_view section,
                                                     std::string_view name) noexcept;

}  // namespace spinroll::config
