// The spinroll Python extension (_spinroll): numpy arrays in and out, the library's
// errors as Python exceptions carrying file, line and column, and the GIL released while
// logs are read, simulated or estimated. The Python layer (python/spinroll/) shapes the
// arguments (dicts, DataFrames, paths) and documents the interface.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/config/estimator_config.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/plausibility.hpp"
#include "spinroll/estimation/smoother.hpp"
#include "spinroll/estimation/stream_estimator.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/evaluate.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/estimate_file.hpp"
#include "spinroll/io/log_writer.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/sim/simulator.hpp"

namespace py = pybind11;

namespace spinroll::python {
namespace {

using io::Channel;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Raises the spinroll.errors exception for `e` (InvalidDataError or FileError), with the
/// file, line, column and column name as attributes.
[[noreturn]] void raise(const io::Error& e) {
  const char* name = e.kind == io::Error::Kind::data ? "InvalidDataError" : "FileError";
  py::object cls = py::module_::import("spinroll.errors").attr(name);
  py::object exc = cls(e.to_string(), e.file, e.line, e.column, e.column_name, e.message);
  PyErr_SetObject(cls.ptr(), exc.ptr());
  throw py::error_already_set();
}

/// A path as the operating system takes it: a NUL byte would end it early (and name
/// another file), so it is refused as Python's own open() refuses it.
const std::string& os_path(const std::string& path) {
  if (path.find('\0') != std::string::npos) throw py::value_error("embedded null byte in a path");
  return path;
}

/// A contract column name, or nullopt.
std::optional<Channel> channel(const std::string& name) {
  return io::channel_from_name(name);
}

EstimatorSettings load_settings(const std::optional<std::string>& config_path) {
  if (config_path) (void)os_path(*config_path);
  EstimatorSettings s;
  if (config_path) {
    std::optional<io::Error> e;
    {
      py::gil_scoped_release release;
      e = config::load_estimator_config(*config_path, s);
    }
    if (e) raise(*e);
  }
  return s;
}

// ---------------------------------------------------------------------------------------
// Logs as columns

/// A sensor log held as columns of doubles (NaN: no sample), read without the GIL: the
/// arrays are contiguous copies that the caller keeps alive.
class ArraySource final : public RowSource {
 public:
  ArraySource(const double* t, std::size_t n,
              std::vector<std::pair<Channel, const double*>> columns,
              const io::LogLimits& limits = {})
      : t_(t), n_(n), columns_(std::move(columns)), limits_(limits) {}

  io::ReadStatus next(io::LogRow& row) override {
    if (i_ >= n_) return io::ReadStatus::end;
    row.mask = 0;
    row.t_text_size = 0;
    row.t_s = t_[i_];
    if (!std::isfinite(row.t_s)) return fail("t", "the time stamp is not a finite number");
    // The log reader's plausibility limits (the configuration's [limits]), as for a file.
    if (auto m = io::check_time(row.t_s, limits_)) return fail("t", *m);
    if (i_ > 0 && !(row.t_s > t_[i_ - 1]))
      return fail("t", "time stamps must increase (the previous row's is not smaller)");
    for (const auto& [c, values] : columns_) {
      const double v = values[i_];
      if (std::isnan(v)) continue;
      if (!std::isfinite(v)) return fail(std::string(io::channel_name(c)), "the value is infinite");
      if (auto m = io::check_value(c, v, limits_))
        return fail(std::string(io::channel_name(c)), *m);
      row.set(c, v);
    }
    ++i_;
    return io::ReadStatus::row;
  }
  io::Error error() const override { return error_; }
  bool has_magnetometer() const override { return has(Channel::mag_y) && has(Channel::mag_z); }
  bool can_rewind() const override { return true; }
  bool rewind() override {
    i_ = 0;
    return true;
  }

 private:
  bool has(Channel c) const {
    for (const auto& col : columns_)
      if (col.first == c) return true;
    return false;
  }
  io::ReadStatus fail(const std::string& column, const std::string& message) {
    error_ = io::Error{};
    error_.kind = io::Error::Kind::data;
    error_.file = "<columns>";
    error_.line = i_ + 1;  // the row, counted from 1
    error_.column_name = column;
    error_.message = "row " + std::to_string(i_ + 1) + ": " + message;
    return io::ReadStatus::error;
  }

