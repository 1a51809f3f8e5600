// The gyro's Allan deviation figure (plot_allan.cpp), for `spinroll plot allan` and
// `spinroll report`.
#pragma once

#include <string>

#include "spinroll/eval/allan.hpp"

namespace spinroll::cli::plot {

/// Draws the log-log curve with its 1-sigma bars, the -1/2 slope line of the angle random
/// walk and the bias instability at the minimum into `output` (its extension names the
/// format), all or nothing; prints what went wrong and returns the exit status.
int draw_allan(const eval::GyroAllan& data, const std::string& title, const std::string& output);

}  // namespace spinroll::cli::plot
