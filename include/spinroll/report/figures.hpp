// The named figures of `spinroll plot` and `spinroll report`, composed from the eval data
// (eval/plot_data.hpp, calibration_data.hpp, consistency_data.hpp, allan.hpp) and drawn
// by gnuplot (gnuplot.hpp). Each draws its data into `output` (its extension names the
// format, figure_format()), all or nothing, and returns how that went.
#pragma once

#include <string>

#include "spinroll/eval/allan.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/consistency_data.hpp"
#include "spinroll/eval/plot_data.hpp"
#include "spinroll/report/outcome.hpp"

namespace spinroll::report {

/// Fig. 2: a log's signals. `options` as the data were read with (zoom, revolutions).
[[nodiscard]] Outcome draw_signals(const eval::SignalsFigure& data,
                                   const eval::PlotOptions& options, const std::string& title,
                                   const std::string& output);
/// Fig. 3: an estimate against the truth; `baseline_name` names the baseline's curve.
[[nodiscard]] Outcome draw_estimate(const eval::EstimateFigure& data,
                                    const eval::PlotOptions& options,
                                    const std::string& baseline_name, const std::string& title,
                                    const std::string& output);
/// Fig. 6: the magnetometer calibration picture.
[[nodiscard]] Outcome draw_calibration(const eval::MagnetometerCalibrationResult& data,
                                       const std::string& title, const std::string& output);
/// Fig. 7: the roll from the magnetometer alone and from the complex sensor against the
/// reference (truth, encoder), over a zoom window and their errors over the whole run.
[[nodiscard]] Outcome draw_complex(const eval::ComplexFigure& data,
                                   const eval::PlotOptions& options, const std::string& title,
                                   const std::string& output);
/// The gyro's Allan deviation: the log-log curve with its 1-sigma bars, the -1/2 slope
/// line of the angle random walk and the bias instability at the minimum.
[[nodiscard]] Outcome draw_allan(const eval::GyroAllan& data, const std::string& title,
                                 const std::string& output);
/// The self-consistency figure of a log without truth or encoder: each source's
/// innovations with their 3-sigma bounds and their block-mean NIS against its chi-square
/// bounds, the sources used over time, and the gyro error estimates with their 3-sigma
/// bands.
[[nodiscard]] Outcome draw_consistency(const eval::ConsistencyFigure& data,
                                       const std::string& title, const std::string& output);

}  // namespace spinroll::report