  const double* t_;
  std::size_t n_;
  std::vector<std::pair<Channel, const double*>> columns_;
  io::LogLimits limits_;
  std::size_t i_{0};
  io::Error error_;
};

/// The columns of a log dict, as contiguous double arrays of one length (kept alive by
/// the holder). Unknown names are the Python layer's business (it warns); truth columns
/// are kept or dropped as asked.
struct Columns {
  py::array_t<double, py::array::c_style | py::array::forcecast> t;
  std::vector<std::pair<Channel, py::array_t<double, py::array::c_style | py::array::forcecast>>>
      data;
  std::size_t n{0};

  Columns(const py::dict& log, bool with_truth) {
    if (!log.contains("t")) {
      io::Error e;
      e.message = "the log has no 't' column";
      e.file = "<columns>";
      raise(e);
    }
    t = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(log["t"]);
    if (!t || t.ndim() != 1)
      throw py::value_error("column 't' must be a one-dimensional array of numbers");
    n = static_cast<std::size_t>(t.shape(0));
    for (const auto& item : log) {
      const auto name = py::cast<std::string>(item.first);
      if (name == "t") continue;
      const auto c = channel(name);
      if (!c || (!with_truth && io::is_truth(*c))) continue;
      auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(item.second);
      if (!a || a.ndim() != 1)
        throw py::value_error("column '" + name + "' must be a one-dimensional array of numbers");
      if (static_cast<std::size_t>(a.shape(0)) != n)
        throw py::value_error("column '" + name + "' has " + std::to_string(a.shape(0)) +
                              " values, 't' has " + std::to_string(n));
      data.emplace_back(*c, std::move(a));
    }
  }
  [[nodiscard]] ArraySource source(const io::LogLimits& limits = {}) const {
    std::vector<std::pair<Channel, const double*>> cols;
    for (const auto& [c, a] : data) cols.emplace_back(c, a.data());
    return ArraySource(t.data(), n, std::move(cols), limits);
  }
};

py::array_t<double> to_array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

/// Reads a sensor log into columns: NaN where a row has no sample of a channel.
py::dict read_log(const std::string& path) {
  (void)os_path(path);
  io::SensorLogReader reader;
  std::vector<Channel> present;
  std::vector<double> t;
  std::vector<std::vector<double>> values;
  std::optional<io::Error> error;
  {
    py::gil_scoped_release release;
    error = reader.open(path, /*read_truth=*/true);
    if (!error) {
      for (std::size_t i = 0; i < io::kChannelCount; ++i)
        if (reader.has_column(static_cast<Channel>(i))) present.push_back(static_cast<Channel>(i));
      values.resize(present.size());
      io::LogRow row;
      for (;;) {
        const io::ReadStatus s = reader.next(row);
        if (s == io::ReadStatus::error) {
          error = reader.error();
          break;
        }
        if (s == io::ReadStatus::end) break;
        t.push_back(row.t_s);
        for (std::size_t k = 0; k < present.size(); ++k)
          values[k].push_back(row.has(present[k]) ? row[present[k]] : kNaN);
      }
    }
  }
  if (error) raise(*error);
  py::dict out;
  out["t"] = to_array(t);
  for (std::size_t k = 0; k < present.size(); ++k)
    out[py::str(std::string(io::channel_name(present[k])))] = to_array(values[k]);
  return out;
}

/// Writes columns as a sensor log (the contract's format), atomically.
void write_log(const std::string& path, const py::dict& log) {
  (void)os_path(path);
  const Columns cols(log, /*with_truth=*/true);
  std::vector<Channel> channels;
  for (const auto& [c, a] : cols.data) channels.push_back(c);
  std::optional<io::Error> error;
  {
    py::gil_scoped_release release;
    ArraySource source = cols.source();
    io::AtomicFile file;
    error = file.open(path);
    if (!error) {
      std::string buffer;
      io::append_log_header(buffer, channels);
      io::LogRow row;
      for (;;) {
        const io::ReadStatus s = source.next(row);
        if (s == io::ReadStatus::error) {
          error = source.error();
          break;
        }
        if (s == io::ReadStatus::end) break;
        io::append_log_row(buffer, row, channels);
        if (buffer.size() >= (std::size_t{1} << 16)) {
          file.write(buffer);
          buffer.clear();
        }
      }
      if (!error) {
        file.write(buffer);
        error = file.commit();
      } else {
        file.discard();
      }
    }
  }
  if (error) raise(*error);
}

// ---------------------------------------------------------------------------------------
// Estimates as columns

/// The estimate's columns, in the estimate file's order (docs/formats.md section 3 and
/// spinroll's own), gathered row by row.
struct EstimateColumns {
  bool diagnostics{false};
  std::vector<double> t, roll, roll_unwrapped, rate, bias, scale, sigma, bias_sigma, scale_sigma;
  std::vector<double> sources;
  std::vector<std::uint8_t> health;  // 0 ok, 1 coasting, 2 inconsistent, 3 lost
  std::vector<double> mag_innovation, mag_ratio, optical_innovation, optical_ratio;
  std::vector<double> t_sample;  // with instants rebuilt from arrival stamps

