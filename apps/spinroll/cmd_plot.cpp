// spinroll plot signals LOG.csv -o FIG.png [--title T] [--zoom T0:T1]
// spinroll plot estimate EST.csv --truth LOG.csv -o FIG.png [--baseline EST2.csv] [--title T]
//                        [--settle S] [--zoom T0:T1]
// spinroll plot calibration LOG.csv -o FIG.png [--title T] [--max-points N]
// spinroll plot complex EST.csv --truth LOG.csv -o FIG.png [--baseline MAG.csv] [--title T]
//                       [--settle S] [--zoom T0:T1] [--counts-per-rev N]
// spinroll plot allan LOG.csv -o FIG.png [--title T]
// The seed paper's figures, drawn by gnuplot: Fig. 2 (a log's signals), Fig. 3 (an
// estimate against the truth), Fig. 6 (the magnetometer calibration picture) and Fig. 7
// (the magnetometer alone and the complex sensor against the reference), and the gyro's
// Allan deviation. FIG's extension (.png, .svg, .pdf) picks the format. The eval library
// reads, decimates and calibrates, the report library (report/figures.hpp) composes and
// draws the figures; this file reads the arguments and prints what went wrong.
#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include "common.hpp"
#include "files.hpp"
#include "spinroll/eval/allan.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/plot_data.hpp"
#include "spinroll/report/figure.hpp"
#include "spinroll/report/figures.hpp"

namespace spinroll::cli {
namespace {

using report::basename;
using report::g;
using report::parse_zoom;
using report::window_text;
using report::zoom_range_error;

// ---------------------------------------------------------------------------------------
// Options

struct SignalsOptions {
  std::string log;
  std::string output;
  std::string title;
  std::string zoom;
};

struct EstimatePlotOptions {
  std::string estimate;
  std::string truth;
  std::string baseline;
  std::string output;
  std::string title;
  std::string zoom;
  double settle_s{10.0};
};

// ---------------------------------------------------------------------------------------
// Fig. 2: signals

int run_signals(const SignalsOptions& given) {
  if (const int status = check_figure_files({given.log}, given.output); status != kOk)
    return status;
  SignalsOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.log}); status != kOk) return status;
  eval::PlotOptions options;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::SignalsFigure data;
  if (auto e = eval::read_signals_figure(o.log, options, data)) return report(*e);
  warn_unknown(o.log, data.unknown_columns);
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }
  const std::string title = o.title.empty() ? "Sensor log " + basename(o.log) + " (" +
                                                  std::to_string(data.rows) + " rows, " +
                                                  window_text(data.run) + ")"
                                            : o.title;
  return print_outcome(report::draw_signals(data, options, title, o.output));
}

// ---------------------------------------------------------------------------------------
// Fig. 3: estimate against the truth

int run_estimate(const EstimatePlotOptions& given) {
  if (const int status =
          check_figure_files({given.estimate, given.truth, given.baseline}, given.output);
      status != kOk)
    return status;
  EstimatePlotOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.estimate, &o.truth, &o.baseline}); status != kOk)
    return status;
  eval::PlotOptions options;
  options.settle_s = o.settle_s;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::EstimateFigure data;
  if (auto e = eval::read_estimate_figure(o.estimate, o.truth, o.baseline, options, data))
    return report(*e);
  warn_unknown(o.truth, data.unknown_columns);
  if (!o.baseline.empty() && !data.has_baseline)
    print_warning("--baseline " + o.baseline +
                  " not drawn: the log has no roll_true to score it against");
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }
  const std::string title =
      o.title.empty()
          ? "Roll estimate " + basename(o.estimate) +
                (data.has_truth ? " against the truth in " : " with the log ") + basename(o.truth)
          : o.title;
  return print_outcome(
      report::draw_estimate(data, options, "baseline " + basename(o.baseline), title, o.output));
}

// ---------------------------------------------------------------------------------------
// Fig. 6: the magnetometer calibration picture

struct CalibrationPlotOptions {
  std::string log;
  std::string output;
  std::string title;
  std::size_t max_points{eval::kCalibrationPlotPoints};
};

