// The figures of a campaign's directory (docs/campaign.md), drawn by gnuplot (gnuplot.hpp):
// rms.png, the distribution of the roll RMS error per grid point (the fraction of runs at or
// below each RMS, one curve a point), and nees.png, the mean roll NEES over time with its
// 95 % chi-square band.
#pragma once

#include <string>
#include <vector>

#include "spinroll/campaign/results.hpp"
#include "spinroll/report/gnuplot.hpp"
#include "spinroll/report/outcome.hpp"

namespace spinroll::report {

inline constexpr const char* kRmsFigure = "rms.png";
inline constexpr const char* kNeesFigure = "nees.png";

/// Draws the figures that have data (no run gave an RMS or a NEES: no figure) into the
/// directory `into`, each all or nothing; `drawn` gets the names of those written, in order.
/// The outcome's warnings are gnuplot's messages, also those of a figure drawn before one
/// that failed.
[[nodiscard]] Outcome draw_campaign_figures(const campaign::ResultsHeader& header,
                                            const std::vector<campaign::PointSummary>& points,
                                            const TempDir& into, std::vector<std::string>& drawn);

}  // namespace spinroll::report
