// What an estimator did: its rows, and each source module's counts (the modules' Counts
// hold their meaning). A baseline leaves the counts of the sources it has not at zero.
#pragma once

#include "spinroll/estimation/time_line.hpp"
#include "spinroll/sources/accelerometer/fusion.hpp"
#include "spinroll/sources/magnetometer/fusion.hpp"
#include "spinroll/sources/optical/fusion.hpp"

namespace spinroll {

struct EstimatorCounts : TimeLineCounts, MagnetometerCounts, OpticalCounts, AccelerometerCounts {};

}  // namespace spinroll
