// The trajectory-conditions builder: integrates the rigid body under its torques and
// produces the sensor samples of a scenario, one log row at a time (constant memory).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "spinroll/io/error.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/sim/random.hpp"
#include "spinroll/sim/rigid_body.hpp"
#include "spinroll/sim/scenario.hpp"
#include "spinroll/sim/sensors.hpp"

namespace spinroll::sim {

/// The fields the body sits in, in the reference frame of docs/formats.md section 1.
struct ReferenceFields {
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -9.80665};  ///< gravity acceleration (points down)
  Eigen::Vector3d magnetic{0.0, 1.0, 0.0};           ///< magnetic field, output unit
};

/// The scenario's fields: WGS84 normal gravity at the site and the magnetic field (the
/// explicit vector, or the WMM at the site for `field_source = wmm`, read from the file
/// the scenario names or from `default_wmm_file`).
[[nodiscard]] std::optional<io::Error> reference_fields(const Scenario& scenario,
                                                        const std::string& default_wmm_file,
                                                        ReferenceFields& fields);

class Simulator {
 public:
  /// `seed` chooses the noise (and, unless the scenario sets them, the parameter and
  /// truth seeds); the scenario must be valid (Scenario::validate()).
  Simulator(const Scenario& scenario, std::uint64_t seed, const ReferenceFields& fields);
  /// With the scenario's explicit magnetic field and gravity at the site.
  Simulator(const Scenario& scenario, std::uint64_t seed);

  /// The next row in time order (the order of the time stamps: of arrival when a host
  /// stamps the samples); false after the last one.
  bool next(io::LogRow& row);

  /// Columns this simulator writes, in order.
  [[nodiscard]] std::vector<io::Channel> columns() const;
  /// The sensor parameters drawn for this run (parameter seed).
  [[nodiscard]] double gyro_bias_rad_s() const noexcept { return gyro_bias_; }
  [[nodiscard]] double gyro_scale_error() const noexcept { return gyro_scale_; }
  [[nodiscard]] const RigidBodyState& state() const noexcept { return body_; }
  [[nodiscard]] const ReferenceFields& fields() const noexcept { return fields_; }

 private:
  // A sensor sampled on rows of its own: its rate does not divide the logger's, or it has a
  // sampling phase.
  struct OwnSchedule {
    bool own{false};
    std::uint64_t n{0};  // the next sample's index
    double rate_hz{0};
    double phase_s{0};
    [[nodiscard]] double next_s() const noexcept {
      return phase_s + static_cast<double>(n) / rate_hz;
    }
  };
  enum OwnSensor : std::size_t {
    kOwnGyro,
    kOwnAccelerometer,
    kOwnMagnetometer,
    kOwnLight,
    kSensors
  };

  bool next_sample(io::LogRow& row);
  bool next_tick_row(io::LogRow& row);
  /// Applies the scenario's faults to a row; false when no sensor cell is left in it.
  bool inject_faults(io::LogRow& row);
  bool next_arrival(io::LogRow& row);
  void advance_to(double t_end);
  void sense(const TruthSample& truth, double h);
  void emit_tick(io::LogRow& row);
  void emit_own(io::LogRow& row, double t);
  void sample_gyro(io::LogRow& row, double t, double dt_s, bool first);
  void sample_accelerometer(io::LogRow& row, double t);
  void sample_magnetometer(io::LogRow& row, double t);
  void sample_light(io::LogRow& row, double t);
  void sample_truth(io::LogRow& row, double t);
  [[nodiscard]] double next_own_s() const noexcept;
  [[nodiscard]] const SensorChain& chain(std::size_t sensor) const noexcept;
  [[nodiscard]] Eigen::Vector3d body_torque(double t, const RigidBodyState& x) const;
  [[nodiscard]] double spin_torque(double t) const;

  Scenario s_;
  ReferenceFields fields_;
  Random truth_rng_;
  Random gyro_noise_, acc_noise_, mag_noise_, light_noise_, encoder_noise_, stamp_noise_;

  // truth
  RigidBodyState body_;
  Eigen::Vector3d inertia_;
  double t_{0};
  double roll_unwrapped_{0};
  double last_twist_{0};
  double torque_noise_{0};  // low-passed random torque, held over a tick
  Eigen::Vector3d rate_dot_{Eigen::Vector3d::Zero()};

  // sensors
  double gyro_bias_{0}, gyro_scale_{0}, gyro_rrw_{0}, gyro_gm_{0};
  // The g-sensitivity's and the temperature's part of the bias and the scale-factor error
  // at the last gyro sample (GyroModel::has_environment_terms()).
  double gyro_env_bias_{0}, gyro_env_scale_{0};
  AnalogueChain<1> gyro_chain_;
  AnalogueChain<1> gyro_g_chain_;  // the g-sensitive rate error, through the gyro's chain
  AnalogueChain<2> acc_chain_;
  AnalogueChain<3> mag_chain_;
  AnalogueChain<2> light_chain_;
  // The light source's direction in the reference frame and the sensors' normals in the
  // body, fixed by the scenario: worked out once.
  Eigen::Vector3d light_source_ref_{Eigen::Vector3d::Zero()};
  std::array<Eigen::Vector3d, 2> light_normals_b_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double mag_sigma_{0};
  std::int64_t encoder_count_{0};
  double encoder_prev_roll_{0};

  double gyro_dlpf_{0};
  bool gyro_dlpf_started_{false};
  std::array<OwnSchedule, kSensors> own_{};

  std::uint64_t tick_{0};
  std::uint64_t ticks_{0};
  double rate_bound_{0.0};  // Scenario::rate_bound_rad_s()
  double stiffness_{0.0};   // Scenario::stiffness_per_s()
  std::uint64_t gyro_every_{1}, acc_every_{1}, mag_every_{1}, light_every_{1}, encoder_every_{1};
  double last_stamp_{-1e300};
  // Each fault's hold for `stuck`: the sensor's cells at the fault's first sample.
  std::vector<std::array<double, 3>> fault_hold_;
  std::vector<std::uint8_t> fault_held_;
  std::deque<io::LogRow> pending_;  // encoder edge rows before the next tick

  // The host logger: each device's FIFO (gyro and accelerometer, magnetometer, light,
  // encoder) holds the samples taken and not yet read, stamped with their instant.
  Random host_rng_;
  std::array<std::deque<io::LogRow>, 4> fifo_;
  std::deque<io::LogRow> arrived_;
  double next_read_s_{0};  // simulation time of the next read
  double last_sample_s_{-1e300};
  bool samples_done_{false};
};

}  // namespace spinroll::sim