int run_calibration(const CalibrationPlotOptions& given) {
  if (const int status = check_figure_files({given.log}, given.output); status != kOk)
    return status;
  CalibrationPlotOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.log}); status != kOk) return status;
  eval::MagnetometerCalibrationResult data;
  if (auto e = eval::magnetometer_calibration(o.log, eval::kCalibrationSamples, o.max_points, data))
    return report(*e);
  if (!data.picture.calibration)
    print_warning(o.log + ": no calibration: " + to_string(*data.picture.failure) +
                  "; the figure shows the raw samples only");
  const std::string title =
      o.title.empty() ? "Magnetometer calibration of " + basename(o.log) : o.title;
  return print_outcome(report::draw_calibration(data, title, o.output));
}

// ---------------------------------------------------------------------------------------
// Fig. 7: the magnetometer alone and the complex sensor against the reference

struct ComplexPlotOptions {
  std::string estimate;
  std::string truth;
  std::string baseline;
  std::string smoothed;
  std::string output;
  std::string title;
  std::string zoom;
  double settle_s{10.0};
  int counts_per_rev{24};
};

int run_complex(const ComplexPlotOptions& given) {
  if (const int status =
          check_figure_files({given.estimate, given.baseline, given.truth}, given.output);
      status != kOk)
    return status;
  ComplexPlotOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.estimate, &o.baseline, &o.truth}); status != kOk)
    return status;
  eval::PlotOptions options;
  options.settle_s = o.settle_s;
  options.encoder_counts_per_rev = o.counts_per_rev;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::ComplexFigure data;
  if (auto e =
          eval::read_complex_figure(o.estimate, o.baseline, o.smoothed, o.truth, options, data))
    return report(*e);
  warn_unknown(o.truth, data.unknown_columns);
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }
  const std::string title =
      o.title.empty()
          ? "Roll from the magnetometer and the complex sensor against the reference: " +
                basename(o.truth)
          : o.title;
  return print_outcome(report::draw_complex(data, options, title, o.output));
}

// ---------------------------------------------------------------------------------------
// The gyro's Allan deviation

struct AllanPlotOptions {
  std::string log;
  std::string output;
  std::string title;
};

int run_allan(const AllanPlotOptions& o) {
  if (const int status = check_figure_files({o.log}, o.output); status != kOk) return status;
  std::optional<eval::GyroAllan> data;
  if (auto e = eval::log_gyro_allan(o.log, {}, data)) return report(*e);
  if (!data) {
    print_error(display_name(o.log) +
                ": no steady part of the gyro long enough for an Allan deviation (at least " +
                std::to_string(eval::GyroAllanOptions{}.min_samples) +
                " samples without a trend in the rate)");
    return kInvalidData;
  }
  const std::string title =
      o.title.empty() ? "Gyro Allan deviation of " + basename(display_name(o.log)) : o.title;
  return print_outcome(report::draw_allan(*data, title, o.output));
}

}  // namespace

