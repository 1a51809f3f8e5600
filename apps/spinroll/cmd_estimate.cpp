// spinroll estimate LOG.csv -o EST.csv [--config FILTER.toml] [--smooth | --stream]
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "batch_writer.hpp"
#include "common.hpp"
#include "files.hpp"
#include "json.hpp"
#include "spinroll/config/estimator_config.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/plausibility.hpp"
#include "spinroll/estimation/smoother.hpp"
#include "spinroll/estimation/stream_estimator.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/estimate_file.hpp"

namespace spinroll::cli {
namespace {

struct EstimateOptions {
  std::string log;
  std::string output;
  std::string config;
  std::string baseline;
  bool diagnostics{false};
  bool verbose{false};
  bool strict{false};
  bool json{false};
  bool smooth{false};
  bool stream{false};
  std::string format{"csv"};
  [[nodiscard]] io::EstimateEncoding encoding() const noexcept {
    return format == "binary" ? io::EstimateEncoding::binary : io::EstimateEncoding::csv;
  }
};

/// Writes estimate rows in place to a descriptor (standard output, a FIFO, a terminal, a
/// file): with `every_row`, each row as soon as it is made (a stream), else in chunks.
class DirectSink final : public EstimateSink {
 public:
  DirectSink(int fd, std::string log, bool diagnostics, io::EstimateEncoding encoding,
             bool every_row)
      : fd_(fd), log_(std::move(log)), format_(diagnostics, encoding), every_row_(every_row) {}
  /// Writes the header at once (a stream's reader waits for it).
  bool header_now(bool t_sample) {
    format_.append_header(buffer_, t_sample);
    return flush();
  }
  void begin(const std::vector<std::string>& unknown) override {
    if (unknown.empty()) return;
    std::string list;
    for (const auto& u : unknown) list += (list.empty() ? "" : ", ") + u;
    print_warning(log_ + ": ignoring unknown column" + (unknown.size() > 1 ? "s: " : ": ") + list);
  }
  void row(const EstimateRow& r) override {
    format_.append_row(buffer_, r);
    if (every_row_ || buffer_.size() >= (std::size_t{1} << 16)) flush();
  }
  /// Writes what is buffered (at the end: the header, should no row have come); false
  /// after a write error (errno_ says which).
  bool flush() {
    format_.append_end(buffer_);
    std::size_t done = 0;
    while (done < buffer_.size() && errno_ == 0) {
      const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0)
        errno_ = errno;
      else
        done += static_cast<std::size_t>(n);
    }
    buffer_.clear();
    return errno_ == 0;
  }
  [[nodiscard]] int error() const noexcept { return errno_; }
  [[nodiscard]] bool stopped() const override { return errno_ != 0; }

 private:
  int fd_;
  std::string log_;
  io::EstimateFormat format_;
  bool every_row_;
  std::string buffer_;
  int errno_{0};
};

/// Writes estimate rows to the atomic output file. Formatting and writing run on a
/// thread of their own (BatchWriter), so the estimator keeps reading while the previous
/// rows are written.
class FileSink final : public EstimateSink {
 public:
  FileSink(io::AtomicFile& file, std::string log, bool diagnostics, io::EstimateEncoding encoding,
           bool show_progress)
      : log_(std::move(log)),
        format_(diagnostics, encoding),
        show_progress_(show_progress),
        start_(Clock::now()),
        last_shown_(start_),
        writer_(
            [this, &file](const std::vector<EstimateRow>& rows) {
              for (const EstimateRow& r : rows) {
                format_.append_row(file.buffer(), r);
                file.written();
              }
            },
            [this, &file] { format_.append_end(file.buffer()); }) {}

