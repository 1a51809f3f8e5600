#include "spinroll/sources/optical/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace spinroll {
namespace {

// The resolver's offsets and amplitudes average over this many seconds, and revolutions.
constexpr double kResolverWindowS = 5.0;
constexpr double kResolverWindowRevs = 100.0;

}  // namespace

template <typename T>
OpticalFusion<T>::OpticalFusion(const EstimatorSettings& settings, const Tuning& tuning)
    : settings_(settings.optical),
      delay_s_(static_cast<T>(settings.optical.delay_s)),
      sigma_{static_cast<T>(tuning.light_sigma[0]), static_cast<T>(tuning.light_sigma[1])},
      gyro_noise_psd_(static_cast<T>(tuning.filter.gyro_noise_psd)) {
  OpticalSettings os;
  os.max_offset_rad = settings.optical.max_offset_rad;
  constexpr double kDeg = kPi<double> / 180.0;
  for (std::size_t i = 0; i < 2; ++i) {
    detectors_[i] = Detector(os, sigma_[i]);
    phi_rad_[i] = static_cast<T>(settings.geometry.light_sensor_angles_deg[i] * kDeg);
  }
  resolver_ = BasicOpticalResolver<T>(phi_rad_[0], phi_rad_[1]);
  if (settings.geometry.light_source_angle_deg)
    source_configured_rad_ = static_cast<T>(*settings.geometry.light_source_angle_deg * kDeg);
}

template <typename T>
SourceUpdate<T> OpticalFusion<T>::update(const LightSample& sample, const FusionView<T>& view,
                                         RollReference& reference, GyroFusion<T>& gyro) {
  using Mode = OpticalSourceSettings::Mode;
  // The resolver weighs a sample by the interval since the previous light sample.
  const T dt_s = static_cast<T>(have_t_ ? sample.t_s - last_t_ : 0.0);
  last_t_ = sample.t_s;
  have_t_ = true;
  RollFilter<T>& filter = view.filter;
  const Mode mode = settings_.mode;
  const auto& use = settings_.use_sensor;
  const bool both = use[0] && use[1] && sample.present[0] && sample.present[1];
  const T delay_s = delay_s_;
  const std::array<T, 2> value{static_cast<T>(sample.value[0]), static_cast<T>(sample.value[1])};
  SourceUpdate<T> out;
  bool resolver_used = false;
  if (both && mode != Mode::events) {
    // Offsets and amplitudes average over ten revolutions, half a second at least.
    const T rate = std::fabs(filter.rate());
    const T window_s =
        std::max(T(kResolverWindowS),
                 rate > T(0) ? T(kResolverWindowRevs) * kTwoPi<T> / rate : T(kResolverWindowS));
    const T weight = std::clamp(dt_s / window_s, T(1e-6), T(1));
    const auto r = resolver_.add(value[0], value[1], weight, sigma_[0], sigma_[1]);
    if (r && (resolver_.adequate() || mode == Mode::resolver)) {
      resolver_used = true;
      // The source angle is configured, or was fixed by the first event, or is fixed
      // now: the first resolver sample keeps the roll where it is (a standard angle).
      if (!source_fixed_rad_)
        source_fixed_rad_ = source_configured_rad_
                                ? *source_configured_rad_
                                : wrap_pi(view.roll_at(view.offset_s(delay_s)) - r->theta);
      const T roll = wrap_pi(r->theta + *source_fixed_rad_);
      reference.absolute_sample(
          sample.t_s,
          static_cast<double>(
              wrap_pi(r->theta + *source_fixed_rad_ - filter.rate() * view.offset_s(delay_s))),
          static_cast<double>(filter.roll()));
      const auto d = view.delayed_roll_update(roll, r->variance, delay_s);
      out.diagnostics = d;
      ++counts_.resolver_updates;
      gyro.track_delay(filter, sample.t_s, roll, r->variance,
                       static_cast<T>(sample.t_s - static_cast<double>(delay_s) - view.state_t_s));
      if (d.accepted()) {
        ++counts_.optical_accepted;
        out.corrected = true;
        reference.optical_corrected(sample.t_s);
      } else {
        ++counts_.optical_rejected;
      }
    }
  }
  // The event detectors follow the signals all the time, so that they are ready when
  // the resolver fails its adequacy test; they locate the peaks on the gyro-only roll at
  // the row's stamp.
  const EventAngle<T> psi = view.psi_at_row();
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!use[k] || !sample.present[k]) continue;
    const auto event = detectors_[k].add(psi, value[k]);
    if (!event) continue;
    ++counts_.optical_events;
    if (event->status != OpticalEventStatus::valid) {
      ++counts_.optical_rejected;
      continue;
    }
    if (!resolver_used && mode != Mode::resolver) {
      const SourceUpdate<T> e = apply_event(i, *event, view, reference, gyro);
      out.diagnostics = e.diagnostics;
      out.corrected = out.corrected || e.corrected;
    }
  }
  return out;
}

