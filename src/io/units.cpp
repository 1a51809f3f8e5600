#include "spinroll/io/units.hpp"

#include "spinroll/io/error.hpp"

#include <fast_float/fast_float.h>

#include <array>
#include <cmath>
#include <numbers>

#include "io/text.hpp"

namespace spinroll::io::units {
namespace {

using D = Dimension;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kHour = 3600.0;
constexpr double kSqrtHour = 60.0;            // sqrt(3600 s)
constexpr double kStandardGravity = 9.80665;  // m/s^2, the "g" of datasheets
constexpr double kZeroCelsius = 273.15;       // K

// The first unit of each dimension is its base (scale 1, offset 0). Spellings a datasheet
// uses are listed side by side; a symbol is matched exactly (case and spaces included).
constexpr std::array kUnits{
    Unit{"rad", D::angle, 1.0},
    Unit{"mrad", D::angle, 1e-3},
    Unit{"urad", D::angle, 1e-6},
    Unit{"deg", D::angle, kDeg},
    Unit{"°", D::angle, kDeg},
    Unit{"arcmin", D::angle, kDeg / 60.0},
    Unit{"arcsec", D::angle, kDeg / 3600.0},

    Unit{"rad/s", D::rate, 1.0},
    Unit{"mrad/s", D::rate, 1e-3},
    Unit{"deg/s", D::rate, kDeg},
    Unit{"dps", D::rate, kDeg},
    Unit{"°/s", D::rate, kDeg},
    Unit{"mdeg/s", D::rate, kDeg * 1e-3},
    Unit{"mdps", D::rate, kDeg * 1e-3},
    Unit{"deg/min", D::rate, kDeg / 60.0},
    Unit{"deg/h", D::rate, kDeg / kHour},
    Unit{"deg/hr", D::rate, kDeg / kHour},
    Unit{"°/h", D::rate, kDeg / kHour},
    Unit{"rpm", D::rate, 2.0 * std::numbers::pi / 60.0},
    Unit{"rev/s", D::rate, 2.0 * std::numbers::pi},

    Unit{"rad/s/sqrt(Hz)", D::rate_density, 1.0},
    Unit{"rad/sqrt(s)", D::rate_density, 1.0},
    Unit{"rad/sqrt(h)", D::rate_density, 1.0 / kSqrtHour},
    Unit{"deg/s/sqrt(Hz)", D::rate_density, kDeg},
    Unit{"dps/sqrt(Hz)", D::rate_density, kDeg},
    Unit{"mdeg/s/sqrt(Hz)", D::rate_density, kDeg * 1e-3},
    Unit{"mdps/sqrt(Hz)", D::rate_density, kDeg * 1e-3},
    Unit{"deg/sqrt(s)", D::rate_density, kDeg},
    Unit{"deg/h/sqrt(Hz)", D::rate_density, kDeg / kHour},
    Unit{"deg/sqrt(h)", D::rate_density, kDeg / kSqrtHour},
    Unit{"deg/sqrt(hr)", D::rate_density, kDeg / kSqrtHour},
    Unit{"°/sqrt(h)", D::rate_density, kDeg / kSqrtHour},
    Unit{"°/√h", D::rate_density, kDeg / kSqrtHour},

    Unit{"rad/s/sqrt(s)", D::rate_random_walk, 1.0},
    Unit{"rad/s^2/sqrt(Hz)", D::rate_random_walk, 1.0},
    Unit{"deg/s/sqrt(s)", D::rate_random_walk, kDeg},
    Unit{"deg/s^2/sqrt(Hz)", D::rate_random_walk, kDeg},
    Unit{"deg/h/sqrt(h)", D::rate_random_walk, kDeg / kHour / kSqrtHour},
    Unit{"deg/hr/sqrt(hr)", D::rate_random_walk, kDeg / kHour / kSqrtHour},
    Unit{"deg/h^2/sqrt(Hz)", D::rate_random_walk, kDeg / (kHour * kHour)},

    Unit{"1", D::ratio, 1.0},
    Unit{"%", D::ratio, 1e-2},
    Unit{"ppm", D::ratio, 1e-6},
    Unit{"ppb", D::ratio, 1e-9},

    Unit{"1/sqrt(s)", D::ratio_random_walk, 1.0},
    Unit{"ppm/sqrt(s)", D::ratio_random_walk, 1e-6},
    Unit{"ppm/sqrt(h)", D::ratio_random_walk, 1e-6 / kSqrtHour},
    Unit{"%/sqrt(h)", D::ratio_random_walk, 1e-2 / kSqrtHour},

    // Per kelvin and per degree Celsius are the same for a coefficient (a difference).
    Unit{"1/K", D::ratio_per_kelvin, 1.0},
    Unit{"1/degC", D::ratio_per_kelvin, 1.0},
    Unit{"%/K", D::ratio_per_kelvin, 1e-2},
    Unit{"%/degC", D::ratio_per_kelvin, 1e-2},
    Unit{"%/°C", D::ratio_per_kelvin, 1e-2},
    Unit{"ppm/K", D::ratio_per_kelvin, 1e-6},
    Unit{"ppm/degC", D::ratio_per_kelvin, 1e-6},
    Unit{"ppm/°C", D::ratio_per_kelvin, 1e-6},

    Unit{"rad/s/K", D::rate_per_kelvin, 1.0},
    Unit{"rad/s/degC", D::rate_per_kelvin, 1.0},
    Unit{"deg/s/K", D::rate_per_kelvin, kDeg},
    Unit{"deg/s/degC", D::rate_per_kelvin, kDeg},
    Unit{"dps/K", D::rate_per_kelvin, kDeg},
    Unit{"dps/degC", D::rate_per_kelvin, kDeg},
    Unit{"°/s/°C", D::rate_per_kelvin, kDeg},
    Unit{"mdps/K", D::rate_per_kelvin, kDeg * 1e-3},
    Unit{"mdps/degC", D::rate_per_kelvin, kDeg * 1e-3},
    Unit{"deg/h/K", D::rate_per_kelvin, kDeg / kHour},
    Unit{"deg/h/degC", D::rate_per_kelvin, kDeg / kHour},
    Unit{"°/h/°C", D::rate_per_kelvin, kDeg / kHour},

    Unit{"rad/s/(m/s^2)", D::rate_per_acceleration, 1.0},
    Unit{"rad/s/g", D::rate_per_acceleration, 1.0 / kStandardGravity},
    Unit{"deg/s/(m/s^2)", D::rate_per_acceleration, kDeg},
    Unit{"deg/s/g", D::rate_per_acceleration, kDeg / kStandardGravity},
    Unit{"dps/g", D::rate_per_acceleration, kDeg / kStandardGravity},
    Unit{"°/s/g", D::rate_per_acceleration, kDeg / kStandardGravity},
    Unit{"mdps/g", D::rate_per_acceleration, kDeg * 1e-3 / kStandardGravity},
    Unit{"deg/h/g", D::rate_per_acceleration, kDeg / kHour / kStandardGravity},
    Unit{"°/h/g", D::rate_per_acceleration, kDeg / kHour / kStandardGravity},

    Unit{"m/s^2", D::acceleration, 1.0},
    Unit{"g", D::acceleration, kStandardGravity},
    Unit{"mg", D::acceleration, kStandardGravity * 1e-3},
    Unit{"ug", D::acceleration, kStandardGravity * 1e-6},

    Unit{"K", D::temperature, 1.0},
    Unit{"degC", D::temperature, 1.0, kZeroCelsius},
    Unit{"°C", D::temperature, 1.0, kZeroCelsius},
};

using detail::trim;

}  // namespace

std::span<const Unit> table() noexcept {
  return kUnits;
}

const Unit* find(std::string_view symbol) noexcept {
  for (const Unit& u : kUnits)
    if (u.symbol == symbol) return &u;
  return nullptr;
}

std::string_view describe(Dimension d) noexcept {
  switch (d) {
    case D::angle:
      return "an angle";
    case D::rate:
      return "an angular rate";
    case D::rate_density:
      return "a rate noise density (angle random walk)";
    case D::rate_random_walk:
      return "a rate random walk";
    case D::ratio:
      return "a ratio";
    case D::ratio_random_walk:
      return "a ratio's random walk";
    case D::ratio_per_kelvin:
      return "a ratio per kelvin";
    case D::rate_per_kelvin:
      return "a rate per kelvin";
    case D::rate_per_acceleration:
      return "a rate per specific force (g-sensitivity)";
    case D::acceleration:
      return "an acceleration";
    case D::temperature:
      return "a temperature";
  }
  return "a quantity";
}

std::string symbols(Dimension d) {
  std::string out;
  for (const Unit& u : kUnits) {
    if (u.dimension != d) continue;
    if (!out.empty()) out += ", ";
    out += u.symbol;
  }
  return out;
}

std::variant<double, std::string> convert(std::string_view text, std::string_view to) {
  const Unit* target = find(to);
  if (target == nullptr) return "internal: the key's unit '" + std::string(to) + "' is unknown";
  const std::string example = "e.g. \"1.5 " + std::string(to) + "\"";
  const std::string_view s = trim(text);
  double x = 0.0;
  const auto [end, ec] = fast_float::from_chars(s.data(), s.data() + s.size(), x);
  if (ec != std::errc() || end == s.data())
    return quote_cell(text) + " is not a number with a unit, " + example;
  if (!std::isfinite(x)) return quote_cell(text) + " is not a finite number";
  const std::string_view symbol =
      trim(std::string_view(end, static_cast<std::size_t>(s.data() + s.size() - end)));
  if (symbol.empty())
    return quote_cell(text) + " has no unit: write a number (in " + std::string(to) +
           ") or a string with its unit, " + example;
  const Unit* from = find(symbol);
  if (from == nullptr)
    return "unknown unit " + quote_cell(symbol) + " in " + quote_cell(text) + "; " +
           std::string(describe(target->dimension)) + " takes " + symbols(target->dimension);
  if (from->dimension != target->dimension)
    return quote_cell(symbol) + " is " + std::string(describe(from->dimension)) +
           ", the key takes " + std::string(describe(target->dimension)) + ": " +
           symbols(target->dimension);
  return (x * from->scale + from->offset - target->offset) / target->scale;
}

}  // namespace spinroll::io::units
