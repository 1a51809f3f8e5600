// A simulation scenario (the paper's "trajectory conditions builder"): the rigid body
// and the torques that drive it, where it is on Earth and how its spin axis points,
// the field it sits in, and the sensors with their error models. Read from TOML by
// config/scenario_file.hpp; every key is documented in docs/scenario.md.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace spinroll::sim {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A scalar function of time: the torque about an axis, N m.
struct TorqueProfile {
  enum class Kind { constant, sine, steps, ramp, table };
  Kind kind{Kind::sine};
  double mean_n_m{0.15};
  double amplitude_n_m{0.03};  ///< sine amplitude
  double frequency_hz{0.1};    ///< sine frequency
  double phase_rad{0.0};
  /// steps: [time_s, torque] pairs, each torque held from its time on (mean before the first);
  /// ramp and table: [time_s, torque] points joined by straight lines, held at the ends.
  std::vector<std::array<double, 2>> points;

  [[nodiscard]] double at(double t_s) const noexcept;
};

/// Rigid body: Euler's equations J w' = tau - w x (J w) with a diagonal inertia tensor in
/// body axes, spin axis x.
struct Body {
  std::array<double, 3> inertia_kg_m2{1e-3, 2e-3, 2e-3};  ///< [Jxx, Jyy, Jzz]
  double friction_n_m_s{1e-3};           ///< viscous friction/drag about the spin axis
  double transverse_damping_n_m_s{0.0};  ///< viscous damping of the transverse rates
  double initial_rate_rad_s{150.0};      ///< spin rate at t = 0
  std::array<double, 2> initial_transverse_rate_rad_s{0.0, 0.0};  ///< [w_y, w_z] at t = 0
  double initial_roll_rad{0.0};
  /// Rotation per integration step at most this (RK4 sub-steps chosen per sample).
  double max_step_rad{0.02};
};

struct Torques {
  TorqueProfile spin{};  ///< about body x
  /// Transverse torques about body y and z (nutation, coning): amplitude of a sine at
  /// `transverse_frequency_hz`, 90 degrees apart, so a constant torque rotates with the body.
  double transverse_amplitude_n_m{0.0};
  double transverse_frequency_hz{0.0};
  /// Random torque about the spin axis (truth seed): white noise of this 1-sigma per
  /// sample, low-passed at `noise_corner_hz`.
  double noise_n_m{0.0};
  double noise_corner_hz{1.0};
};

/// Where the body is and how its spin axis points.
struct Site {
  double latitude_deg{48.0};
  double longitude_deg{11.0};
  double height_m{500.0};
  double decimal_year{2026.5};
  double axis_azimuth_deg{0.0};    ///< spin axis direction, clockwise from north
  double axis_elevation_deg{0.0};  ///< up from the horizon (0: horizontal axis)
};

/// What every sensor shares: sampling and the analogue/digital chain.
struct SensorChain {
  bool enabled{true};
  /// Sample rate. A sensor whose rate divides the logger rate and whose phase is 0 samples
  /// on the logger's ticks; any other sensor writes rows of its own.
  double rate_hz{1000.0};
  /// Sample instants `phase_s + n / rate_hz`, n = 0, 1, ... (0 <= phase_s < 1 / rate_hz).
  double phase_s{0.0};
  double latency_s{0.0};   ///< the sample reports the signal this long before its time stamp
  double lowpass_hz{0.0};  ///< first-order anti-alias filter corner, 0: none
  double range{kInf};      ///< saturation at +-range (sensor units: rad/s, m/s^2, ...)
  double lsb{0.0};         ///< quantisation step (sensor units), 0: none
};

struct GyroModel {
  SensorChain chain{};
  /// What a sample reports: the rate at its instant, or the mean rate over the sample
  /// interval ending at it (a delta-angle output divided by the interval: it lags the
  /// instantaneous rate by half a sample).
  enum class Output { rate, interval_mean };
  Output output{Output::rate};
  /// First-order digital low-pass filter on the output samples (after noise), corner in Hz,
  /// 0: none. Its group delay at low frequencies is (1 - a) / a samples with
  /// a = 1 - exp(-2 pi f_c / rate_hz).
  double digital_lowpass_hz{0.0};
  double bias_rad_s{0.01};                       ///< zero bias b
  double bias_sigma_rad_s{0.0};                  ///< parameter perturbation of b (parameter seed)
  double scale_error{-0.05};                     ///< scale-factor error k
  double scale_sigma{0.0};                       ///< parameter perturbation of k
  double noise_sigma_rad_s{0.0316227766016838};  ///< per-sample white noise (angle random walk)
  double rate_random_walk{0.0};  ///< bias random walk, rad/s/sqrt(s) (key bias_rw_rad_s_sqrt_s)
  double bias_instability_rad_s{0.0};                ///< first-order Gauss-Markov bias, 1-sigma
  double bias_correlation_s{100.0};                  ///< ... and its correlation time
  std::array<double, 2> misalignment_rad{0.0, 0.0};  ///< sensitivity to w_y, w_z
  /// g-sensitivity (MATLAB gyroparams "AccelerationBias"): the rate error per specific force
  /// [f_x, f_y, f_z] at the gyro, body axes, added to the bias: rad/s per m/s^2.
  std::array<double, 3> g_sensitivity_rad_s_per_m_s2{0.0, 0.0, 0.0};
  /// Where the gyro sits in body axes (its specific force: gravity, centripetal, tangential).
  std::array<double, 3> position_m{0.0, 0.0, 0.0};
  /// Temperature coefficients ("TemperatureBias", "TemperatureScaleFactor"): with the
  /// scenario's temperature T, b + bias_temperature (T - T_ref) and k + scale_temperature
  /// (T - T_ref); bias_rad_s and scale_error hold at the reference temperature T_ref.
  double bias_temperature_rad_s_per_k{0.0};
  double scale_error_temperature_per_k{0.0};
  double reference_temperature_degc{25.0};

