// An estimate read forward in time and interpolated to the times of a reference (the
// encoder's edges, docs/formats.md section 5.2): the one cursor behind
// `spinroll evaluate --reference encoder` and the plots' edge errors.
#pragma once

#include <optional>
#include <string>

#include "spinroll/io/error.hpp"
#include "spinroll/io/estimate_reader.hpp"

namespace spinroll::eval {

/// The estimate at a time between two of its rows.
struct EstimateAt {
  double roll_rad{0};               ///< linear between the rows in the continuous roll
  std::optional<double> sigma_rad;  ///< linear in roll_sigma, when both rows have it
  /// The two rows around the time: the roll change and the time from one to the other.
  double row_roll_change_rad{0};
  double row_interval_s{0};
};

/// Reads an estimate (docs/formats.md section 3: `roll_unwrapped`, else `roll`) once, in
/// time order, and interpolates it linearly to increasing times.
class EstimateCursor {
 public:
  [[nodiscard]] std::optional<io::Error> open(const std::string& path);

  /// The estimate at `t_s`, between the last row before it and the first row at or after
  /// it: nothing when `t_s` is at or before the first row's time or after the last row's.
  /// `t_s` must not decrease from one call to the next. On a read error returns nothing
  /// and sets `error`.
  std::optional<EstimateAt> at(double t_s, std::optional<io::Error>& error);

 private:
  io::EstimateReader est_;
  io::EstimateSample prev_, cur_;
  bool have_prev_{false}, have_cur_{false}, done_{false};
};

}  // namespace spinroll::eval