  void begin(const std::vector<std::string>& unknown) override {
    if (unknown.empty()) return;
    print_warning(unknown_columns_message(log_, unknown));
  }
  void row(const EstimateRow& r) override {
    // Every row within the contract: finite, the roll wrapped to [-pi, pi]. The input's
    // limits keep the filter so; should a row not be, the estimate is not written.
    if (!first_invalid_ &&
        !(std::isfinite(r.t_s) && std::fabs(r.roll_rad) <= 3.1415926535897936 &&
          std::isfinite(r.roll_unwrapped_rad) && std::isfinite(r.rate_rad_s) &&
          std::isfinite(r.gyro_bias_rad_s) && std::isfinite(r.gyro_scale_error) &&
          r.roll_sigma_rad >= 0.0 && std::isfinite(r.roll_sigma_rad)))
      first_invalid_ = r.t_s;
    writer_.push(r);
  }
  /// On a terminal, a run that takes over a second shows how far it is, four times a second.
  void progress(std::uint64_t rows, double fraction) override {
    if (!show_progress_) return;
    const auto now = Clock::now();
    if (now - start_ < std::chrono::seconds(1) ||
        now - last_shown_ < std::chrono::milliseconds(250))
      return;
    last_shown_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double pct = fraction >= 0.0 ? 100.0 * fraction : 0.0;
    std::fprintf(stderr,
                 "\rspinroll: estimate: %3.0f %%, %.2f M rows read in %.1f s (%.2f M rows/s)  ",
                 pct, 1e-6 * static_cast<double>(rows), s, 1e-6 * static_cast<double>(rows) / s);
    std::fflush(stderr);
    shown_ = true;
  }
  /// Ends the progress line (after finish()); an error message then starts on a line of its own.
  void end_progress(std::uint64_t rows, bool ok) {
    if (!shown_) return;
    if (!ok) {
      std::fputc('\n', stderr);
      return;
    }
    const double s = std::chrono::duration<double>(Clock::now() - start_).count();
    std::fprintf(stderr, "\rspinroll: estimate: 100 %%, %.2f M gyro rows written in %.1f s%20s\n",
                 1e-6 * static_cast<double>(rows), s, "");
  }
  /// The time of the first row outside the contract (a non-finite value), if any.
  [[nodiscard]] const std::optional<double>& first_invalid() const noexcept {
    return first_invalid_;
  }
  /// Writes what is left and stops the writer thread.
  void finish() { writer_.finish(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::string log_;
  io::EstimateFormat format_;  // the writer thread's
  bool show_progress_;
  Clock::time_point start_, last_shown_;
  bool shown_{false};
  std::optional<double> first_invalid_;
  BatchWriter<EstimateRow> writer_;  // last: its thread stops before the rest goes
};

std::string format_seconds(double t) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", t);
  return b;
}

void print_summary(const EstimateSummary& s) {
  const auto& t = s.tuning;
  const auto& c = s.counts;
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fprintf(stderr,
               "spinroll: gyro noise %.4g rad/s per sample (%s), dt %.4g s\n"
               "spinroll: magnetometer noise %.4g per component (%s), field %.4g\n"
               "spinroll: light noise %.4g, %.4g (%s)\n"
               "spinroll: %llu gyro rows; magnetometer: %llu samples, %llu used, %llu rejected, "
               "%llu weak, %llu disturbed, %llu re-acquisitions, %llu re-calibrations\n"
               "spinroll: optical: %llu events, %llu resolver samples, %llu used, %llu rejected\n"
               "spinroll: final bias %.6g rad/s, scale-factor error %.6g, roll sigma %.3g rad\n",
               t.gyro_sigma_rad_s, to_string(t.gyro_sigma_source), t.gyro_dt_s, t.mag_sigma,
               to_string(t.mag_sigma_source), t.mag_field_strength, t.light_sigma[0],
               t.light_sigma[1], to_string(t.light_sigma_source), u(c.gyro_rows), u(c.mag_samples),
               u(c.mag_accepted), u(c.mag_rejected), u(c.mag_weak), u(c.mag_disturbed),
               u(c.reacquisitions), u(c.mag_recalibrations), u(c.optical_events),
               u(c.resolver_updates), u(c.optical_accepted), u(c.optical_rejected),
               s.final_errors.bias_rad_s, s.final_errors.scale_error, s.final_roll_sigma_rad);
  if (c.mag_outside_spin > 0)
    std::fprintf(stderr,
                 "spinroll: magnetometer: %llu samples while the body did not spin not used (its "
                 "calibration holds only in the spins)\n",
                 u(c.mag_outside_spin));
  {
    const double rows = static_cast<double>(std::max<std::uint64_t>(c.gyro_rows, 1));
    std::string line = "spinroll: health:";
    for (std::size_t h = 0; h < kHealthStates; ++h) {
      char part[96];
      const double f = 100.0 * static_cast<double>(c.health_rows[h]) / rows;
      if (c.health_rows[h] > 0)
        std::snprintf(part, sizeof part, " %s %.3g %% (from t = %.6g s)",
                      std::string(to_string(static_cast<Health>(h))).c_str(), f,
                      c.health_first_t_s[h]);
      else
        std::snprintf(part, sizeof part, " %s 0 %%",
                      std::string(to_string(static_cast<Health>(h))).c_str());
      line += part;
      if (h + 1 < kHealthStates) line += ',';
    }
    if (c.gyro_gaps > 0) line += "; " + std::to_string(c.gyro_gaps) + " gyro gaps";
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  if (c.acc_samples > 0)
    std::fprintf(stderr,
                 "spinroll: accelerometers: %llu samples, %llu gravity rolls used, %llu rejected, "
                 "%llu clipped, %llu rate updates\n",
                 u(c.acc_samples), u(c.acc_accepted), u(c.acc_rejected), u(c.acc_saturated),
                 u(c.acc_rate_updates));
  if (c.saturations > 0)
    std::fprintf(stderr,
                 "spinroll: gyro saturated: %llu rows in %llu episodes (the rate carried by the "
                 "other sources)\n",
                 u(c.gyro_saturated), u(c.saturations));
}

/// What the body did: the segments of the log.
void print_segments(const EstimateSummary& s) {
  if (s.segments.empty()) return;
  std::fprintf(stderr, "spinroll: segments: %s\n",
               describe_segments(s.segments, s.segments_dropped).c_str());
}

void print_timing(const EstimateSummary& s) {
  if (!s.restamp) return;
  for (std::size_t i = 0; i < timing::kSensorCount; ++i) {
    const timing::StreamReport& r = s.restamp->streams[i];
    if (r.samples == 0) continue;
    std::fprintf(stderr,
                 "spinroll: %s stamps: %s (%.0f %% of steps short, %.1f %% long); %s; nominal "
                 "rate %.6g Hz (%s); largest correction %.4g ms\n",
                 std::string(timing::sensor_name(static_cast<timing::Sensor>(i))).c_str(),
                 r.bursty ? "bursty" : "regular", 100.0 * r.short_fraction, 100.0 * r.long_fraction,
                 r.restamped ? "instants rebuilt" : "kept as sample instants", r.nominal_rate_hz,
                 r.rate_given ? "configured" : "measured", 1e3 * r.largest_correction_s);
  }
}

void print_calibration(const EstimateSummary& s) {
  print_timing(s);
  print_segments(s);
  std::fprintf(stderr, "spinroll: gyro delay %.4g ms (%s%s); accelerometer delay %.4g ms (%s)\n",
               1e3 * s.tuning.gyro_delay_s, to_string(s.tuning.gyro_delay_source),
               s.tuning.gyro_delay_refined ? ", against the light sensors' roll" : "",
               1e3 * s.tuning.acc_delay_s, to_string(s.tuning.acc_delay_source));
  const auto& p = s.tuning.mag_picture;
  if (!p) return;
  std::fprintf(
      stderr, "spinroll: magnetometer delay %.4g ms (%s%s)\n", 1e3 * s.tuning.mag_delay_s,
      to_string(s.tuning.mag_delay_source),
      s.tuning.mag_delay_sigma_s
          ? (", fit +- " + std::to_string(1e3 * *s.tuning.mag_delay_sigma_s) + " ms").c_str()
          : "");
  if (s.tuning.mag_roll_noise_rad > 0.0)
    std::fprintf(
        stderr,
        "spinroll: magnetometer roll noise against the gyro %.4g rad over 2 s windows "
        "(the samples' noise %.4g rad)%s\n",
        s.tuning.mag_roll_noise_rad,
        s.tuning.mag_field_strength > 0.0 ? s.tuning.mag_sigma / s.tuning.mag_field_strength : 0.0,
        s.tuning.mag_variance_scale > 1.0 ? ": weighted by it" : "");
  const auto& a = p->adequacy;
  if (p->calibration) {
    const auto& c = *p->calibration;
    std::fprintf(stderr,
                 "spinroll: magnetometer calibration: offset [%.4g, %.4g], soft iron [%.4g %.4g; "
                 "%.4g %.4g], "
                 "axes %.4g/%.4g (ratio %.3f, tilt %.1f deg)%s\n",
                 c.offset[0], c.offset[1], c.soft_iron[0], c.soft_iron[1], c.soft_iron[2],
                 c.soft_iron[3], c.semi_major, c.semi_minor, c.axis_ratio(), c.tilt_deg,
                 s.mag_calibrated_on_spin ? ", fitted on the spinning segments" : "");
  }
  std::fprintf(stderr,
               "spinroll: magnetometer %s (score %.2f): %s; radius rms %.4f (noise %.4f), coverage "
               "%.0f %%%s\n",
               to_string(a.verdict), a.score, a.reason.c_str(), a.radius_rms, a.noise_radius_rms,
               100.0 * a.coverage, s.tuning.mag_variance_scale > 1.0 ? ", down-weighted" : "");
}

/// The summary -v prints, as one JSON object (docs/formats.md section 5.4).
JsonObject summary_json(const EstimateOptions& o, const EstimateSummary& s,
                        const SmoothSummary* smoothed) {
  const auto& t = s.tuning;
  const auto& c = s.counts;
  JsonObject j;
  j.string("log", o.log == "-" ? kStdinName : o.log);
  j.number("gyro_sigma_rad_s", t.gyro_sigma_rad_s)
      .string("gyro_sigma_source", to_string(t.gyro_sigma_source))
      .number("gyro_dt_s", t.gyro_dt_s);
  j.number("gyro_delay_s", t.gyro_delay_s)
      .string("gyro_delay_source", to_string(t.gyro_delay_source))
      .boolean("gyro_delay_refined", t.gyro_delay_refined);
  j.number("mag_sigma", t.mag_sigma)
      .string("mag_sigma_source", to_string(t.mag_sigma_source))
      .number("mag_field_strength", t.mag_field_strength);
  j.number("mag_delay_s", t.mag_delay_s)
      .string("mag_delay_source", to_string(t.mag_delay_source))
      .number("mag_delay_sigma_s", t.mag_delay_sigma_s);
  j.count("survey_gaps", s.measured.gaps);
  j.number("mag_roll_noise_rad", t.mag_roll_noise_rad)
      .number("mag_variance_scale", t.mag_variance_scale);
  if (t.mag_picture) {
    JsonObject cal;
    add_calibration(cal, *t.mag_picture);
    cal.string("fitted_on", s.mag_calibrated_on_spin ? "spinning segments" : "held rows");
    j.object("mag_calibration", cal);
  }
  if (!s.segments.empty()) {
    std::vector<JsonObject> segments;
    for (const Segment& g : s.segments) {
      JsonObject seg;
      seg.string("kind", to_string(g.kind))
          .number("start_t", g.begin_s)
          .number("end_t", g.end_s)
          .number("turns", g.turns)
          .number("mean_rate_rad_s", g.mean_rate_rad_s())
          .count("gyro_samples", g.gyro_samples);
      segments.push_back(seg);
    }
    j.objects("segments", segments);
    j.count("segments_not_listed", s.segments_dropped);
  }
  j.numbers("light_sigma", {t.light_sigma[0], t.light_sigma[1]})
      .string("light_sigma_source", to_string(t.light_sigma_source));
  j.number("acc_sigma_m_s2", t.acc_sigma_m_s2)
      .string("acc_sigma_source", to_string(t.acc_sigma_source))
      .number("acc_delay_s", t.acc_delay_s)
      .string("acc_delay_source", to_string(t.acc_delay_source));
  JsonObject n;
  n.count("rows", c.rows).count("gyro_rows", c.gyro_rows);
  n.count("mag_samples", c.mag_samples).count("mag_accepted", c.mag_accepted);
  n.count("mag_rejected", c.mag_rejected).count("mag_weak", c.mag_weak);
  n.count("mag_disturbed", c.mag_disturbed).count("mag_reacquisitions", c.reacquisitions);
  n.count("mag_stuck", c.mag_stuck).count("mag_outside_spin", c.mag_outside_spin);
  n.count("mag_recalibrations", c.mag_recalibrations);
  n.count("optical_events", c.optical_events).count("resolver_updates", c.resolver_updates);
  n.count("optical_accepted", c.optical_accepted).count("optical_rejected", c.optical_rejected);
  n.count("acc_samples", c.acc_samples).count("acc_accepted", c.acc_accepted);
  n.count("acc_rejected", c.acc_rejected).count("acc_saturated", c.acc_saturated);
  n.count("acc_rate_updates", c.acc_rate_updates);
  n.count("gyro_saturated", c.gyro_saturated).count("gyro_saturations", c.saturations);
  n.count("gyro_gaps", c.gyro_gaps);
  j.object("counts", n);
  {
    // The fraction of the gyro rows in each health state and the first stamp of each.
    JsonObject h;
    const double rows = static_cast<double>(std::max<std::uint64_t>(c.gyro_rows, 1));
    for (std::size_t i = 0; i < kHealthStates; ++i) {
      const std::string name(to_string(static_cast<Health>(i)));
      h.number(name + "_fraction", static_cast<double>(c.health_rows[i]) / rows);
      if (c.health_rows[i] > 0) h.number(name + "_first_t", c.health_first_t_s[i]);
    }
    h.count("not_ok_scored_rows", c.unhealthy_scored);
    if (c.unhealthy_scored > 0) h.number("not_ok_scored_first_t", c.first_unhealthy_scored_t_s);
    j.object("health", h);
  }
  {
    std::vector<JsonObject> warnings;
    for (const auto& w : plausibility_warnings(s)) {
      JsonObject item;
      item.string("check", w.check).string("key", w.key).string("message", w.message);
      warnings.push_back(item);
    }
    j.objects("warnings", warnings);
  }
  j.number("final_gyro_bias", s.final_errors.bias_rad_s)
      .number("final_gyro_scale_error", s.final_errors.scale_error)
      .number("final_roll_sigma", s.final_roll_sigma_rad);
  if (s.restamp) {
    std::vector<JsonObject> streams;
    for (std::size_t i = 0; i < timing::kSensorCount; ++i) {
      const timing::StreamReport& r = s.restamp->streams[i];
      if (r.samples == 0) continue;
      JsonObject st;
      st.string("sensor", timing::sensor_name(static_cast<timing::Sensor>(i)))
          .count("samples", r.samples)
          .boolean("bursty", r.bursty)
          .number("short_fraction", r.short_fraction)
          .number("long_fraction", r.long_fraction)
          .boolean("restamped", r.restamped)
          .number("nominal_rate_hz", r.nominal_rate_hz)
          .boolean("rate_given", r.rate_given)
          .number("largest_correction_s", r.largest_correction_s);
      streams.push_back(st);
    }
    j.objects("timing", streams);
  }
  if (smoothed) {
    JsonObject sm;
    sm.count("steps", smoothed->steps).count("breaks", smoothed->breaks);
    sm.count("singular", smoothed->singular).count("scratch_bytes", smoothed->scratch_bytes);
    j.object("smoothed", sm);
  }
  return j;
}

/// -v: the summary as text on stderr; --json: as one JSON object on stdout, or on stderr
/// when the estimate goes to standard output.
int finish(const EstimateOptions& o, const EstimateSummary& summary,
           const SmoothSummary* smoothed = nullptr) {
  // The plausibility checks name the likely mistake (-q silences them, --json has them).
  for (const auto& w : plausibility_warnings(summary))
    print_warning(w.message + " [" + w.key + "]");
  if (o.json) {
    const std::string text = summary_json(o, summary, smoothed).str() + "\n";
    std::FILE* to = o.output == "-" ? stderr : stdout;
    std::fputs(text.c_str(), to);
    std::fflush(to);
  } else if (o.verbose) {
    print_summary(summary);
    print_calibration(summary);
    if (smoothed)
      std::fprintf(stderr,
                   "spinroll: smoothed: %llu filter steps, %llu breaks (restarts), %llu singular; "
                   "scratch file %.1f MB\n",
                   static_cast<unsigned long long>(smoothed->steps),
                   static_cast<unsigned long long>(smoothed->breaks),
                   static_cast<unsigned long long>(smoothed->singular),
                   1e-6 * static_cast<double>(smoothed->scratch_bytes));
  }
  const auto& c = summary.counts;
  if (o.strict && c.unhealthy_scored > 0) {
    print_error("--strict: " + std::to_string(c.unhealthy_scored) +
                " scored estimate rows (after the first 'ok' one or the first 10 s) are not 'ok', "
                "from t = " +
                format_seconds(c.first_unhealthy_scored_t_s) +
                " s (the estimate is written; its 'health' column says where)");
    return kNotHealthy;
  }
  return kOk;
}

/// Writes the estimate in place: to standard output for `-`, else to the named file (a
/// FIFO, a terminal, a regular file created or truncated). With --stream every row is
/// written as soon as its gyro row is read; rows written before an input error stay.
int run_direct(const EstimateOptions& o, const std::string& log,
               const EstimatorSettings& settings) {
  int fd = STDOUT_FILENO;
  if (o.output != "-") {
    fd = ::open(o.output.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) {
      print_error(o.output + ": cannot open: " + std::strerror(errno));
      return kFailure;
    }
    // A regular file is written by one spinroll at a time: a second one refuses it before
    // it truncates anything (two writers once interleaved their rows in one file).
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
      if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int err = errno;
        ::close(fd);
        print_error(o.output + (err == EWOULDBLOCK
                                    ? std::string(": being written by another process")
                                    : ": cannot lock: " + std::string(std::strerror(err))));
        return kFailure;
      }
      if (::ftruncate(fd, 0) != 0) {
        print_error(o.output + ": cannot truncate: " + std::strerror(errno));
        ::close(fd);
        return kFailure;
      }
    }
  }
  EstimateSummary summary;
  std::optional<io::Error> error;
  bool written = true, broken_pipe = false;
  {
    DirectSink sink(fd, o.log, o.diagnostics, o.encoding(), o.stream);
    if (o.stream) (void)sink.header_now(settings.timing.mode == timing::RestampMode::on);
    error = o.stream ? estimate_log_stream(log, settings, sink, summary)
                     : estimate_log(log, settings, sink, summary);
    written = sink.flush();
    // A reader that went away (a closed pipe) ends the run quietly, as it ends other
    // Unix tools, with the status a shell gives a program SIGPIPE stopped.
    broken_pipe = !written && sink.error() == EPIPE;
    if (!written && !broken_pipe)
      print_error((o.output == "-" ? std::string("standard output") : o.output) +
                  ": write error: " + std::strerror(sink.error()));
  }
  if (fd != STDOUT_FILENO && ::close(fd) != 0 && written) {
    print_error(o.output + ": write error: " + std::strerror(errno));
    written = false;
  }
  if (broken_pipe) return kBrokenPipe;
  if (error) return report(*error);
  if (!written) return kFailure;
  return finish(o, summary);
}

int run(const EstimateOptions& o) {
  if (const int status = check_files({o.log, o.config}, {o.output}); status != kOk) return status;
  EstimatorSettings settings;
  if (!o.config.empty())
    if (auto e = config::load_estimator_config(o.config, settings)) return report(*e);
  if (o.baseline == "gyro") settings.mode = EstimatorMode::gyro_only;
  if (o.baseline == "magnetometer") settings.mode = EstimatorMode::magnetometer_only;

  // `-`: standard input and output. A stream is written in place, row by row.
  const std::string& log = o.log;
  if (o.stream || o.output == "-") {
    if (o.smooth) {
      print_error(
          "--smooth writes a file: it needs the whole log first and a scratch file beside "
          "its output (not --stream, not -o -)");
      return kUsage;
    }
    return run_direct(o, log, settings);
  }
  if (const int status = check_smoothing(o.smooth, settings, o.config); status != kOk)
    return status;

  io::AtomicFile file;
  if (auto e = file.open(o.output)) return report(*e);
  EstimateSummary summary;
  SmoothSummary smooth_summary;
  std::optional<io::Error> error;
  {
    FileSink sink(file, o.log == "-" ? kStdinName : o.log, o.diagnostics, o.encoding(),
                  show_progress());
    if (o.smooth) {
      // The smoother's scratch file goes beside the output, on its file system.
      SmoothOptions options;
      const std::filesystem::path dir = std::filesystem::path(o.output).parent_path();
      options.scratch_dir = dir.empty() ? std::string(".") : dir.string();
      error = smooth_log(log, settings, options, sink, summary, &smooth_summary);
    } else {
      error = estimate_log(log, settings, sink, summary);
    }
    sink.finish();
    sink.end_progress(summary.counts.gyro_rows, !error);
    if (!error && sink.first_invalid()) {
      io::Error e;
      e.kind = io::Error::Kind::io;
      e.file = o.log;
      e.message =
          "the filter's state is not finite from t = " + std::to_string(*sink.first_invalid()) +
          " s on; no estimate written";
      error = e;
    }
  }
  if (error) {
    file.discard();
    return report(*error);
  }
  if (auto e = file.commit()) return report(*e);
  return finish(o, summary, o.smooth ? &smooth_summary : nullptr);
}

}  // namespace

