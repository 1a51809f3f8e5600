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
    if (have_gyro_) gyro_dt_.push_back(t - last_gyro_t_);
    have_gyro_ = true;
    last_gyro_t_ = t;
  }
  // The magnetometer roll minus the raw gyro angle drifts smoothly (gyro errors):
  // followed continuously across revolutions, what is not smooth in it is noise.
  if (const auto m = drift_.add(row)) {
    // After a gap the residual starts afresh: no difference is taken across it.
    if (m->segment_start) mag_angle_.restart();
    mag_angle_.add(t, m->residual_rad);
    mag_radius_.add(t, m->radius);
    radius_sum_ += m->radius;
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
  n.gyro_per_magnetometer = drift_.gyro_per_magnetometer();
  n.gaps = drift_.gaps();
  if (const auto f = drift_.regression().fit()) {
    n.mag_delay_s = f->delay_s;
    n.mag_delay_sigma_s = f->sigma_s;
  }
  return n;
}

}  // namespace spinroll
