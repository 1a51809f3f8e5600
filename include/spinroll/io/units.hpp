// Values written with a unit, as datasheets give them: "0.15 deg/sqrt(h)", "3 deg/h",
// "500 ppm". A configuration or scenario key names its own unit (`bias_rad_s`,
// `arw_rad_s_sqrt_hz`); a TOML number is in that unit, and a string "<number> <unit>" is
// converted to it when its unit measures the same kind of quantity (its dimension).
// docs/formats.md section 6 lists the units of each dimension.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>

namespace spinroll::io::units {

/// The kinds of quantity a key can hold; each has its SI (or dimensionless) base unit.
enum class Dimension {
  angle,                  ///< rad
  rate,                   ///< rad/s
  rate_density,           ///< rad/s/sqrt(Hz): white rate noise, angle random walk
  rate_random_walk,       ///< rad/s/sqrt(s): bias (rate) random walk
  ratio,                  ///< 1: scale-factor errors, clock drift
  ratio_random_walk,      ///< 1/sqrt(s): scale-factor random walk
  ratio_per_kelvin,       ///< 1/K: temperature coefficient of a scale factor
  rate_per_kelvin,        ///< rad/s/K: temperature coefficient of a bias
  rate_per_acceleration,  ///< rad/s/(m/s^2): g-sensitivity
  acceleration,           ///< m/s^2
  temperature,            ///< K (affine: degC has an offset)
};

/// A unit: `value_in_base = value * scale + offset`.
struct Unit {
  std::string_view symbol;
  Dimension dimension;
  double scale;
  double offset{0.0};
};

/// Every unit spinroll reads, a few spellings of each (the first of a dimension is its base).
[[nodiscard]] std::span<const Unit> table() noexcept;

/// The unit written `symbol` (exactly, e.g. "deg/sqrt(h)"), if known.
[[nodiscard]] const Unit* find(std::string_view symbol) noexcept;

/// The name of a dimension for messages, e.g. "a rate".
[[nodiscard]] std::string_view describe(Dimension d) noexcept;

/// The symbols of a dimension's units, "rad/s, deg/s, deg/h, ...", for messages.
[[nodiscard]] std::string symbols(Dimension d);

/// `text` ("<number> <unit>", spaces optional between them) converted to the unit `to`
/// (the key's own unit, which must be in table()); else a message saying what is wrong
/// with it (no number, an unknown unit, a unit of another dimension).
[[nodiscard]] std::variant<double, std::string> convert(std::string_view text, std::string_view to);

}  // namespace spinroll::io::units