  void add(const EstimateRow& r) {
    // The log's stamp (the row's identity); the instant used goes to t_sample.
    if (r.retimed && r.t_text_size > 0) {
      double stamp = r.t_s;
      std::from_chars(r.t_text.data(), r.t_text.data() + r.t_text_size, stamp);
      t.push_back(stamp);
    } else {
      t.push_back(r.t_s);
    }
    if (r.retimed || !t_sample.empty()) t_sample.push_back(r.t_s);
    roll.push_back(r.roll_rad);
    roll_unwrapped.push_back(r.roll_unwrapped_rad);
    rate.push_back(r.rate_rad_s);
    bias.push_back(r.gyro_bias_rad_s);
    scale.push_back(r.gyro_scale_error);
    sigma.push_back(r.roll_sigma_rad);
    sources.push_back(r.sources);
    health.push_back(static_cast<std::uint8_t>(r.health));
    bias_sigma.push_back(r.gyro_bias_sigma_rad_s);
    scale_sigma.push_back(r.gyro_scale_error_sigma);
    if (!diagnostics) return;
    const auto diag = [](const UpdateDiagnostics<double>& d, std::vector<double>& nu,
                         std::vector<double>& ratio) {
      const bool none = d.status == UpdateStatus::skipped;
      nu.push_back(none ? kNaN : d.innovation);
      ratio.push_back(none ? kNaN : d.test_ratio);
    };
    diag(r.mag, mag_innovation, mag_ratio);
    diag(r.optical, optical_innovation, optical_ratio);
  }

  [[nodiscard]] py::dict to_dict() const {
    py::dict d;
    d["t"] = to_array(t);
    d["roll"] = to_array(roll);
    d["roll_unwrapped"] = to_array(roll_unwrapped);
    d["rate"] = to_array(rate);
    d["gyro_bias"] = to_array(bias);
    d["gyro_scale_error"] = to_array(scale);
    d["roll_sigma"] = to_array(sigma);
    py::array_t<std::uint8_t> s(static_cast<py::ssize_t>(sources.size()));
    for (std::size_t i = 0; i < sources.size(); ++i)
      s.mutable_data()[i] = static_cast<std::uint8_t>(sources[i]);
    d["sources"] = s;
    d["gyro_bias_sigma"] = to_array(bias_sigma);
    d["gyro_scale_error_sigma"] = to_array(scale_sigma);
    // The health as its words (docs/formats.md section 3), one a row.
    py::list words;
    for (const std::uint8_t h : health)
      words.append(std::string(to_string(static_cast<Health>(h))));
    d["health"] = py::array(words);
    if (diagnostics) {
      d["mag_innovation"] = to_array(mag_innovation);
      d["mag_test_ratio"] = to_array(mag_ratio);
      d["optical_innovation"] = to_array(optical_innovation);
      d["optical_test_ratio"] = to_array(optical_ratio);
    }
    if (t_sample.size() == t.size() && !t_sample.empty()) d["t_sample"] = to_array(t_sample);
    return d;
  }
};

class CollectingSink final : public EstimateSink {
 public:
  explicit CollectingSink(EstimateColumns& out) : out_(out) {}
  void row(const EstimateRow& r) override { out_.add(r); }
  /// Every few ten thousand rows (the GIL released around the run): a signal (Ctrl-C) is
  /// handled now, and its exception stops the run (raised by interrupted()).
  void progress(std::uint64_t, double) override {
    if (interrupted_) return;
    py::gil_scoped_acquire gil;
    interrupted_ = PyErr_CheckSignals() != 0;
  }
  [[nodiscard]] bool stopped() const override { return interrupted_; }
  /// Raises the exception a signal handler set (KeyboardInterrupt), if one did.
  void raise_if_interrupted() const {
    if (interrupted_) throw py::error_already_set();
  }

