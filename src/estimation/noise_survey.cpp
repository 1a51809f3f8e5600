#include "spinroll/estimation/noise_survey.hpp"

#include <algorithm>
#include <cmath>

#include "spinroll/core/angle.hpp"

namespace spinroll {

using io::Channel;

void NoiseSurvey::add(const io::LogRow& row) {
  const double t = row.t_s;
  if (row.has(Channel::light_1)) light_[0].add(t, row[Channel::light_1]);
  if (row.has(Channel::light_2)) light_[1].add(t, row[Channel::light_2]);
  if (row.has(Channel::acc_y)) acc_[0].add(t, row[Channel::acc_y]);
  if (row.has(Channel::acc_z)) acc_[1].add(t, row[Channel::acc_z]);
  if (row.has(Channel::gyro_x)) {
    const double g = row[Channel::gyro_x];
    gyro_.add(t, g);
    if (!have_gyro_) first_gyro_t_ = t;
    if (have_gyro_) {
      gyro_dt_.push_back(t - last_gyro_t_);
      gyro_angle_ += 0.5 * (g + last_gyro_) * (t - last_gyro_t_);
    }
    have_gyro_ = true;
    last_gyro_t_ = t;
    last_gyro_ = g;
  }
  if (row.has(Channel::mag_y) && row.has(Channel::mag_z) && have_gyro_) {
    const auto m = cal_.apply(row[Channel::mag_y], row[Channel::mag_z]);
    const double r = std::hypot(m[0], m[1]);
    if (!(r > 0.0)) return;
    // The gyro angle at this instant (rate held since the last gyro sample).
    const double gyro_angle = gyro_angle_ + last_gyro_ * (t - last_gyro_t_);
    // The magnetometer roll minus the raw gyro angle drifts smoothly (gyro errors):
    // followed continuously across revolutions, what is not smooth in it is noise.
    double residual = wrap_pi(magnetometer_roll(m[0], m[1]) - gyro_angle);
    if (have_mag_) residual = last_residual_ + wrap_pi(residual - last_residual_);
    have_mag_ = true;
    last_residual_ = residual;
    mag_angle_.add(t, residual);
    if (delay_.samples() == 0) delay_.reset(first_gyro_t_, 0.0);
    delay_.add(t, gyro_angle, last_gyro_, residual);
    mag_radius_.add(t, r);
    radius_sum_ += r;
    ++radius_count_;
  }
}

NoiseLevels NoiseSurvey::result() const {
  NoiseLevels n;
  n.gyro_samples = gyro_.samples();
  n.mag_samples = mag_angle_.samples();
  n.gyro_sigma_rad_s = gyro_.sigma();
  if (!gyro_dt_.empty()) {
    std::vector<double> dt = gyro_dt_;
    const auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
    std::nth_element(dt.begin(), mid, dt.end());
    n.gyro_dt_s = *mid;
  }
  n.mag_angle_sigma_rad = mag_angle_.sigma();
  n.light_sigma = {light_[0].sigma(), light_[1].sigma()};
  n.acc_sigma = {acc_[0].sigma(), acc_[1].sigma()};
  n.mag_radial_sigma = mag_radius_.sigma();
  if (radius_count_ > 0) n.mag_field_strength = radius_sum_ / static_cast<double>(radius_count_);
  if (const auto f = delay_.fit()) {
    n.mag_delay_s = f->delay_s;
    n.mag_delay_sigma_s = f->sigma_s;
  }
  return n;
}

}  // namespace spinroll