  /// Whether the bias depends on the specific force or the temperature.
  [[nodiscard]] bool has_environment_terms() const noexcept {
    return g_sensitivity_rad_s_per_m_s2 != std::array<double, 3>{0.0, 0.0, 0.0} ||
           bias_temperature_rad_s_per_k != 0.0 || scale_error_temperature_per_k != 0.0;
  }
};

/// The temperature of the sensors over the run: `start_degc` at t = 0, changing linearly
/// to `end_degc` at the end of the run (the same: constant), held outside.
struct Temperature {
  double start_degc{25.0};
  std::optional<double> end_degc;

  [[nodiscard]] double at(double t_s, double duration_s) const noexcept {
    const double end = end_degc.value_or(start_degc);
    if (!(duration_s > 0.0) || end == start_degc) return start_degc;
    const double u = t_s <= 0.0 ? 0.0 : t_s >= duration_s ? 1.0 : t_s / duration_s;
    return start_degc + (end - start_degc) * u;
  }
};

struct AccelerometerModel {
  SensorChain chain{.enabled = false};
  std::array<double, 3> position_m{0.0, 0.01, 0.0};  ///< sensitive point in body axes
  std::array<double, 2> bias_m_s2{0.0, 0.0};         ///< [y, z]
  std::array<double, 2> scale_error{0.0, 0.0};
  double noise_sigma_m_s2{0.05};  ///< per-sample white noise
};

/// A field added to the magnetometer's, fixed in the reference or the body frame,
/// switched on in a time window or periodically.
struct FieldDisturbance {
  bool body_fixed{false};
  std::array<double, 3> field{0.0, 0.0, 0.0};
  double start_s{0.0};
  double end_s{kInf};
  double period_s{0.0};  ///< > 0: on for `duty` of every period within [start, end)
  double duty{0.5};
};

struct MagnetometerModel {
  SensorChain chain{};
  bool axial{false};  ///< also write mag_x
  /// "explicit": the field below, in the reference frame; "wmm": the Earth's field
  /// from the WMM coefficients at the site, rotated into the reference frame.
  enum class FieldSource { explicit_vector, wmm };
  FieldSource field_source{FieldSource::explicit_vector};
  std::array<double, 3> field{0.0, 1.0, 0.0};  ///< explicit field [x, y, z], reference frame
  std::string wmm_file{};    ///< WMM.COF path for "wmm" (default: data/wmm2025/WMM.COF)
  double unit_per_nT{1e-3};  ///< "wmm": output unit per nT (1e-3: microtesla)
  std::array<double, 3> hard_iron{0.0, 0.0, 0.0};              ///< body-fixed offset
  std::array<double, 9> soft_iron{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< body-frame map, row-major
  double noise_relative{0.01};  ///< per-component noise, fraction of the transverse field
  std::vector<FieldDisturbance> disturbances;
  std::array<double, 3> motor_field_per_n_m{0.0, 0.0, 0.0};  ///< reference-fixed, x spin torque
};

struct LightModel {
  SensorChain chain{.enabled = false};
  double source_angle_deg{0.0};      ///< source direction in the reference transverse plane
  double source_elevation_deg{0.0};  ///< out of the transverse plane, toward +x
  std::array<double, 2> sensor_angles_deg{0.0, 90.0};  ///< body angles of light_1, light_2
  /// "sinusoid": offset + amplitude (1 + cos theta) / 2 (a broad source);
  /// "cosine": amplitude max(0, cos theta) within the field of view;
  /// "pulse": amplitude exp(-theta^2 / (2 width^2)) (a narrow source, a slit).
  enum class Response { sinusoid, cosine, pulse };
  Response response{Response::sinusoid};
  double amplitude{1.0};
  double ambient{0.1};  ///< constant light level added to both sensors
  double fov_deg{180.0};
  double pulse_width_deg{10.0};
  double noise_relative{0.01};                    ///< per-sample noise, fraction of the amplitude
  std::vector<std::array<double, 2>> occlusions;  ///< [start_s, end_s]: the source is hidden
  std::vector<std::array<double, 3>> glare;       ///< [start_s, end_s, level]: extra light
};

struct EncoderModel {
  bool enabled{false};
  int counts_per_rev{24};
  double zero_deg{0.0};  ///< the encoder's zero relative to the roll zero
  bool edges{false};     ///< false: count sampled at `rate_hz`; true: a row at each edge
  double rate_hz{1000.0};
  double edge_jitter_s{0.0};  ///< edge time-stamp noise (edge rows)
};

/// A host logger that reads the sensors' FIFOs in bursts and stamps every sample with
/// the host's clock when it arrives. The sensors sample on the simulation's time base;
/// the host reads at instants `read_interval_s` apart (uniform in [min, max], host seed
/// stream), each device's FIFO in turn (the gyro and accelerometer, the magnetometer, the
/// light sensors, the encoder), every sample taken before that FIFO's read began, oldest
/// first, `sample_read_s` apart. Its clock reads `clock_offset_s + t (1 + clock_drift_ppm
/// 1e-6)` at simulation time t.
struct HostModel {
  bool enabled{false};
  std::array<double, 2> read_interval_s{0.02, 0.06};
  double sample_read_s{20e-6};
  double clock_drift_ppm{0.0};
  double clock_offset_s{0.0};

