#include "io/toml_reader.hpp"

#include <cmath>
#include <cstring>
#include <sstream>
#include <variant>

#include "spinroll/io/bounded_read.hpp"
#include "spinroll/io/units.hpp"

namespace spinroll::io::detail {
namespace {

/// How much of an unknown key its error message quotes: the longest known key, with room.
constexpr std::size_t kKeyChars = 80;

}  // namespace

TomlReader::TomlReader(const std::string& path) : path_(path == "-" ? "<stdin>" : path) {
  // "-" is standard input. The whole file is read, up to a bound: a configuration is
  // small, and /dev/zero or a log given by mistake must not fill the memory.
  std::string text;
  if (auto e =
          read_bounded(path, kMaxFileBytes, "a configuration, scenario or map (TOML) file", text)) {
    error_ = std::move(*e);
    return;
  }
  try {
    root_ = toml::parse(text, path_);
  } catch (const toml::parse_error& err) {
    Error e;
    e.file = path;
    e.line = err.source().begin.line;
    e.column = err.source().begin.column;
    e.message = "invalid TOML: " + std::string(err.description());
    error_ = e;
  }
}

bool TomlReader::set(std::string_view dotted, toml::node&& value) {
  if (error_) return false;
  const std::size_t dot = dotted.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == dotted.size() ||
      dotted.find('.', dot + 1) != std::string_view::npos) {
    fail_at(value.source(), "'" + std::string(dotted) + "' is not a key of the form section.key");
    return false;
  }
  const std::string section(dotted.substr(0, dot));
  const std::string key(dotted.substr(dot + 1));
  if (root_.contains(section) && !root_.get(section)->is_table()) {
    fail_at(value.source(), "'" + section + "' is not a section");
    return false;
  }
  if (!root_.contains(section)) root_.insert(section, toml::table{});
  toml::table& t = *root_.get_as<toml::table>(section);
  // An override written with one name of a key replaces the file's value under the other.
  for (const Alias& a : aliases_) {
    if (a.section != section) continue;
    if (a.key == key) t.erase(a.old_key);
    if (a.old_key == key) t.erase(a.key);
  }
  std::move(value).visit([&](auto&& v) { t.insert_or_assign(key, std::move(v)); });
  return true;
}

void TomlReader::fail_at(const toml::source_region& where, const std::string& message) {
  if (error_) return;
  Error e;
  e.file = where.path ? *where.path : path_;
  e.line = where.begin.line;
  e.column = where.begin.column;
  e.message = message;
  error_ = e;
}

void TomlReader::fail(std::string_view section, std::string_view key, const std::string& message) {
  if (error_) return;
  const std::string name = written(section, key);
  if (const toml::node* n = root_.at_path(name).node()) {
    fail_at(n->source(), "'" + name + "' " + message);
  } else {
    Error e;
    e.file = path_;
    e.message = "'" + name + "' " + message;
    error_ = e;
  }
}

void TomlReader::fail_check(const std::string& message) {
  if (error_) return;
  const auto is_name_char = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.';
  };
  for (std::size_t i = 0; i < message.size();) {
    if (!is_name_char(message[i])) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < message.size() && is_name_char(message[j])) ++j;
    std::string word = message.substr(i, j - i);
    while (!word.empty() && word.back() == '.') word.pop_back();  // end of a sentence
    i = j;
    const std::size_t dot = word.find('.');
    if (dot == std::string::npos || dot == 0 || word.find('.', dot + 1) != std::string::npos)
      continue;
    const toml::table* t = root_.get_as<toml::table>(word.substr(0, dot));
    if (t == nullptr) continue;
    const std::string section = word.substr(0, dot);
    const std::string key = word.substr(dot + 1);
    const toml::node* n = t->get(key);
    for (const Alias& a : aliases_) {
      if (n != nullptr) break;
      if (a.section == section && a.key == key) n = t->get(a.old_key);
      if (a.section == section && a.old_key == key) n = t->get(a.key);
    }
    if (n != nullptr) {
      fail_at(n->source(), message);
      return;
    }
  }
  Error e;
  e.file = path_;
  e.message = message;
  error_ = e;
}

void TomlReader::aliases(std::span<const Alias> list) {
  aliases_.insert(aliases_.end(), list.begin(), list.end());
}

const TomlReader::Alias* TomlReader::alias_used(std::string_view section,
                                                std::string_view key) const {
  const toml::table* t = table(section);
  if (t == nullptr || t->get(key) != nullptr) return nullptr;
  for (const Alias& a : aliases_)
    if (a.section == section && a.key == key && t->get(a.old_key) != nullptr) return &a;
  return nullptr;
}

std::string TomlReader::written(std::string_view section, std::string_view key) const {
  const Alias* a = alias_used(section, key);
  return std::string(section) + "." + std::string(a != nullptr ? a->old_key : key);
}

