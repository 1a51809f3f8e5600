// The table of estimator configuration keys (config/estimator_keys.hpp): consistent in itself,
// read by the loader key by key and under every other name, and the key tables of
// docs/formats.md section 4 list exactly its keys, other names, types and units.
#include "spinroll/config/estimator_keys.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/config/estimator_config.hpp"
#include "spinroll/report/report.hpp"

namespace spinroll {
namespace {

using config::EstimatorKey;
using config::KeyValue;

/// A value of the key's kind, in its range, that is not its default.
KeyValue other_value(const EstimatorKey& k) {
  const KeyValue d = k.get(EstimatorSettings{});
  return std::visit(
      [&](const auto& x) -> KeyValue {
        using T = std::remove_cvref_t<decltype(x)>;
        // A quarter into the range, clipped to [-1, 1].
        const double lo = std::max(k.lo, -1.0);
        const double hi = std::min(k.hi, 1.0);
        const double in_range = lo + 0.25 * (hi - lo);
        if constexpr (std::is_same_v<T, double>) {
          return x != 0.0 ? 0.5 * x : in_range;
        } else if constexpr (std::is_same_v<T, std::optional<double>>) {
          return std::optional<double>(in_range);
        } else if constexpr (std::is_same_v<T, int>) {
          return x + 1;
        } else if constexpr (std::is_same_v<T, bool>) {
          return !x;
        } else if constexpr (std::is_same_v<T, std::string>) {
          for (const std::string_view w : k.words)
            if (w != x) return std::string(w);
          return x;
        } else if constexpr (std::is_same_v<T, std::array<bool, 2>>) {
          return std::array<bool, 2>{true, false};
        } else {
          T y = x;
          for (double& v : y) v += 0.5;
          return y;
        }
      },
      d);
}

std::string toml_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

/// The value as TOML.
std::string toml_value(const KeyValue& value) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::remove_cvref_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>) {
          return toml_number(x);
        } else if constexpr (std::is_same_v<T, std::optional<double>>) {
          return toml_number(*x);
        } else if constexpr (std::is_same_v<T, int>) {
          return std::to_string(x);
        } else if constexpr (std::is_same_v<T, bool>) {
          return x ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::string>) {
          return "\"" + x + "\"";
        } else if constexpr (std::is_same_v<T, std::array<bool, 2>>) {
          std::string s = "[";
          for (std::size_t i = 0; i < 2; ++i)
            if (x[i]) s += (s.size() > 1 ? ", " : "") + std::to_string(i + 1);
          return s + "]";
        } else {
          std::string s = "[";
          for (const double v : x) s += (s.size() > 1 ? ", " : "") + toml_number(v);
          return s + "]";
        }
      },
      value);
}

/// The kind docs/formats.md section 4 writes in a key's type column.
std::string docs_type(const KeyValue& value) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::remove_cvref_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::optional<double>>)
          return "number";
        else if constexpr (std::is_same_v<T, int>)
          return "integer";
        else if constexpr (std::is_same_v<T, bool>)
          return "bool";
        else if constexpr (std::is_same_v<T, std::string>)
          return "string";
        else if constexpr (std::is_same_v<T, std::array<bool, 2>>)
          return "array of 1 and 2";
        else
          return std::to_string(x.size()) + " numbers";
      },
      value);
}

TEST(EstimatorKeys, TableIsConsistent) {
  const auto sections = config::estimator_sections();
  std::set<std::string> names;
  std::set<int> orders;
  const EstimatorSettings defaults;
  for (const EstimatorKey& k : config::estimator_keys()) {
    SCOPED_TRACE(k.dotted());
    EXPECT_TRUE(names.insert(k.dotted()).second) << "listed twice";
    for (const config::KeyAlias& a : k.aliases)
      EXPECT_TRUE(names.insert(std::string(k.section) + "." + std::string(a.name)).second);
    EXPECT_NE(std::find(sections.begin(), sections.end(), k.section), sections.end());
    EXPECT_EQ(config::find_estimator_key(k.section, k.name), &k);
    if (k.report_order > 0) {
      EXPECT_TRUE(orders.insert(k.report_order).second);
    }
    EXPECT_LT(k.lo, k.hi);
    EXPECT_TRUE(!k.unit_strings || !k.unit.empty());
    const KeyValue d = k.get(defaults);
    if (std::holds_alternative<std::string>(d)) {
      EXPECT_NE(std::find(k.words.begin(), k.words.end(), std::get<std::string>(d)), k.words.end());
      if (!k.reset_word.empty()) {
        EXPECT_EQ(std::get<std::string>(d), k.reset_word) << "the default";
      }
    }
    // set() stores what get() reads, and nothing else.
    EstimatorSettings s;
    const KeyValue v = other_value(k);
    ASSERT_NE(v, d);
    k.set(s, v);
    EXPECT_EQ(k.get(s), v);
    for (const EstimatorKey& other : config::estimator_keys()) {
      if (&other != &k) {
        EXPECT_EQ(other.get(s), other.get(defaults)) << other.dotted();
      }
    }
  }
  for (std::size_t i = 0; i < timing::kSensorCount; ++i) {
    const std::string name =
        std::string(timing::sensor_name(static_cast<timing::Sensor>(i))) + "_rate_hz";
    const EstimatorKey* k = config::find_estimator_key("timing", name);
    ASSERT_NE(k, nullptr) << name;
    EstimatorSettings s;
    k->set(s, std::optional<double>(50.0));
    EXPECT_EQ(s.timing.nominal_rate_hz[i], 50.0) << name;
  }
}

