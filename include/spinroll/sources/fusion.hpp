// What every correction source's fusion module (sources/<source>/fusion.hpp) sees of the
// estimator: the samples it is given, a view of the filter at the sample's row, and the
// one arbiter of the decisions that several sources share.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <type_traits>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/core/samples.hpp"
#include "spinroll/estimation/realtime_core.hpp"
#include "spinroll/sources/optical/model.hpp"

namespace spinroll {

/// The filter's unwrapped roll as an event angle (sources/optical/model.hpp): a plain
/// value in double, whole turns and a wrapped part in float.
template <typename T>
[[nodiscard]] EventAngle<T> event_roll(const RollFilter<T>& filter) noexcept {
  if constexpr (std::is_same_v<EventAngle<T>, T>)
    return filter.roll_unwrapped();
  else
    return filter.roll_angle();
}

/// An event angle for sin and cos: itself in double, its wrapped part in float (the same
/// sines and cosines).
template <typename T>
[[nodiscard]] T trig_angle(const EventAngle<T>& angle) noexcept {
  if constexpr (std::is_same_v<EventAngle<T>, T>)
    return angle;
  else
    return angle.wrapped();
}

/// The filter as a source sees it at one row. The state moves on gyro rows only, and its
/// instant is the last gyro row's stamp less the gyro's own delay; a sample of this row
/// taken `delay_s` before its stamp measured the roll at offset_s(delay_s) from the state's
/// instant (docs/timing.md), and a correction is referred to the state's instant by the
/// rate. Time stamps are double seconds whatever the scalar T of the filter.
template <typename T>
struct FusionView {
  RollFilter<T>& filter;
  double t_s{0};            ///< the row's stamp
  double state_t_s{0};      ///< the last gyro row's stamp
  T ahead_s{0};             ///< how far the row's stamp lies after the state's instant
  EventAngle<T> psi_rad{};  ///< the roll propagated by the gyro alone, at the state's instant
  T gate_sigma{0};
  /// The roll's variance at the row that the state does not hold: the rate's change since
  /// the state's instant when that lies far back (a gyro gap), rad^2.
  T extrapolation_variance{0};
  /// A gyro gap has been predicted across in this run (time_line.hpp).
  bool after_gyro_gap{false};

  [[nodiscard]] T offset_s(T delay_s) const noexcept { return ahead_s - delay_s; }
  /// The filter's roll at `offset_s` from the state's instant, wrapped.
  [[nodiscard]] T roll_at(T offset_s) const noexcept { return spinroll::roll_at(filter, offset_s); }
  /// The gyro-only roll at the row's stamp.
  [[nodiscard]] EventAngle<T> psi_at_row() const noexcept {
    return ahead_s == T(0) ? psi_rad : angle_plus(psi_rad, filter.rate() * ahead_s);
  }
  /// A roll measurement of this row by a sensor with the delay `delay_s`.
  UpdateDiagnostics<T> delayed_roll_update(T measured_rad, T variance_rad2, T delay_s) const {
    return spinroll::delayed_roll_update(filter, offset_s(delay_s), measured_rad,
                                         variance_rad2 + extrapolation_variance, gate_sigma);
  }
};

/// What one sample did: the diagnostics of the last update it made (the estimate row's
/// columns of that source, docs/formats.md section 3), and whether any was accepted.
template <typename T>
struct SourceUpdate {
  std::optional<UpdateDiagnostics<T>> diagnostics;
  bool corrected{false};
};

/// The zero of roll that the absolute sources share, decided in one place. The
/// magnetometer's zero is the field's direction, the light sensors' the source's, the
/// accelerometers' "up":
/// - once the magnetometer or the light sensors have corrected the filter, the roll is
///   referenced to them, and the accelerometers' zero is measured against their own
///   samples (not against the filter's roll, which the gravity roll itself pulls) and used
///   once it has settled; with neither, gravity is the zero. When the others drop out the
///   zero stays and gravity carries the roll (docs/accelerometer.md).
/// - the optical roll holds the filter while it corrects it (the light sensors have no
///   anti-alias filter): the magnetometer then measures its delay and follows its zero to
///   it (docs/magnetometer.md).
/// Its means run over many samples and are kept in double whatever the filter's scalar.
class RollReference {
 public:
  RollReference() = default;
  /// `gravity`: the accelerometers are attached, and their zero is to be followed.
  explicit RollReference(bool gravity) noexcept : gravity_(gravity) {}

  /// An absolute source's sample of the roll, brought to the state's instant, with the
  /// filter's roll there: the accelerometers' zero is measured against it.
  void absolute_sample(double t_s, double roll_at_state_rad, double filter_roll_rad);
  /// The magnetometer corrected the filter.
  void magnetometer_corrected() noexcept { referenced_ = true; }
  /// The light sensors corrected the filter at `t_s`.
  void optical_corrected(double t_s) noexcept {
    referenced_ = true;
    last_optical_t_ = t_s;
  }
  /// A magnetometer or optical correction has been applied.
  [[nodiscard]] bool referenced() const noexcept { return referenced_; }
  /// The optical roll corrected the filter this recently before `t_s`.
  [[nodiscard]] bool optical_holds(double t_s) const noexcept {
    return t_s - last_optical_t_ < kOpticalRecentS;
  }

  /// The accelerometers' gravity roll minus the filter's roll at the sample's instant.
  void gravity_sample(double t_s, double gravity_minus_filter_rad) noexcept {
    gravity_minus_filter_rad_ = gravity_minus_filter_rad;
    gravity_t_ = t_s;
  }
  /// The zero to add to a gravity roll now, or nothing while it settles against the
  /// source that references the roll.
  [[nodiscard]] std::optional<double> gravity_zero();

 private:
  // The optical roll counts as present when it corrected the filter this recently, s.
  static constexpr double kOpticalRecentS = 0.05;

  bool gravity_{false};
  bool referenced_{false};
  double last_optical_t_{-1e300};
  // The gravity zero: an exponentially weighted circular mean of the absolute samples'
  // disagreement with the latest gravity roll.
  std::optional<double> gravity_zero_rad_;
  double zero_sin_{0}, zero_cos_{0}, zero_last_t_{0};
  std::uint64_t zero_n_{0};
  double gravity_minus_filter_rad_{0}, gravity_t_{-1e300};
};

}  // namespace spinroll