void add_plot(CLI::App& app, int& exit_code) {
  CLI::App* plot = app.add_subcommand(
      "plot", "Draw the seed paper's figures as PNG, SVG or PDF (needs gnuplot)");
  plot->require_subcommand(1);

  auto s = std::make_shared<SignalsOptions>();
  CLI::App* signals = plot->add_subcommand(
      "signals", "Fig. 2: a log's angular rate over the run and its sensors over a zoom window");
  signals->add_option("LOG", s->log, "Sensor log (CSV, docs/formats.md section 2)")->required();
  signals->add_option("-o,--output", s->output, kFigureOutputHelp)->required();
  signals->add_option("--title", s->title, "Figure title (default: from the file name)");
  signals
      ->add_option("--zoom", s->zoom,
                   "Zoom window T0:T1 in seconds (default: 3 revolutions at the median "
                   "rate, from 1 s after the start)")
      ->check(zoom_validator());
  signals->callback([s, &exit_code] { exit_code = run_signals(*s); });

  auto e = std::make_shared<EstimatePlotOptions>();
  CLI::App* estimate = plot->add_subcommand(
      "estimate", "Fig. 3: roll, roll error with its 3-sigma band, gyro bias and scale factor");
  estimate->add_option("ESTIMATE", e->estimate, "Estimate (CSV) written by spinroll estimate")
      ->required();
  estimate->add_option("--truth", e->truth, "The sensor log the estimate was made from")
      ->required();
  estimate->add_option("-o,--output", e->output, kFigureOutputHelp)->required();
  estimate->add_option("--baseline", e->baseline,
                       "A second estimate whose roll error is drawn for comparison, e.g. "
                       "spinroll estimate --baseline magnetometer");
  estimate->add_option("--title", e->title, "Figure title (default: from the file names)");
  estimate
      ->add_option("--settle", e->settle_s,
                   "Seconds from the log's first time stamp until the filter counts as "
                   "settled: the error is summarised, the y axes fitted and the zoom "
                   "window starts from then on")
      ->check(finite_number())
      ->check(non_negative())
      ->capture_default_str();
  estimate
      ->add_option("--zoom", e->zoom,
                   "Zoom window T0:T1 in seconds for the roll panel (default: 3 "
                   "revolutions at the median rate, from the settling time)")
      ->check(zoom_validator());
  estimate->callback([e, &exit_code] { exit_code = run_estimate(*e); });

  auto c = std::make_shared<CalibrationPlotOptions>();
  CLI::App* calibration = plot->add_subcommand(
      "calibration",
      "Fig. 6: the magnetometer calibration picture, raw samples with the fitted ellipse and "
      "the calibrated samples with the unit circle");
  calibration->add_option("LOG", c->log, "Sensor log (CSV) with mag_y and mag_z")->required();
  calibration->add_option("-o,--output", c->output, kFigureOutputHelp)->required();
  calibration->add_option("--title", c->title, "Figure title (default: from the file name)");
  calibration
      ->add_option("--max-points", c->max_points,
                   "Samples drawn in each panel, taken evenly over the log (the fit uses "
                   "up to " +
                       std::to_string(eval::kCalibrationSamples) + ")")
      ->check(count_validator())
      ->capture_default_str();
  calibration->callback([c, &exit_code] { exit_code = run_calibration(*c); });

  auto x = std::make_shared<ComplexPlotOptions>();
  CLI::App* complex = plot->add_subcommand(
      "complex",
      "Fig. 7: the roll from the magnetometer alone and from the complex sensor against the "
      "reference (truth and/or encoder) over a zoom window, and their errors over the run");
  complex->add_option("ESTIMATE", x->estimate, "The complex sensor's estimate (spinroll estimate)")
      ->required();
  complex->add_option("--truth", x->truth, "The sensor log: roll_true when simulated, encoder")
      ->required();
  complex->add_option("-o,--output", x->output, kFigureOutputHelp)->required();
  complex->add_option(
      "--baseline", x->baseline,
      "The magnetometer-alone estimate (spinroll estimate --baseline magnetometer)");
  complex->add_option(
      "--smoothed", x->smoothed,
      "The smoothed estimate (spinroll estimate --smooth), drawn beside the forward one");
  complex->add_option("--title", x->title, "Figure title (default: from the file name)");
  complex
      ->add_option("--settle", x->settle_s,
                   "Seconds from the log's first time stamp until the errors are scored, "
                   "the offsets measured and the zoom window starts")
      ->check(finite_number())
      ->check(non_negative())
      ->capture_default_str();
  complex
      ->add_option("--zoom", x->zoom,
                   "Zoom window T0:T1 in seconds for the roll panel (default: 3 "
                   "revolutions at the median rate, from the settling time)")
      ->check(zoom_validator());
  complex->add_option("--counts-per-rev", x->counts_per_rev, "Encoder counts per revolution")
      ->check(CLI::Range(1, 1000000000))
      ->capture_default_str();
  complex->callback([x, &exit_code] { exit_code = run_complex(*x); });

  auto a = std::make_shared<AllanPlotOptions>();
  CLI::App* allan = plot->add_subcommand(
      "allan",
      "The gyro's overlapping Allan deviation from the log's still or steady part, with the "
      "angle random walk (-1/2 slope at tau = 1 s) and the bias instability (the minimum)");
  allan->add_option("LOG", a->log, "Sensor log (CSV) with gyro_x; - for standard input")
      ->required();
  allan->add_option("-o,--output", a->output, kFigureOutputHelp)->required();
  allan->add_option("--title", a->title, "Figure title (default: from the file name)");
  allan->callback([a, &exit_code] { exit_code = run_allan(*a); });
}

}  // namespace spinroll::cli