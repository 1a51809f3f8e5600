// Numbers as text for people to read: the report page, the figures' titles and labels, the
// command line's tables and messages. These are printf's forms (the C locale's decimal
// point), rounded for reading; the data files take number_format.hpp's forms, which read
// back exactly.
#pragma once

#include <string>

namespace spinroll::io {

/// `v` with exactly `decimals` decimals (%.*f); a value that rounds to zero is written
/// without a sign: "0.00", not "-0.00".
[[nodiscard]] std::string fixed_text(double v, int decimals);
/// `v` to at most `digits` significant digits (%.*g): "0.000123", "1.5e+07".
[[nodiscard]] std::string significant_text(double v, int digits);
/// `v` in exponent form with its sign and `decimals` decimals (%+.*e): "+1.23e-04".
[[nodiscard]] std::string exponent_text(double v, int decimals);

}  // namespace spinroll::io
