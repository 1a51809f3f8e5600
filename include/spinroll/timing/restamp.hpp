// Rebuilding sample instants from host arrival stamps.
//
// A host logger that reads a sensor's FIFO every few tens of milliseconds and stamps each
// sample when it arrives writes bursts of stamps microseconds apart and gaps between them:
// the stamps say when the host read the samples, not when the sensor took them. A sensor
// samples at a steady rate, so its samples' instants follow from their order: sample i
// was taken at `o + i T` for the sensor's period T on the host's clock (its nominal period
// with the clock drift between the two) and an offset o. A sample is never taken after it
// arrives, and none of a burst after the burst began, so every sample's burst start b_i
// bounds its instant from above: `o + i T <= b_i`. The instants are the lower envelope of
// the points (i, b_i): their lower convex hull, which touches the samples that waited
// least (E. Olson, "A passive solution to the sensor synchronization problem", IROS 2010,
// with the rate estimated as well as the offset). docs/timing.md has the details.
//
// Streaming: a sample's instant is given once `lookahead_s` of later arrivals and
// `lookahead_bursts` later bursts have been seen (the envelope on both sides of it), so
// the restamper adds that latency (5 s on a 1 kHz log read every 20-60 ms, 150 reads of
// a log read every 20-250 ms: about 20 s) and holds that many samples; the hull keeps at
// most `kMaxHullVertices` vertices.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/io/sensor_log.hpp"

namespace spinroll::timing {

/// The sensor streams of a log, each with its own samples and rate.
enum class Sensor : std::uint8_t { gyro, accelerometer, magnetometer, light, encoder, count_ };
inline constexpr std::size_t kSensorCount = static_cast<std::size_t>(Sensor::count_);

[[nodiscard]] std::string_view sensor_name(Sensor s) noexcept;
/// The stream a log column belongs to; none for `t` and the truth columns.
[[nodiscard]] std::optional<Sensor> sensor_of(io::Channel c) noexcept;

/// "auto": rebuild the instants of the streams whose spacing is bursty; "on": of every
/// stream; "off": keep the stamps.
enum class RestampMode : std::uint8_t { automatic, on, off };
[[nodiscard]] std::optional<RestampMode> restamp_mode_from_name(std::string_view name) noexcept;
[[nodiscard]] std::string_view restamp_mode_name(RestampMode m) noexcept;

struct RestampSettings {
  RestampMode mode{RestampMode::automatic};
  /// A stream's sample rate on the host's clock, when known; otherwise estimated from the
  /// log (the slope of the envelope, which includes the clock drift). A given rate fixes
  /// the slope: a drift between the clocks then shows as a growing error.
  std::array<std::optional<double>, kSensorCount> nominal_rate_hz{};
  /// Later arrivals seen before a sample's instant is given (the latency added): at least
  /// this long after it, and at least this many bursts (host reads) after its own. The
  /// fewer samples a read holds, the more reads the envelope needs near a sample.
  double lookahead_s{5.0};
  std::size_t lookahead_bursts{150};
  /// The first this-many seconds of a stream's arrivals decide whether it is bursty.
  double detect_s{2.0};

  [[nodiscard]] std::optional<std::string> validate() const;
};

/// What the restamper found in one stream.
struct StreamReport {
  std::size_t samples{0};
  double mean_step_s{0.0};           ///< arrival span over (samples - 1), detection window
  double short_fraction{0.0};        ///< steps shorter than a quarter of the mean step
  double long_fraction{0.0};         ///< steps longer than twice the mean step
  bool bursty{false};                ///< most steps far shorter than the mean, a few far longer
  bool restamped{false};             ///< the instants were rebuilt
  bool rate_given{false};            ///< nominal_rate_hz came from the settings
  double nominal_rate_hz{0.0};       ///< samples per second on the host's clock
  double largest_correction_s{0.0};  ///< the largest arrival stamp minus rebuilt instant
};

struct RestampResult {
  std::array<StreamReport, kSensorCount> streams{};
  [[nodiscard]] const StreamReport& operator[](Sensor s) const noexcept {
    return streams[static_cast<std::size_t>(s)];
  }
  /// Whether any stream's instants were rebuilt.
  [[nodiscard]] bool any_restamped() const noexcept;
  /// The largest correction over all streams.
  [[nodiscard]] double largest_correction_s() const noexcept;
};

/// One stream's samples in order: arrival stamps in, sample instants out, in order.
class StreamRestamper {
 public:
  static constexpr std::size_t kMaxHullVertices = 4096;
  /// How far the envelope's slope may stray from the period measured over the stream
  /// (a slowly changing clock drift), relative.
  static constexpr double kPeriodTolerance = 5e-6;