 private:
  EstimateColumns& out_;
  bool interrupted_{false};
};

py::dict summary_dict(const EstimateSummary& s) {
  const auto& t = s.tuning;
  const auto& c = s.counts;
  py::dict d;
  d["gyro_noise_sigma_rad_s"] = t.gyro_sigma_rad_s;
  d["gyro_noise_source"] = to_string(t.gyro_sigma_source);
  d["gyro_dt_s"] = t.gyro_dt_s;
  d["mag_noise_sigma"] = t.mag_sigma;
  d["mag_noise_source"] = to_string(t.mag_sigma_source);
  d["mag_field_strength"] = t.mag_field_strength;
  d["mag_delay_s"] = t.mag_delay_s;
  d["mag_delay_source"] = to_string(t.mag_delay_source);
  d["light_noise_sigma"] = py::make_tuple(t.light_sigma[0], t.light_sigma[1]);
  d["light_noise_source"] = to_string(t.light_sigma_source);
  if (t.mag_picture) {
    d["mag_verdict"] = to_string(t.mag_picture->adequacy.verdict);
    d["mag_score"] = t.mag_picture->adequacy.score;
  }
  py::dict counts;
  counts["rows"] = c.rows;
  counts["gyro_rows"] = c.gyro_rows;
  counts["mag_samples"] = c.mag_samples;
  counts["mag_accepted"] = c.mag_accepted;
  counts["mag_rejected"] = c.mag_rejected;
  counts["mag_weak"] = c.mag_weak;
  counts["mag_disturbed"] = c.mag_disturbed;
  counts["mag_stuck"] = c.mag_stuck;
  counts["mag_outside_spin"] = c.mag_outside_spin;
  counts["mag_recalibrations"] = c.mag_recalibrations;
  counts["reacquisitions"] = c.reacquisitions;
  counts["optical_events"] = c.optical_events;
  counts["optical_accepted"] = c.optical_accepted;
  counts["optical_rejected"] = c.optical_rejected;
  counts["resolver_updates"] = c.resolver_updates;
  counts["acc_samples"] = c.acc_samples;
  counts["acc_accepted"] = c.acc_accepted;
  counts["acc_rejected"] = c.acc_rejected;
  counts["acc_rate_updates"] = c.acc_rate_updates;
  counts["gyro_saturated"] = c.gyro_saturated;
  counts["saturations"] = c.saturations;
  counts["gyro_gaps"] = c.gyro_gaps;
  d["counts"] = counts;
  py::dict health;
  const double rows = static_cast<double>(std::max<std::uint64_t>(c.gyro_rows, 1));
  for (std::size_t i = 0; i < kHealthStates; ++i) {
    const std::string name(to_string(static_cast<Health>(i)));
    health[(name + "_fraction").c_str()] = static_cast<double>(c.health_rows[i]) / rows;
    if (c.health_rows[i] > 0) health[(name + "_first_t").c_str()] = c.health_first_t_s[i];
  }
  health["not_ok_scored_rows"] = c.unhealthy_scored;
  d["health"] = health;
  // What the body did over the log (docs/filter.md "Segments"), as estimate --json lists it.
  py::list segments;
  for (const Segment& g : s.segments) {
    py::dict seg;
    seg["kind"] = std::string(to_string(g.kind));
    seg["start_t"] = g.begin_s;
    seg["end_t"] = g.end_s;
    seg["turns"] = g.turns;
    seg["mean_rate_rad_s"] = g.mean_rate_rad_s();
    seg["gyro_samples"] = g.gyro_samples;
    segments.append(seg);
  }
  d["segments"] = segments;
  // The plausibility checks that fired (estimate --json's `warnings`), each with the key
  // to check.
  py::list warnings;
  for (const PlausibilityWarning& w : plausibility_warnings(s)) {
    py::dict item;
    item["check"] = w.check;
    item["key"] = w.key;
    item["message"] = w.message;
    warnings.append(item);
  }
  d["warnings"] = warnings;
  d["mag_calibrated_on_spin"] = s.mag_calibrated_on_spin;
  d["final_gyro_bias"] = s.final_errors.bias_rad_s;
  d["final_gyro_scale_error"] = s.final_errors.scale_error;
  d["final_roll_sigma"] = s.final_roll_sigma_rad;
  py::array_t<double> P({3, 3});
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) P.mutable_at(i, j) = s.final_covariance(i, j);
  d["final_covariance"] = P;
  return d;
}

void apply_baseline(EstimatorSettings& s, const std::string& baseline) {
  if (baseline.empty()) return;
  if (baseline == "gyro")
    s.mode = EstimatorMode::gyro_only;
  else if (baseline == "magnetometer")
    s.mode = EstimatorMode::magnetometer_only;
  else
    throw py::value_error("baseline must be 'gyro' or 'magnetometer', not '" + baseline + "'");
}

/// estimate over a log file or over columns; returns (estimate dict, summary dict).
py::tuple estimate(const py::object& log, const std::optional<std::string>& config,
                   const std::string& baseline, bool diagnostics, bool stream, bool smooth,
                   const std::string& scratch_dir) {
  EstimatorSettings settings = load_settings(config);
  apply_baseline(settings, baseline);
  if (smooth && (stream || diagnostics || !baseline.empty()))
    throw py::value_error("smooth goes with neither stream, diagnostics nor a baseline");
  SmoothOptions smoothing;
  smoothing.scratch_dir = scratch_dir;
  EstimateColumns out;
  out.diagnostics = diagnostics;
  EstimateSummary summary;
  std::optional<io::Error> error;
  CollectingSink sink(out);
  if (py::isinstance<py::str>(log)) {
    const auto path = os_path(py::cast<std::string>(log));
    py::gil_scoped_release release;
    error = smooth   ? smooth_log(path, settings, smoothing, sink, summary)
            : stream ? estimate_log_stream(path, settings, sink, summary)
                     : estimate_log(path, settings, sink, summary);
  } else {
    const Columns cols(py::cast<py::dict>(log), /*with_truth=*/false);
    py::gil_scoped_release release;
    ArraySource source = cols.source(settings.limits);
    error = smooth   ? smooth_rows(source, settings, smoothing, sink, summary)
            : stream ? estimate_stream(source, settings, sink, summary)
                     : estimate_rows(source, settings, sink, summary);
  }
  sink.raise_if_interrupted();
  if (error) raise(*error);
  return py::make_tuple(out.to_dict(), summary_dict(summary));
}

// ---------------------------------------------------------------------------------------
// Simulation, calibration, evaluation

py::dict simulate(const std::string& scenario_path, std::optional<std::uint64_t> seed,
                  const std::string& wmm_file) {
  (void)os_path(scenario_path);
  (void)os_path(wmm_file);
  sim::Scenario scenario;
  std::optional<io::Error> error;
  std::vector<Channel> columns;
  std::vector<double> t;
  std::vector<std::vector<double>> values;
  {
    py::gil_scoped_release release;
    error = config::load_scenario(scenario_path, scenario);
    sim::ReferenceFields fields;
    if (!error) error = sim::reference_fields(scenario, wmm_file, fields);
    if (!error) {
      sim::Simulator simulator(scenario, seed.value_or(scenario.seed), fields);
      columns = simulator.columns();
      values.resize(columns.size());
      io::LogRow row;
      while (simulator.next(row)) {
        t.push_back(row.t_s);
        for (std::size_t k = 0; k < columns.size(); ++k)
          values[k].push_back(row.has(columns[k]) ? row[columns[k]] : kNaN);
      }
    }
  }
  if (error) raise(*error);
  py::dict out;
  out["t"] = to_array(t);
  for (std::size_t k = 0; k < columns.size(); ++k)
    out[py::str(std::string(io::channel_name(columns[k])))] = to_array(values[k]);
  return out;
}

py::dict calibrate(const std::string& path, std::size_t max_samples) {
  (void)os_path(path);
  eval::MagnetometerCalibrationResult r;
  std::optional<io::Error> error;
  {
    py::gil_scoped_release release;
    error = eval::magnetometer_calibration(path, max_samples, r);
  }
  if (error) raise(*error);
  const auto& p = r.picture;
  const auto& a = p.adequacy;
  py::dict d;
  d["samples"] = r.samples;
  d["fitted"] = p.samples;
  d["verdict"] = to_string(a.verdict);
  d["score"] = a.score;
  d["reason"] = a.reason;
  d["radius_rms"] = a.radius_rms;
  d["noise_radius_rms"] = a.noise_radius_rms;
  d["coverage"] = a.coverage;
  if (p.calibration) {
    const auto& c = *p.calibration;
    d["offset"] = py::make_tuple(c.offset[0], c.offset[1]);
    d["soft_iron"] = py::make_tuple(c.soft_iron[0], c.soft_iron[1], c.soft_iron[2], c.soft_iron[3]);
    d["semi_major"] = c.semi_major;
    d["semi_minor"] = c.semi_minor;
    d["axis_ratio"] = c.axis_ratio();
    d["tilt_deg"] = c.tilt_deg;
    d["field_strength"] = c.field_strength();
  }
  return d;
}

/// The keys of `spinroll evaluate --json`.
py::dict evaluate(const std::string& estimate_path, const std::string& log_path, double settle_s,
                  const std::string& reference, int counts_per_rev) {
  (void)os_path(estimate_path);
  (void)os_path(log_path);
  eval::EvaluationOptions o;
  o.settle_s = settle_s;
  o.reference = reference;
  o.encoder_counts_per_rev = counts_per_rev;
  if (auto m = o.validate()) throw py::value_error(*m);
  eval::Evaluation r;
  std::optional<io::Error> error;
  {
    py::gil_scoped_release release;
    error = eval::evaluate(estimate_path, log_path, o, r);
  }
  if (error) raise(*error);
  py::dict d;
  d["reference"] = r.reference;
  d["settle_s"] = r.settle_s;
  d["samples"] = r.samples;
  d["offset_deg"] = r.offset_deg;
  d["rms_deg"] = r.rms_deg;
  d["max_deg"] = r.max_deg;
  d["raw_rms_deg"] = r.raw_rms_deg;
  d["raw_max_deg"] = r.raw_max_deg;
  if (r.shorter_than_settle) d["shorter_than_settle"] = true;
  const auto opt = [&d](const char* key, const std::optional<double>& v) {
    if (v) d[key] = *v;
  };
  opt("gyro_bias_error", r.gyro_bias_error);
  opt("gyro_scale_error_error", r.gyro_scale_error_error);
  opt("final_gyro_bias", r.final_gyro_bias);
  opt("final_gyro_scale_error", r.final_gyro_scale_error);
  opt("roll_nees_mean", r.roll_nees_mean);
  opt("edge_uncertainty_deg", r.edge_uncertainty_deg);
  if (r.reference == "encoder") {
    d["encoder_anomalies"] = r.encoder_anomalies;
    d["encoder_missed"] = r.encoder_missed;
    d["encoder_doubled"] = r.encoder_doubled;
    d["encoder_unscored"] = r.encoder_unscored;
    d["encoder_lost_rows"] = r.encoder_lost_rows;
    opt("edge_jitter_s", r.edge_jitter_s);
  }
  return d;
}

/// Writes estimate columns as an estimate file (for evaluate on an estimate held in memory).
void write_estimate(const std::string& path, const py::dict& est) {
  (void)os_path(path);
  using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;
  const char* names[] = {
      "t", "roll", "roll_unwrapped", "rate", "gyro_bias", "gyro_scale_error", "roll_sigma"};
  std::vector<Arr> cols;
  std::size_t n = 0;
  for (const char* name : names) {
    if (!est.contains(name))
      throw py::value_error(std::string("the estimate has no '") + name + "' column");
    Arr a = Arr::ensure(est[name]);
    if (!a || a.ndim() != 1)
      throw py::value_error(std::string("column '") + name + "' must be a one-dimensional array");
    if (cols.empty())
      n = static_cast<std::size_t>(a.shape(0));
    else if (static_cast<std::size_t>(a.shape(0)) != n)
      throw py::value_error(std::string("column '") + name + "' has a different length from 't'");
    cols.push_back(std::move(a));
  }
  const auto optional_column = [&](const char* name) -> std::optional<Arr> {
    if (!est.contains(name)) return std::nullopt;
    Arr a = Arr::ensure(est[name]);
    if (!a || a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
      throw py::value_error(std::string("column '") + name + "' must be an array as long as 't'");
    return a;
  };
  const std::optional<Arr> sources = optional_column("sources");
  const std::optional<Arr> bias_sigma = optional_column("gyro_bias_sigma");
  const std::optional<Arr> scale_sigma = optional_column("gyro_scale_error_sigma");
  std::optional<io::Error> error;
  {
    py::gil_scoped_release release;
    io::AtomicFile file;
    error = file.open(path);
    if (!error) {
      io::append_estimate_header(file.buffer());
      for (std::size_t i = 0; i < n; ++i) {
        EstimateRow r;
        r.t_s = cols[0].data()[i];
        r.roll_rad = cols[1].data()[i];
        r.roll_unwrapped_rad = cols[2].data()[i];
        r.rate_rad_s = cols[3].data()[i];
        r.gyro_bias_rad_s = cols[4].data()[i];
        r.gyro_scale_error = cols[5].data()[i];
        r.roll_sigma_rad = cols[6].data()[i];
        if (sources) r.sources = static_cast<std::uint8_t>(sources->data()[i]);
        if (bias_sigma) r.gyro_bias_sigma_rad_s = bias_sigma->data()[i];
        if (scale_sigma) r.gyro_scale_error_sigma = scale_sigma->data()[i];
        io::append_estimate_row(file.buffer(), r);
        file.written();
      }
      error = file.commit();
    }
  }
  if (error) raise(*error);
}

// ---------------------------------------------------------------------------------------
// The step-by-step estimator

/// Samples given with one time stamp form one log row; the row goes through the filter
/// when a sample with a later time stamp arrives, or at flush().
class Estimator {
 public:
  explicit Estimator(const std::optional<std::string>& config) : stream_(load_settings(config)) {}

  void gyro(double t, double rate) { add(t, {{Channel::gyro_x, rate}}); }
  void magnetometer(double t, double y, double z) {
    add(t, {{Channel::mag_y, y}, {Channel::mag_z, z}});
  }
  void light(double t, std::optional<double> l1, std::optional<double> l2) {
    std::vector<std::pair<Channel, double>> v;
    if (l1) v.emplace_back(Channel::light_1, *l1);
    if (l2) v.emplace_back(Channel::light_2, *l2);
    add(t, v);
  }
  void accelerometer(double t, double ay, double az) {
    add(t, {{Channel::acc_y, ay}, {Channel::acc_z, az}});
  }

  /// Processes the pending row; its estimate when it held a gyro sample, else None.
  py::object flush() {
    if (!pending_) return py::none();
    pending_ = false;
    EstimateRow out;
    if (!spinroll::estimate_row(stream_, row_, out)) return py::none();
    last_ = out;
    return row_dict(out);
  }

  /// The latest estimate (after flushing the pending row), None before the first gyro row.
  py::object current() {
    flush();
    if (!last_) return py::none();
    return row_dict(*last_);
  }
  py::dict summary() {
    flush();
    return summary_dict(stream_.summary());
  }
  py::object covariance() {
    flush();
    if (!stream_.started()) return py::none();
    const Eigen::Matrix3d P = stream_.summary().final_covariance;
    py::array_t<double> a({3, 3});
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a.mutable_at(i, j) = P(i, j);
    return a;
  }

 private:
  void add(double t, const std::vector<std::pair<Channel, double>>& values) {
    if (!std::isfinite(t)) throw py::value_error("the time stamp is not a finite number");
    if (auto m = io::check_time(t, stream_.settings().limits)) throw py::value_error(*m);
    if (pending_ && t != row_.t_s) {
      if (t < row_.t_s)
        throw py::value_error("time stamps must not go back: " + std::to_string(t) + " after " +
                              std::to_string(row_.t_s));
      flush();
    }
    if (!pending_) {
      if (have_last_t_ && !(t > last_t_))
        throw py::value_error("time stamps must increase: " + std::to_string(t) +
                              " after the row at " + std::to_string(last_t_));
      row_ = io::LogRow{};
      row_.t_s = t;
      pending_ = true;
      last_t_ = t;
      have_last_t_ = true;
    }
    for (const auto& [c, v] : values) {
      if (std::isnan(v)) continue;
      if (!std::isfinite(v))
        throw py::value_error(std::string(io::channel_name(c)) + " is infinite");
      if (auto m = io::check_value(c, v, stream_.settings().limits)) throw py::value_error(*m);
      row_.set(c, v);
    }
  }

  static py::dict row_dict(const EstimateRow& r) {
    py::dict d;
    d["t"] = r.t_s;
    d["roll"] = r.roll_rad;
    d["roll_unwrapped"] = r.roll_unwrapped_rad;
    d["rate"] = r.rate_rad_s;
    d["gyro_bias"] = r.gyro_bias_rad_s;
    d["gyro_scale_error"] = r.gyro_scale_error;
    d["roll_sigma"] = r.roll_sigma_rad;
    d["sources"] = static_cast<int>(r.sources);
    d["gyro_bias_sigma"] = r.gyro_bias_sigma_rad_s;
    d["gyro_scale_error_sigma"] = r.gyro_scale_error_sigma;
    d["health"] = std::string(to_string(r.health));
    return d;
  }

  StreamEstimator stream_;
  io::LogRow row_;
  bool pending_{false};
  double last_t_{0};
  bool have_last_t_{false};
  std::optional<EstimateRow> last_;
};

/// The estimator behind a Python instance, or a TypeError when there is none: an object of
/// another type, or an instance that __new__ made and __init__ never filled (its storage
/// holds no C++ object; pybind11 would hand it over as one).
Estimator& made(py::handle self) {
  if (!py::isinstance<Estimator>(self)) throw py::type_error("not a spinroll Estimator");
  auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
  py::detail::value_and_holder v = inst->get_value_and_holder(
      py::detail::get_type_info(typeid(Estimator)), /*throw_if_missing=*/true);
  if (!v.holder_constructed())
    throw py::type_error("the Estimator was not initialised (call Estimator(config))");
  return *v.value_ptr<Estimator>();
}

}  // namespace
}  // namespace spinroll::python