TEST(EstimatorKeys, LoaderReadsEveryKeyUnderEachName) {
  test::TempDir dir;
  const EstimatorSettings defaults;
  for (const EstimatorKey& k : config::estimator_keys()) {
    const KeyValue v = other_value(k);
    std::vector<std::pair<std::string, std::string>> spellings = {
        {std::string(k.name), toml_value(v)}};
    for (const config::KeyAlias& a : k.aliases)
      spellings.emplace_back(
          std::string(a.name),
          a.needs_unit ? "\"" + toml_value(v) + " " + std::string(k.unit) + "\"" : toml_value(v));
    for (const auto& [name, text] : spellings) {
      SCOPED_TRACE(std::string(k.section) + "." + name + " = " + text);
      const std::string path = dir.file("key.toml");
      test::write_file(path, "[" + std::string(k.section) + "]\n" + name + " = " + text + "\n");
      EstimatorSettings s;
      const auto e = config::load_estimator_config(path, s);
      ASSERT_FALSE(e) << e->to_string();
      EXPECT_EQ(k.get(s), v);
      for (const EstimatorKey& other : config::estimator_keys()) {
        if (&other == &k) continue;
        // Given offset or soft_iron, the calibration is "fixed".
        if (other.dotted() == "magnetometer.calibration" &&
            (k.dotted() == "magnetometer.offset" || k.dotted() == "magnetometer.soft_iron")) {
          EXPECT_EQ(other.get(s), KeyValue(std::string("fixed")));
          continue;
        }
        EXPECT_EQ(other.get(s), other.get(defaults)) << other.dotted();
      }
    }
  }
}

TEST(EstimatorKeys, ReportListsTheTableKeysInItsOrder) {
  const std::vector<report::SettingLine> lines =
      report::effective_settings(EstimatorSettings{}, Tuning{});
  std::vector<const EstimatorKey*> listed;
  for (const EstimatorKey& k : config::estimator_keys())
    if (k.report_order > 0) listed.push_back(&k);
  std::sort(listed.begin(), listed.end(),
            [](const auto* a, const auto* b) { return a->report_order < b->report_order; });
  ASSERT_EQ(lines.size(), listed.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i].section, listed[i]->section);
    EXPECT_EQ(lines[i].key, listed[i]->name);
  }
}

// ---------------------------------------------------------------------------------------
// docs/formats.md section 4

std::vector<std::string> cells(const std::string& row) {
  std::vector<std::string> out;
  std::size_t pos = 1;  // after the leading '|'
  for (;;) {
    const std::size_t bar = row.find('|', pos);
    if (bar == std::string::npos) break;
    std::string c = row.substr(pos, bar - pos);
    while (!c.empty() && c.front() == ' ') c.erase(0, 1);
    while (!c.empty() && c.back() == ' ') c.pop_back();
    out.push_back(c);
    pos = bar + 1;
  }
  return out;
}

/// The `names` of a key cell, "`a`, `b`".
std::vector<std::string> names_of(const std::string& cell) {
  std::vector<std::string> out;
  for (std::size_t pos = 0;;) {
    const std::size_t open = cell.find('`', pos);
    if (open == std::string::npos) break;
    const std::size_t close = cell.find('`', open + 1);
    out.push_back(cell.substr(open + 1, close - open - 1));
    pos = close + 1;
  }
  return out;
}

