#include "spinroll/campaign/campaign.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <utility>

#include "config/scenario_overrides.hpp"
#include "io/toml_reader.hpp"
#include "spinroll/config/estimator_config.hpp"
#include "spinroll/io/bounded_read.hpp"
#include "spinroll/io/number_format.hpp"

namespace spinroll::campaign {
namespace {

/// A campaign's own files (the campaign, its scenario and configuration: TOML) are small:
/// read up to the TOML bound, so that /dev/zero fails at once.
std::optional<io::Error> read_bytes(const std::string& path, std::string& out) {
  return io::read_bounded(path, io::kMaxTomlBytes, "a campaign, scenario or configuration file",
                          out);
}

/// FNV-1a, 64 bits.
void hash_bytes(std::uint64_t& h, std::string_view bytes) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  h ^= 0xff;  // a separator, so that "ab" + "c" and "a" + "bc" differ
  h *= 0x100000001b3ull;
}

io::Error error_at(const std::string& file, const toml::source_region& where, std::string message) {
  io::Error e;
  e.file = file;
  e.line = where.begin.line;
  e.column = where.begin.column;
  e.message = std::move(message);
  return e;
}

/// A grid value's runs.csv cell: numbers in shortest round-trip form, arrays as
/// "[a b c]", strings as written (the CSV writer quotes them where needed).
std::optional<std::string> cell_text(const toml::node& n) {
  if (const auto* v = n.as_floating_point()) {
    std::string s;
    io::append_shortest(s, v->get());
    return s;
  }
  if (const auto* v = n.as_integer()) return std::to_string(v->get());
  if (const auto* v = n.as_boolean()) return std::string(v->get() ? "true" : "false");
  if (const auto* v = n.as_string()) return v->get();
  if (const auto* a = n.as_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      if (!e.is_number()) return std::nullopt;
      if (i) s += ' ';
      s += *cell_text(e);
    }
    return s + "]";
  }
  return std::nullopt;
}

std::string relative_to(const std::string& base_file, const std::string& path) {
  if (path.empty() || path.front() == '/') return path;
  const auto slash = base_file.find_last_of('/');
  return slash == std::string::npos ? path : base_file.substr(0, slash + 1) + path;
}

}  // namespace

