#include "spinroll/eval/estimate_cursor.hpp"

namespace spinroll::eval {

std::optional<io::Error> EstimateCursor::open(const std::string& path) {
  return est_.open(path, {.unwrapped = true, .times_only = false});
}

std::optional<EstimateAt> EstimateCursor::at(double t_s, std::optional<io::Error>& error) {
  // Advance to the first row at or after t_s.
  while (!done_ && (!have_cur_ || cur_.t_s < t_s)) {
    if (have_cur_) {
      prev_ = cur_;
      have_prev_ = true;
    }
    have_cur_ = est_.next(cur_, error);
    if (!have_cur_) {
      done_ = true;
      if (error) return std::nullopt;
    }
  }
  if (!have_cur_ || !have_prev_ || t_s < prev_.t_s) return std::nullopt;
  const double w = cur_.t_s > prev_.t_s ? (t_s - prev_.t_s) / (cur_.t_s - prev_.t_s) : 0.0;
  EstimateAt a;
  a.roll_rad = prev_.roll_rad + w * (cur_.roll_rad - prev_.roll_rad);
  if (prev_.sigma_rad && cur_.sigma_rad)
    a.sigma_rad = *prev_.sigma_rad + w * (*cur_.sigma_rad - *prev_.sigma_rad);
  a.row_roll_change_rad = cur_.roll_rad - prev_.roll_rad;
  a.row_interval_s = cur_.t_s - prev_.t_s;
  return a;
}

}  // namespace spinroll::eval
