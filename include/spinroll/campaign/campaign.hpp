// A Monte Carlo campaign (docs/campaign.md): one scenario, an optional estimator
// configuration, a list of seeds and an optional grid of scenario keys; its runs are the
// grid's points times the seeds. Read from TOML; every scenario of the grid is read and
// checked before anything runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/error.hpp"
#include "spinroll/sim/scenario.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll::campaign {

/// A point of the grid: one value of every grid key, and the scenario it makes.
struct GridPoint {
  std::vector<std::string> cells;  ///< each key's value as runs.csv writes it
  sim::Scenario scenario;
  sim::ReferenceFields fields;
};

struct Campaign {
  std::string file;           ///< the campaign file
  std::string scenario_file;  ///< as resolved (relative to the campaign file's folder)
  std::string config_file;    ///< empty: the estimator's defaults
  EstimatorSettings settings;
  std::vector<std::uint64_t> seeds;
  double settle_s{10.0};               ///< scored from the first time stamp plus this on
  double nees_interval_s{1.0};         ///< the roll NEES over time: one instant every this many s
  double diverged_deg{10.0};           ///< a run whose max error exceeds this has diverged
  std::vector<std::string> grid_keys;  ///< "section.key", in alphabetical order
  std::vector<GridPoint> points;       ///< the grid's points, the last key varying fastest
  /// A hash of everything a run's result depends on besides its grid values and seed: the
  /// scenario's and the configuration's bytes and the scoring keys. Results in a directory
  /// are taken up again only under the same fingerprint.
  std::uint64_t fingerprint{0};

  [[nodiscard]] std::size_t runs() const noexcept { return points.size() * seeds.size(); }
  /// Run `index`'s grid point and seed: point-major, the seeds in the file's order.
  [[nodiscard]] std::size_t point_of(std::size_t run) const noexcept { return run / seeds.size(); }
  [[nodiscard]] std::uint64_t seed_of(std::size_t run) const noexcept {
    return seeds[run % seeds.size()];
  }
};

/// Reads a campaign file: `[campaign]` with `scenario` (required), `seeds` (a count n, for
/// the seeds 1..n, or a list), `config`, `settle_s`, `nees_interval_s`, `diverged_deg`;
/// `[grid]` with dotted scenario keys mapped to lists of values. Paths are relative to the
/// campaign file's folder. `default_wmm_file`: the magnetic model for `field_source = wmm`.
[[nodiscard]] std::optional<io::Error> load_campaign(const std::string& path,
                                                     const std::string& default_wmm_file,
                                                     Campaign& campaign);

}  // namespace spinroll::campaign