void TomlReader::sections(std::span<const std::string_view> names) {
  for (auto n : names) sections_.emplace_back(n);
  for (const auto& [k, v] : root_) {
    bool known = false;
    for (const auto& s : sections_) known = known || s == k.str();
    if (!known) {
      fail_at(k.source(), "unknown section '" + std::string(k.str()) + "'");
      return;
    }
    if (!v.is_table()) {
      fail_at(k.source(),
              "'" + std::string(k.str()) + "' must be a table ([" + std::string(k.str()) + "])");
      return;
    }
  }
}

bool TomlReader::has(std::string_view section) const {
  if (root_.get(section) != nullptr) return true;
  // A section in a group, "group.name".
  return section.find('.') != std::string_view::npos && table(section) != nullptr;
}

bool TomlReader::has(std::string_view section, std::string_view key) const {
  const toml::table* t = table(section);
  return t != nullptr && (t->get(key) != nullptr || alias_used(section, key) != nullptr);
}

const toml::table* TomlReader::table(std::string_view section) const {
  for (const auto& [name, t] : nested_)
    if (name == section) return t;
  if (const toml::table* t = root_.get_as<toml::table>(section)) return t;
  const auto dot = section.find('.');
  if (dot == std::string_view::npos || !groups_.count(std::string(section.substr(0, dot))))
    return nullptr;
  const toml::table* g = root_.get_as<toml::table>(section.substr(0, dot));
  return g == nullptr ? nullptr : g->get_as<toml::table>(section.substr(dot + 1));
}

const toml::node* TomlReader::node(std::string_view section, std::string_view key) {
  used_ = nullptr;
  const std::string s(section);
  seen_.insert(s + "." + std::string(key));
  for (const Alias& a : aliases_)
    if (a.section == section && a.key == key) seen_.insert(s + "." + std::string(a.old_key));
  if (error_) return nullptr;
  const toml::table* t = table(section);
  if (t == nullptr) return nullptr;
  const toml::node* n = t->get(key);
  std::string_view name = key;
  for (const Alias& a : aliases_) {
    if (a.section != section || a.key != key) continue;
    const toml::node* other = t->get(a.old_key);
    if (other == nullptr) continue;
    if (n != nullptr) {
      fail_at(other->source(), "'" + s + "." + std::string(a.old_key) + "' and '" + s + "." +
                                   std::string(name) + "' are two names of one key: give one");
      return nullptr;
    }
    n = other;
    name = a.old_key;
    used_ = &a;
  }
  return n;
}

std::optional<double> TomlReader::number(const toml::node& n) const {
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}

std::optional<double> TomlReader::number(const toml::node& n, const std::string& name, In unit) {
  // Under a datasheet name a number needs its unit, but for 0 (the same in every unit).
  if (used_ != nullptr && used_->needs_unit && !n.is_string() && number(n).value_or(1.0) != 0.0) {
    fail_at(n.source(), "'" + name + "' takes a value with its unit, e.g. \"1.5 " +
                            std::string(unit.unit) + "\"; a number alone goes under '" +
                            std::string(used_->section) + "." + std::string(used_->key) + "'");
    return std::nullopt;
  }
  if (auto x = number(n)) return x;
  const auto* s = n.as_string();
  if (s == nullptr || unit.unit.empty()) return std::nullopt;
  auto converted = units::convert(s->get(), unit.unit);
  if (const auto* message = std::get_if<std::string>(&converted)) {
    fail_at(n.source(), "'" + name + "': " + *message);
    return std::nullopt;
  }
  return std::get<double>(converted);
}

void TomlReader::get(std::string_view section, std::string_view key, std::optional<double>& v,
                     double lo, double hi, bool lo_open) {
  get(section, key, v, In{}, lo, hi, lo_open);
}

void TomlReader::get(std::string_view section, std::string_view key, double& v, In unit, double lo,
                     double hi, bool lo_open) {
  std::optional<double> x;
  get(section, key, x, unit, lo, hi, lo_open);
  if (x) v = *x;
}

void TomlReader::get(std::string_view section, std::string_view key, std::optional<double>& v,
                     In unit, double lo, double hi, bool lo_open) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const std::string name = written(section, key);
  const std::optional<double> x = number(*n, name, unit);
  if (error_) return;
  if (!x) {
    fail_at(n->source(), "'" + name + "' must be a number" +
                             (unit.unit.empty() ? std::string()
                                                : " (in " + std::string(unit.unit) +
                                                      ") or a string with a unit, e.g. \"1.5 " +
                                                      std::string(unit.unit) + "\""));
    return;
  }
  if (!std::isfinite(*x) || *x < lo || *x > hi || (lo_open && *x <= lo)) {
    std::ostringstream m;
    // A string's value is shown converted, in the key's unit (none for a ratio's "1").
    const std::string in = n->is_string() && unit.unit != "1" ? " " + std::string(unit.unit) : "";
    m << "'" << name << "' = " << *x << in;
    if (n->is_string()) m << " (" << quote_cell(n->as_string()->get()) << ")";
    m << " is out of range (" << (lo_open ? "above " : "at least ") << lo << ", at most " << hi
      << in << ")";
    fail_at(n->source(), m.str());
    return;
  }
  v = *x;
}