template <typename T>
SourceUpdate<T> OpticalFusion<T>::apply_event(int sensor, const typename Detector::Event& event,
                                              const FusionView<T>& view, RollReference& reference,
                                              GyroFusion<T>& gyro) {
  RollFilter<T>& filter = view.filter;
  const auto k = static_cast<std::size_t>(sensor);
  // A light sensor's delay d: the peak was seen d after it happened, when the roll had
  // moved on by rate d. Corrections applied so far: the filter's roll is psi plus these
  // (in float a wrapped sum: only the roll modulo a turn is compared).
  const T d_optical = delay_s_;
  T roll_at_peak;
  if constexpr (std::is_same_v<EventAngle<T>, T>) {
    const T corrections = filter.roll_unwrapped() - view.psi_rad;
    roll_at_peak = event.psi_peak - filter.rate() * d_optical + corrections;
  } else {
    const T corrections = wrap_pi(angle_minus(event_roll(filter), view.psi_rad));
    roll_at_peak = wrap_pi(event.psi_peak.wrapped() - filter.rate() * d_optical + corrections);
  }
  // All sensors see one source: sensor k peaks where roll + phi_k = source angle. With
  // no configured source angle the first peak of any sensor fixes it (the paper's
  // standard angle: the gyro roll at that peak), and that first event is itself a
  // measurement with zero innovation, which makes the roll relative to it.
  if (!source_fixed_rad_)
    source_fixed_rad_ =
        source_configured_rad_ ? *source_configured_rad_ : roll_at_peak + phi_rad_[k];
  const T standard = *source_fixed_rad_ - phi_rad_[k];
  // The roll error at the peak, taken back from the state's instant (or forward, for a
  // peak located after it, between gyro rows): d_alpha(peak) = d_alpha(state) -
  // c (omega dk + db) (t_state - t_peak).
  const T rate = filter.rate();
  const T since_s =
      (rate != T(0) ? angle_minus(view.psi_rad, event.psi_peak) / rate : T(0)) + d_optical;
  const T c = T(1) / (T(1) + filter.errors().scale_error);
  const T z = wrap_pi(roll_at_peak - standard);
  // The gyro noise between the peak and the state is not in the error state: add it to R.
  const T R = event.variance + gyro_noise_psd_ * c * c * std::fabs(since_s);
  const auto d = filter.update(filter.roll_row_at(-since_s), z, R, view.gate_sigma);
  gyro.track_delay(filter, view.state_t_s, standard, event.variance, -(since_s + gyro.delay_s()));
  if (d.accepted()) {
    ++counts_.optical_accepted;
    reference.optical_corrected(view.state_t_s);
    return {d, true};
  }
  ++counts_.optical_rejected;
  return {d, false};
}

template class OpticalFusion<float>;
template class OpticalFusion<double>;

}  // namespace spinroll