  /// The host clock at simulation time t.
  [[nodiscard]] double clock(double t_s) const noexcept {
    return clock_offset_s + t_s * (1.0 + clock_drift_ppm * 1e-6);
  }
};

/// A sensor fault injected into the log (fault injection: every defect a real log has, with
/// the truth kept). The fault holds over [start_s, start_s + duration_s) of the samples'
/// instants; `sensor` names whose channels it affects.
struct SensorFault {
  enum class Sensor : std::uint8_t { gyro, accelerometer, magnetometer, light };
  enum class Kind : std::uint8_t {
    gap,     ///< the sensor's samples are missing (a row left with no sensor cell is not written)
    stuck,   ///< the sensor repeats the sample it gave at the fault's start
    scale,   ///< the samples are multiplied by `factor` (a wrong unit: 57.29578 for deg/s)
    invert,  ///< the samples change sign (a wrong axis sign)
    swap,    ///< the transverse axes are swapped (y <-> z: magnetometer, accelerometer)
  };
  Sensor sensor{Sensor::gyro};
  Kind kind{Kind::gap};
  double start_s{0.0};
  double duration_s{kInf};
  double factor{1.0};  ///< for `scale`

  [[nodiscard]] bool active(double t_s) const noexcept {
    return t_s >= start_s && t_s - start_s < duration_s;
  }
};

struct Scenario {
  std::string name;
  double duration_s{60.0};
  double rate_hz{1000.0};          ///< logger tick rate: every sensor's rate divides it
  double timestamp_jitter_s{0.0};  ///< noise on the written time stamps (sampling stays regular)
  std::uint64_t seed{0};           ///< noise seed (--seed overrides)
  std::optional<std::uint64_t> parameter_seed;  ///< default: derived from the seed
  std::optional<std::uint64_t> truth_seed;      ///< default: derived from the seed
  Body body;
  Torques torque;
  Site site;
  GyroModel gyro;
  AccelerometerModel accelerometer;
  MagnetometerModel magnetometer;
  LightModel light;
  EncoderModel encoder;
  HostModel host;
  Temperature temperature;
  /// Faults injected into the sensors' samples, in the order given (`[[gyro.faults]]`, ...).
  std::vector<SensorFault> faults;
  bool gravity{true};  ///< accelerometers see gravity (WGS84 normal gravity at the site)
  bool write_truth{true};
  /// Write the truth column `t_true` (the instant each row's samples were taken, on the
  /// log's time base); default: with the truth when the host stamps arrivals.
  std::optional<bool> write_sample_time;

  /// Whether `t_true` is written.
  [[nodiscard]] bool writes_sample_time() const noexcept {
    return write_truth && write_sample_time.value_or(host.enabled);
  }

  /// A message naming the first invalid parameter; nothing when the scenario is valid.
  /// Every parameter must be finite and within its documented range (docs/limits.md),
  /// and the run bounded: the spin rate it can reach, its rows and its integration steps.
  [[nodiscard]] std::optional<std::string> validate() const;

  /// The rules that were checked first: positive rates and durations, ordered times.
  [[nodiscard]] std::optional<std::string> validate_basic() const;

  /// An upper bound of |w| (rad/s) over the run: the initial rates, plus what the largest
  /// torques can add over the duration (about the spin axis, at most up to the rate where
  /// friction balances them).
  [[nodiscard]] double rate_bound_rad_s() const noexcept;
  /// The fastest decay rate of the body's damped motion (1/s): friction and damping over
  /// inertia. An RK4 step must stay below its inverse to be stable.
  [[nodiscard]] double stiffness_per_s() const noexcept;
  /// About how many RK4 steps the run takes (rotation per step and stiffness).
  [[nodiscard]] double integration_steps() const noexcept;
};

/// The largest spin or transverse rate a scenario may reach (rad/s): the log's
/// plausibility limit of gyro_x (io::LogLimits).
inline constexpr double kMaxScenarioRate = 1e5;
/// The most RK4 steps a run may take.
inline constexpr double kMaxIntegrationSteps = 2e9;

}  // namespace spinroll::sim