void TomlReader::get(std::string_view section, std::string_view key, double& v, double lo,
                     double hi, bool lo_open) {
  std::optional<double> x;
  get(section, key, x, lo, hi, lo_open);
  if (x) v = *x;
}

void TomlReader::get(std::string_view section, std::string_view key, int& v, long lo, long hi) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const std::string name = written(section, key);
  const auto* i = n->as_integer();
  if (i == nullptr) {
    fail_at(n->source(), "'" + name + "' must be an integer");
    return;
  }
  if (i->get() < lo || i->get() > hi) {
    fail_at(n->source(), "'" + name + "' = " + std::to_string(i->get()) + " is out of range [" +
                             std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return;
  }
  v = static_cast<int>(i->get());
}

void TomlReader::get(std::string_view section, std::string_view key, std::uint64_t& v) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const auto* i = n->as_integer();
  if (i == nullptr || i->get() < 0) {
    fail_at(n->source(), "'" + written(section, key) + "' must be a non-negative integer");
    return;
  }
  v = static_cast<std::uint64_t>(i->get());
}

void TomlReader::get(std::string_view section, std::string_view key, bool& v) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const auto* b = n->as_boolean();
  if (b == nullptr) {
    fail_at(n->source(), "'" + written(section, key) + "' must be true or false");
    return;
  }
  v = b->get();
}

void TomlReader::get(std::string_view section, std::string_view key, std::string& v,
                     std::span<const std::string_view> allowed) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const std::string name = written(section, key);
  const auto* s = n->as_string();
  if (s == nullptr) {
    fail_at(n->source(), "'" + name + "' must be a string");
    return;
  }
  if (allowed.size() > 0) {
    bool ok = false;
    std::string list;
    for (auto a : allowed) {
      ok = ok || a == s->get();
      list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
    }
    if (!ok) {
      fail_at(n->source(), "'" + name + "' = " + quote_cell(s->get()) + " is not one of " + list);
      return;
    }
  }
  v = s->get();
}

void TomlReader::get(std::string_view section, std::string_view key, std::vector<double>& v,
                     In unit) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const std::string name = written(section, key);
  const auto* a = n->as_array();
  if (a == nullptr) {
    fail_at(n->source(), "'" + name + "' must be an array of numbers");
    return;
  }
  std::vector<double> out;
  for (const toml::node& e : *a) {
    const std::optional<double> x = number(e, name, unit);
    if (error_) return;
    if (!x || !std::isfinite(*x)) {
      fail_at(e.source(), "'" + name + "' must hold only numbers");
      return;
    }
    if (std::fabs(*x) > kMaxMagnitude) {
      fail_at(e.source(), "'" + name + "' holds a number beyond +-1e15");
      return;
    }
    out.push_back(*x);
  }
  v = std::move(out);
}

void TomlReader::get(std::string_view section, std::string_view key, std::vector<std::string>& v) {
  const toml::node* n = node(section, key);
  if (n == nullptr) return;
  const std::string name = written(section, key);
  const auto* a = n->as_array();
  if (a == nullptr) {
    fail_at(n->source(), "'" + name + "' must be an array of strings");
    return;
  }
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    const auto* str = e.as_string();
    if (str == nullptr) {
      fail_at(e.source(), "'" + name + "' must hold only strings");
      return;
    }
    out.push_back(str->get());
  }
  v = std::move(out);
}

void TomlReader::finish() {
  if (error_) return;
  for (const auto& [group, node] : root_) {
    const std::string g(group.str());
    const toml::table* gt = node.as_table();
    if (!groups_.count(g) || gt == nullptr) continue;
    for (const auto& [section, value] : *gt) {
      const toml::table* t = value.as_table();
      const std::string prefix = g + "." + std::string(section.str());
      if (t == nullptr) {
        fail_at(section.source(), "unknown key " + quote_cell(prefix, kKeyChars));
        return;
      }
      for (const auto& [k, v] : *t) {
        const std::string name = prefix + "." + std::string(k.str());
        if (!seen_.count(name)) {
          fail_at(k.source(), "unknown key " + quote_cell(name, kKeyChars));
          return;
        }
      }
    }
  }
  for (const auto& [prefix, t] : nested_) {
    for (const auto& [k, value] : *t) {
      const std::string name = prefix + "." + std::string(k.str());
      if (!seen_.count(name)) {
        fail_at(k.source(), "unknown key " + quote_cell(name, kKeyChars));
        return;
      }
    }
  }
  for (const auto& [section, table] : root_) {
    const toml::table* t = table.as_table();
    if (t == nullptr || groups_.count(std::string(section.str()))) continue;
    for (const auto& [k, value] : *t) {
      const std::string name = std::string(section.str()) + "." + std::string(k.str());
      if (!seen_.count(name)) {
        fail_at(k.source(), "unknown key " + quote_cell(name, kKeyChars));
        return;
      }
    }
  }
}

}  // namespace spinroll::io::detail