TEST(EstimatorKeys, DocsListEveryKeyWithItsUnitAndNoOther) {
  std::ifstream in(std::string(SPINROLL_SOURCE_DIR) + "/docs/formats.md");
  ASSERT_TRUE(in);
  std::string line;
  bool in_section = false;
  std::string section;               // of the current subsection; "" for dotted names
  std::map<std::string, int> rows;   // key -> rows documenting it
  std::set<std::string> aliases;     // "section.alias" documented
  std::vector<std::string> columns;  // of the current table
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) in_section = line.rfind("## 4.", 0) == 0;
    if (!in_section) continue;
    if (line.rfind("### ", 0) == 0) {
      const std::size_t open = line.find("`[");
      section = open == std::string::npos ? std::string()
                                          : line.substr(open + 2, line.find("]`", open) - open - 2);
      columns.clear();
      continue;
    }
    if (line.rfind("| key ", 0) == 0) {
      columns = cells(line);
      continue;
    }
    if (line.rfind("| `", 0) != 0) continue;
    ASSERT_FALSE(columns.empty()) << line;
    const std::vector<std::string> c = cells(line);
    // The last column (the meaning) may hold '|' of its own.
    ASSERT_GE(c.size(), columns.size()) << line;
    const auto column = [&](std::string_view name) -> std::optional<std::string> {
      for (std::size_t i = 0; i < columns.size(); ++i)
        if (columns[i] == name) return c[i];
      return std::nullopt;
    };
    // A row that points to the geometry keys of section 4.2 lists names only.
    const bool pointer = c[columns.size() - 1].rfind("geometry, section 4.2", 0) == 0;
    const EstimatorKey* first = nullptr;
    for (const std::string& name : names_of(c[0])) {
      std::string sec = section;
      std::string key = name;
      if (sec.empty()) {  // 4.2: section.key
        const std::size_t dot = name.find('.');
        ASSERT_NE(dot, std::string::npos) << line;
        sec = name.substr(0, dot);
        key = name.substr(dot + 1);
      }
      const EstimatorKey* k = config::find_estimator_key(sec, key);
      if (k == nullptr) {
        // Another name of the row's key.
        ASSERT_NE(first, nullptr) << sec << "." << key << " is no key of the table";
        const bool alias = std::any_of(first->aliases.begin(), first->aliases.end(),
                                       [&](const config::KeyAlias& a) { return a.name == key; });
        EXPECT_TRUE(alias) << sec << "." << key << " is neither a key nor another name of "
                           << first->dotted();
        aliases.insert(sec + "." + key);
        continue;
      }
      if (first == nullptr) first = k;
      if (pointer) continue;
      ++rows[k->dotted()];
      if (const auto unit = column("unit")) {
        EXPECT_EQ(*unit, k->unit) << k->dotted();
      } else {
        EXPECT_EQ(k->unit, "") << k->dotted() << ": the docs' table has no unit column";
      }
      if (const auto type = column("type")) {
        EXPECT_EQ(*type, docs_type(k->get({}))) << k->dotted();
      }
    }
  }
  for (const EstimatorKey& k : config::estimator_keys()) {
    EXPECT_EQ(rows[k.dotted()], 1) << k.dotted() << ": rows of docs/formats.md section 4";
    for (const config::KeyAlias& a : k.aliases)
      EXPECT_EQ(aliases.count(std::string(k.section) + "." + std::string(a.name)), 1u)
          << k.dotted() << ": its other name " << a.name << " is not listed";
  }
  EXPECT_EQ(rows.size(), config::estimator_keys().size());
}

TEST(EstimatorKeys, ReadmeListsOnlyKeysOfTheTable) {
  // README's "Estimator configuration": TOML blocks (indented four spaces) of sections and
  // keys, a key commented out when it is measured by default. Each is a key of the table or
  // another name of one.
  std::ifstream in(std::string(SPINROLL_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in);
  std::string line, section;
  bool in_chapter = false;
  int listed = 0;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) in_chapter = line == "## Estimator configuration";
    if (!in_chapter || line.rfind("    ", 0) != 0) continue;
    std::string_view l = std::string_view(line).substr(4);
    if (l.size() > 2 && l.front() == '[' && l.back() == ']') {
      section = std::string(l.substr(1, l.size() - 2));
      continue;
    }
    if (l.rfind("# ", 0) == 0) l.remove_prefix(2);
    const std::size_t eq = l.find(" = ");
    if (section.empty() || eq == std::string_view::npos || eq == 0 ||
        !std::islower(static_cast<unsigned char>(l[0])))
      continue;
    const std::string_view name = l.substr(0, eq);
    if (name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string_view::npos)
      continue;
    ++listed;
    bool known = config::find_estimator_key(section, name) != nullptr;
    for (const EstimatorKey& k : config::estimator_keys())
      if (k.section == section)
        for (const config::KeyAlias& a : k.aliases) known = known || a.name == name;
    EXPECT_TRUE(known) << "README.md lists " << section << "." << name
                       << ", which is no key of the configuration";
  }
  EXPECT_GT(listed, 40);  // the chapter was found and read
}

}  // namespace
}  // namespace spinroll