  StreamRestamper() = default;
  /// The stream of `sensor` under `settings` (its mode, look-ahead, detection window and
  /// the sensor's nominal rate).
  StreamRestamper(const RestampSettings& settings, Sensor sensor);

  /// The next sample's arrival stamp (strictly after the previous one).
  void push(double arrival_s);
  /// No more samples: every held sample can be given.
  void finish();
  /// The log has reached `now_s` (a later row without this stream): when the stream has
  /// been silent for longer than the look-ahead, its held samples are given with the
  /// envelope seen so far (a stream that stops holds no rows back).
  void advance(double now_s);
  /// The next sample's instant, in order; false while it has to wait for later arrivals.
  bool pop(double& sample_s);
  [[nodiscard]] const StreamReport& report() const noexcept { return report_; }
  /// Whether the detection window has decided the stream's kind.
  [[nodiscard]] bool decided() const noexcept { return decided_; }

 private:
  struct Point {
    double x;  // sample index
    double y;  // its burst's first arrival, relative to the first sample's
  };
  void decide();
  void add_to_envelope(std::size_t index, double arrival_s);
  [[nodiscard]] double envelope(double x) const;

  RestampMode mode_{RestampMode::automatic};
  std::optional<double> rate_given_hz_;
  double lookahead_s_{5.0};
  std::size_t lookahead_bursts_{150};
  double detect_s_{2.0};

  bool decided_{false};
  bool finished_{false};
  std::size_t release_to_{0};           // samples before this index are given at once
  double threshold_s_{0.0};             // a step below this continues a burst
  std::deque<double> held_;             // arrivals of the samples not given yet
  std::deque<std::size_t> held_burst_;  // their bursts' numbers, once enveloped
  std::size_t bursts_{0};               // bursts seen
  std::size_t next_out_{0};             // index of held_.front()
  std::size_t count_{0};                // samples pushed
  std::size_t enveloped_{0};            // samples added to the envelope
  double first_s_{0.0};
  double last_s_{0.0};
  double burst_start_s_{0.0};
  double last_enveloped_s_{0.0};
  double first_given_s_{0.0};
  double last_given_s_{-1e300};
  double min_offset_{1e300};  // given rate: min over samples of (b_i - i T)
  std::vector<Point> hull_;
  std::size_t hull_front_{0};  // vertices before this were dropped
  StreamReport report_{};
};

/// A log row with the instant each of its streams' samples was taken.
struct RestampedRow {
  io::LogRow row;
  std::array<double, kSensorCount> t_sample_s{};
  std::uint8_t sensors{0};  ///< bit per Sensor on the row

  [[nodiscard]] bool has(Sensor s) const noexcept {
    return (sensors >> static_cast<unsigned>(s)) & 1u;
  }
  [[nodiscard]] double t_sample(Sensor s) const noexcept {
    return t_sample_s[static_cast<std::size_t>(s)];
  }
  /// The earliest instant of the row's samples (the row's stamp when it has none).
  [[nodiscard]] double earliest_s() const noexcept;
};

/// A log's rows in, the same rows out in the same order with their samples' instants.
/// A row is given once every stream on it has given its sample.
class LogRestamper {
 public:
  explicit LogRestamper(const RestampSettings& settings);

  void push(const io::LogRow& row);
  void finish();
  bool pop(RestampedRow& out);
  [[nodiscard]] RestampResult result() const;
  /// result().any_restamped() and result().largest_correction_s(), without the copy.
  [[nodiscard]] bool any_restamped() const noexcept;
  [[nodiscard]] double largest_correction_s() const noexcept;
  /// Nothing held, and every stream in `present` decided and kept as stamped: from here on
  /// rows would pass unchanged.
  [[nodiscard]] bool settled(const std::array<bool, kSensorCount>& present) const noexcept;

 private:
  std::array<StreamRestamper, kSensorCount> streams_;
  std::array<std::deque<double>, kSensorCount> instants_;  // given, not yet on a row
  std::deque<RestampedRow> rows_;
};

}  // namespace spinroll::timing