void add_estimate(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<EstimateOptions>();
  CLI::App* cmd = app.add_subcommand("estimate", "Estimate the roll from a sensor log");
  cmd->add_option("LOG", opts->log,
                  "Sensor log (CSV, docs/formats.md section 2); - for standard input")
      ->required();
  cmd->add_option("-o,--output", opts->output, "Estimate to write (CSV); - for standard output")
      ->required();
  cmd->add_option("--config", opts->config, "Estimator configuration (TOML)");
  cmd->add_option("--baseline", opts->baseline,
                  "Write a single-source baseline instead of the filter: 'gyro' (raw integration) "
                  "or 'magnetometer' (magnetometer roll alone)")
      ->check(CLI::IsMember({"gyro", "magnetometer"}));
  auto* diagnostics = cmd->add_flag("--diagnostics", opts->diagnostics,
                                    "Add each source's innovation and test ratio to every row");
  auto* baseline = cmd->get_option("--baseline");
  cmd->add_flag("--smooth", opts->smooth,
                "Smooth over the whole log (Rauch-Tung-Striebel): every row's roll from the "
                "measurements before and after it; a scratch file beside the output")
      ->excludes(baseline)
      ->excludes(diagnostics);
  cmd->add_flag("-v,--verbose", opts->verbose, "Print the tuning and counts to stderr");
  cmd->add_option("--format", opts->format,
                  "The estimate's encoding: 'csv' (text, docs/formats.md section 3) or "
                  "'binary' (fixed little-endian records, section 3.5)")
      ->check(CLI::IsMember({"csv", "binary"}))
      ->capture_default_str();
  cmd->add_flag("--json", opts->json,
                "Print that summary as one JSON object: on stdout, or on stderr with -o - "
                "(docs/formats.md section 5.4)");
  cmd->add_flag("--strict", opts->strict,
                "Exit with status 4 when a row after the first 'ok' one, or after the first 10 s, "
                "is not 'ok' (the health "
                "column, docs/formats.md section 3): the estimate is still written");
  cmd->add_flag(
      "--stream", opts->stream,
      "Write every row as soon as its gyro row is read (nothing held back: the configured or "
      "default noise levels), in place");
  cmd->callback([opts, &exit_code] { exit_code = run(*opts); });
}

}  // namespace spinroll::cli