PYBIND11_MODULE(_spinroll, m) {
  using namespace spinroll::python;
  m.doc() = "spinroll's C++ core; use the spinroll package, which wraps it.";
  m.attr("__version__") = SPINROLL_VERSION;  // the project's, as `spinroll --version` says
  m.def("read_log", &read_log, py::arg("path"));
  m.def("write_log", &write_log, py::arg("path"), py::arg("log"));
  m.def("write_estimate", &write_estimate, py::arg("path"), py::arg("estimate"));
  m.def("estimate", &estimate, py::arg("log"), py::arg("config"), py::arg("baseline"),
        py::arg("diagnostics"), py::arg("stream"), py::arg("smooth"), py::arg("scratch_dir"));
  m.def("simulate", &simulate, py::arg("scenario"), py::arg("seed"), py::arg("wmm_file"));
  m.def("calibrate", &calibrate, py::arg("path"), py::arg("max_samples"));
  m.def("evaluate", &evaluate, py::arg("estimate"), py::arg("log"), py::arg("settle_s"),
        py::arg("reference"), py::arg("counts_per_rev"));
  // Every method takes its instance through made(): an instance made by __new__ alone has
  // no C++ object behind it, and calling it must raise, not crash the interpreter.
  py::class_<Estimator>(m, "Estimator")
      .def(py::init<const std::optional<std::string>&>(), py::arg("config"))
      .def(
          "gyro", [](py::handle e, double t, double rate) { made(e).gyro(t, rate); }, py::arg("t"),
          py::arg("rate"))
      .def(
          "magnetometer",
          [](py::handle e, double t, double y, double z) { made(e).magnetometer(t, y, z); },
          py::arg("t"), py::arg("y"), py::arg("z"))
      .def(
          "light",
          [](py::handle e, double t, std::optional<double> l1, std::optional<double> l2) {
            made(e).light(t, l1, l2);
          },
          py::arg("t"), py::arg("l1") = py::none(), py::arg("l2") = py::none())
      .def(
          "accelerometer",
          [](py::handle e, double t, double ay, double az) { made(e).accelerometer(t, ay, az); },
          py::arg("t"), py::arg("ay"), py::arg("az"))
      .def("flush", [](py::handle e) { return made(e).flush(); })
      .def("current", [](py::handle e) { return made(e).current(); })
      .def("summary", [](py::handle e) { return made(e).summary(); })
      .def("covariance", [](py::handle e) { return made(e).covariance(); });
}