std::optional<io::Error> load_campaign(const std::string& path, const std::string& default_wmm_file,
                                       Campaign& c) {
  c = Campaign{};
  c.file = path;
  std::string campaign_text;
  if (auto e = read_bytes(path, campaign_text)) return e;

  io::detail::TomlReader r(path);
  if (!r.ok()) return r.error();
  r.sections({"campaign", "grid"});
  std::string scenario, config;
  if (!r.has("campaign", "scenario"))
    return error_at(path, r.root().source(),
                    "'campaign.scenario' is required: the scenario file to run");
  r.get("campaign", "scenario", scenario);
  r.get("campaign", "config", config);
  r.get("campaign", "settle_s", c.settle_s, 0.0);
  r.get("campaign", "nees_interval_s", c.nees_interval_s, 0.0, 1e300, true);
  r.get("campaign", "diverged_deg", c.diverged_deg, 0.0, 1e300, true);
  if (!r.ok()) return r.error();

  // seeds: a count or a list of distinct seeds.
  const toml::node* seeds = r.root().at_path("campaign.seeds").node();
  if (seeds == nullptr) {
    c.seeds = {1};
  } else if (const auto* n = seeds->as_integer()) {
    if (n->get() < 1 || n->get() > 100000000)
      return error_at(path, seeds->source(),
                      "'campaign.seeds' must be a count from 1 to 1e8 or a list of seeds");
    for (std::int64_t s = 1; s <= n->get(); ++s) c.seeds.push_back(static_cast<std::uint64_t>(s));
  } else if (const auto* a = seeds->as_array()) {
    for (const toml::node& e : *a) {
      const auto* s = e.as_integer();
      if (s == nullptr || s->get() < 0)
        return error_at(path, e.source(), "'campaign.seeds' must hold whole numbers of at least 0");
      const auto seed = static_cast<std::uint64_t>(s->get());
      for (const std::uint64_t other : c.seeds)
        if (other == seed)
          return error_at(path, e.source(),
                          "'campaign.seeds' holds " + std::to_string(seed) + " twice");
      c.seeds.push_back(seed);
    }
    if (c.seeds.empty()) return error_at(path, seeds->source(), "'campaign.seeds' is empty");
  } else {
    return error_at(path, seeds->source(), "'campaign.seeds' must be a count or a list of seeds");
  }

  // The grid: each key's list of values, checked for a cell text here; the values
  // themselves are checked by the scenario reader below.
  std::vector<std::vector<std::string>> cells;
  std::vector<std::pair<std::string, std::string>> paths;  // each key's place in [grid]
  const auto add_key = [&](const std::string& dotted, const toml::node& list,
                           std::pair<std::string, std::string> where) -> std::optional<io::Error> {
    const auto* a = list.as_array();
    if (a == nullptr || a->empty())
      return error_at(path, list.source(), "'grid." + dotted + "' must be a list of values");
    c.grid_keys.push_back(dotted);
    paths.push_back(std::move(where));
    cells.emplace_back();
    for (const toml::node& e : *a) {
      auto t = cell_text(e);
      if (!t)
        return error_at(
            path, e.source(),
            "'grid." + dotted +
                "': a grid value is a number, a boolean, a string or an array of numbers");
      for (const auto& seen : cells.back())
        if (seen == *t)
          return error_at(path, e.source(), "'grid." + dotted + "' holds " + *t + " twice");
      cells.back().push_back(*t);
    }
    return std::nullopt;
  };
  if (const toml::table* grid = r.root().get_as<toml::table>("grid")) {
    for (const auto& [key, value] : *grid) {
      const std::string name(key.str());
      if (const toml::table* section = value.as_table()) {
        // gyro.bias_rad_s = [...] is the table "gyro" holding "bias_rad_s".
        for (const auto& [sub, list] : *section) {
          const std::string s(sub.str());
          if (auto e = add_key(name + "." + s, list, {name, s})) return e;
        }
      } else if (name.find('.') != std::string::npos) {
        // "gyro.bias_rad_s" = [...], quoted: one key.
        if (auto e = add_key(name, value, {name, ""})) return e;
      } else {
        return error_at(
            path, key.source(),
            "'grid." + name + "' is not a scenario key: write section.key, e.g. gyro.bias_rad_s");
      }
    }
  }
  {
    // Report unknown [campaign] keys (the grid was checked above).
    const toml::table* t = r.root().get_as<toml::table>("campaign");
    if (t != nullptr)
      for (const auto& [k, v] : *t) {
        const std::string_view name = k.str();
        if (name != "scenario" && name != "config" && name != "settle_s" && name != "seeds" &&
            name != "nees_interval_s" && name != "diverged_deg")
          return error_at(path, k.source(), "unknown key 'campaign." + std::string(name) + "'");
      }
  }

  c.scenario_file = relative_to(path, scenario);
  if (!config.empty()) {
    c.config_file = relative_to(path, config);
    if (auto e = config::load_estimator_config(c.config_file, c.settings)) return e;
  }

  // The fingerprint: what a result depends on besides its grid values and seed.
  std::uint64_t h = 0xcbf29ce484222325ull;
  std::string bytes;
  if (auto e = read_bytes(c.scenario_file, bytes)) return e;
  hash_bytes(h, bytes);
  bytes.clear();
  if (!c.config_file.empty())
    if (auto e = read_bytes(c.config_file, bytes)) return e;
  hash_bytes(h, bytes);
  for (const double v : {c.settle_s, c.nees_interval_s, c.diverged_deg}) {
    std::string s;
    io::append_shortest(s, v);
    hash_bytes(h, s);
  }
  for (const auto& k : c.grid_keys) hash_bytes(h, k);
  c.fingerprint = h;

  // Every point of the grid (the last key fastest), each scenario read with its values.
  std::size_t n_points = 1;
  for (const auto& v : cells) n_points *= v.size();
  if (n_points * c.seeds.size() > 100000000)
    return error_at(path, r.root().source(), "the campaign has more than 1e8 runs");
  for (std::size_t p = 0; p < n_points; ++p) {
    std::vector<std::size_t> index(cells.size());
    for (std::size_t k = cells.size(), rest = p; k-- > 0;) {
      index[k] = rest % cells[k].size();
      rest /= cells[k].size();
    }
    // The values are moved out of a fresh parse of the campaign file: a moved node keeps
    // its source (file, line), so an error in a value is reported where it was written.
    toml::table fresh;
    try {
      fresh = toml::parse(campaign_text, path);
    } catch (const toml::parse_error& err) {
      return error_at(path, err.source(), "invalid TOML: " + std::string(err.description()));
    }
    config::ScenarioOverrides overrides;
    GridPoint point;
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const auto& [first, second] = paths[k];
      toml::node_view<toml::node> place = fresh["grid"][first];
      if (!second.empty()) place = place[second];
      toml::array& list = *place.as_array();
      std::unique_ptr<toml::node> value;
      std::move(*list.get(index[k])).visit([&](auto&& v) {
        using T = std::remove_cvref_t<decltype(v)>;
        value = std::make_unique<T>(std::move(v));
      });
      overrides.emplace_back(c.grid_keys[k], std::move(value));
      point.cells.push_back(cells[k][index[k]]);
    }
    if (auto e = config::load_scenario(c.scenario_file, std::move(overrides), point.scenario)) {
      if (e->line == 0 && !c.grid_keys.empty()) {
        // An unknown key added by the grid has no line of its own: name the grid.
        std::string values;
        for (std::size_t k = 0; k < cells.size(); ++k)
          values += (k ? ", " : "") + c.grid_keys[k] + " = " + point.cells[k];
        io::Error g = error_at(path, r.root().get("grid")->source(),
                               e->message + " (grid point " + values + ")");
        g.kind = e->kind;
        return g;
      }
      return e;
    }
    if (!point.scenario.write_truth) {
      io::Error e;
      e.file = c.scenario_file;
      e.message =
          "a campaign scores against the truth: the scenario must not set output.truth = false";
      return e;
    }
    if (!(c.settle_s < point.scenario.duration_s)) {
      const toml::node* settle = r.root().at_path("campaign.settle_s").node();
      return error_at(path, settle ? settle->source() : r.root().source(),
                      "'campaign.settle_s' (" + std::to_string(c.settle_s) +
                          " s) must be shorter than the scenario's duration_s");
    }
    if (auto e = sim::reference_fields(point.scenario, default_wmm_file, point.fields)) return e;
    c.points.push_back(std::move(point));
  }
  return std::nullopt;
}

}  // namespace spinroll::campaign
