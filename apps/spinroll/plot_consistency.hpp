// The self-consistency figure (plot_consistency.cpp), for `spinroll report` on logs
// without truth or encoder.
#pragma once

#include <string>

#include "spinroll/eval/consistency_data.hpp"

namespace spinroll::cli::plot {

/// Draws the figure into `output` (PNG), all or nothing; prints what went wrong and
/// returns the exit status.
int draw_consistency(const eval::ConsistencyFigure& data, const std::string& title,
                     const std::string& output);

}  // namespace spinroll::cli::plot
