#include "spinroll/campaign/results.hpp"

#include <algorithm>
#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "spinroll/io/number_format.hpp"

namespace spinroll::campaign {
namespace {

constexpr const char* kMagic = "# spinroll campaign results:";

// The columns after the grid's.
constexpr const char* kColumns[] = {
    "rms_deg",         "max_deg",  "offset_deg", "gyro_bias_error", "gyro_scale_error_error",
    "roll_nees_mean",  "nis_mean", "status",     "samples",         "final_nees",
    "roll_nees_series"};
constexpr std::size_t kFixedColumns = 2 + sizeof kColumns / sizeof kColumns[0];

void append_number(std::string& out, double v) {
  if (std::isfinite(v)) io::append_shortest(out, v);
}

/// A CSV cell: quoted when it holds a comma, a quote or a line break.
void append_cell(std::string& out, const std::string& cell) {
  if (cell.find_first_of(",\"\n\r") == std::string::npos) {
    out += cell;
    return;
  }
  out += '"';
  for (const char c : cell) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

/// Splits a CSV line (quotes as append_cell writes them); false when a quote is unbalanced.
bool split_csv(std::string_view line, std::vector<std::string>& cells) {
  cells.clear();
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cell += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cell += c;
      }
    } else if (c == '"' && cell.empty()) {
      quoted = true;
    } else if (c == ',') {
      cells.push_back(std::move(cell));
      cell.clear();
    } else {
      cell += c;
    }
  }
  if (quoted) return false;
  cells.push_back(std::move(cell));
  return true;
}

bool parse_double(std::string_view s, double& v) {
  if (s.empty()) {
    v = kNaN;
    return true;
  }
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc{} && p == s.data() + s.size() && std::isfinite(v);
}

template <typename T>
bool parse_unsigned(std::string_view s, T& v) {
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && ec == std::errc{} && p == s.data() + s.size();
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::string s;
  io::append_shortest(s, v);
  return s;
}

/// A grid cell in JSON: a number, an array of numbers, a boolean, else a string.
std::string json_cell(const std::string& cell) {
  double v = 0;
  if (parse_double(cell, v) && !cell.empty()) return json_number(v);
  if (cell == "true" || cell == "false") return cell;
  if (cell.size() >= 2 && cell.front() == '[' && cell.back() == ']') {
    std::string out = "[";
    std::istringstream in(cell.substr(1, cell.size() - 2));
    std::string item;
    bool numbers = true, first = true;
    while (in >> item) {
      if (!parse_double(item, v)) numbers = false;
      out += (first ? "" : ", ") + json_number(v);
      first = false;
    }
    if (numbers) return out + "]";
  }
  return io::json_quoted(cell);
}

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

struct Mean {
  double sum{0};
  std::size_t n{0};
  void add(double v) {
    if (std::isfinite(v)) sum += v, ++n;
  }
  [[nodiscard]] double value() const { return n ? sum / static_cast<double>(n) : kNaN; }
};

}  // namespace

std::string_view to_string(RunStatus s) noexcept {
  switch (s) {
    case RunStatus::ok:
      return "ok";
    case RunStatus::diverged:
      return "diverged";
    case RunStatus::failed:
      return "failed";
  }
  return "failed";
}

ResultsHeader header_of(const Campaign& c, std::size_t shard, std::size_t shards) {
  ResultsHeader h;
  h.fingerprint = c.fingerprint;
  h.runs = c.runs();
  h.shard = shard;
  h.shards = shards;
  h.settle_s = c.settle_s;
  h.nees_interval_s = c.nees_interval_s;
  h.grid_keys = c.grid_keys;
  return h;
}

Record make_record(const Campaign& c, std::size_t run, const RunResult& r) {
  Record rec;
  rec.run = run;
  rec.seed = c.seed_of(run);
  rec.cells = c.points[c.point_of(run)].cells;
  rec.status = r.status;
  if (r.status == RunStatus::failed) return rec;
  rec.samples = r.samples;
  rec.rms_deg = r.rms_deg;
  rec.max_deg = r.max_deg;
  rec.offset_deg = r.offset_deg;
  rec.gyro_bias_error = r.gyro_bias_error;
  rec.gyro_scale_error_error = r.gyro_scale_error_error;
  rec.roll_nees_mean = r.roll_nees_mean;
  rec.nis_mean = r.nis_mean;
  rec.final_nees = r.final_nees;
  rec.nees_series = r.nees_series;
  return rec;
}

std::string format_header(const ResultsHeader& h) {
  char fp[32];
  std::snprintf(fp, sizeof fp, "%016" PRIx64, h.fingerprint);
  std::string out = std::string(kMagic) + " fingerprint=" + fp + " runs=" + std::to_string(h.runs);
  if (h.shards > 0) out += " shard=" + std::to_string(h.shard) + "/" + std::to_string(h.shards);
  out += " settle_s=";
  io::append_shortest(out, h.settle_s);
  out += " nees_interval_s=";
  io::append_shortest(out, h.nees_interval_s);
  out += "\nrun,seed";
  for (const auto& k : h.grid_keys) {
    out += ',';
    append_cell(out, k);
  }
  for (const char* c : kColumns) {
    out += ',';
    out += c;
  }
  return out + '\n';
}

std::string format_record(const Record& r) {
  std::string out = std::to_string(r.run) + "," + std::to_string(r.seed);
  for (const auto& c : r.cells) {
    out += ',';
    append_cell(out, c);
  }
  for (const double v : {r.rms_deg, r.max_deg, r.offset_deg, r.gyro_bias_error,
                         r.gyro_scale_error_error, r.roll_nees_mean, r.nis_mean}) {
    out += ',';
    append_number(out, v);
  }
  out += ',';
  out += to_string(r.status);
  out += ',';
  if (r.status != RunStatus::failed) out += std::to_string(r.samples);
  out += ',';
  append_number(out, r.final_nees);
  out += ',';
  char buf[64];
  for (std::size_t i = 0; i < r.nees_series.size(); ++i) {
    if (i) out += ' ';
    const double v = r.nees_series[i];
    if (!std::isfinite(v)) {
      out += "nan";
      continue;
    }
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
    out.append(buf, res.ptr);
  }
  return out + '\n';
}

std::optional<io::Error> read_results(const std::string& path, bool tolerate_torn_end,
                                      ResultsHeader& h, std::vector<Record>& records) {
  // Results and journals are files spinroll wrote: a link to a device (/dev/zero) or a
  // FIFO is none, and reading it would not end.
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
    io::Error e;
    e.file = path;
    e.message = "not a regular file: not a campaign's results";
    return e;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    io::Error e;
    e.file = path;
    e.kind = io::Error::Kind::io;
    e.message = std::string("cannot open: ") + std::strerror(errno);
    return e;
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    io::Error e;
    e.file = path;
    e.kind = io::Error::Kind::io;
    e.message = "read error";
    return e;
  }
  return parse_results(text.str(), path, tolerate_torn_end, h, records);
}

std::optional<io::Error> parse_results(std::string_view text, const std::string& name,
                                       bool tolerate_torn_end, ResultsHeader& h,
                                       std::vector<Record>& records) {
  io::Error e;
  e.file = name;
  h = ResultsHeader{};
  records.clear();
  std::size_t pos = 0, line_no = 0;
  std::vector<std::string> cells;
  const auto fail = [&](std::size_t column, std::string message) {
    e.line = line_no;
    e.column = column;
    if (column > 0 && column <= cells.size() && line_no > 2) {
      if (column <= 2)
        e.column_name = column == 1 ? "run" : "seed";
      else if (column - 2 <= h.grid_keys.size())
        e.column_name = h.grid_keys[column - 3];
      else
        e.column_name = kColumns[column - 3 - h.grid_keys.size()];
    }
    e.message = std::move(message);
    return e;
  };
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    const bool torn = nl == std::string::npos;
    if (torn) nl = text.size();
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (torn && tolerate_torn_end && line_no > 2) break;  // cut off mid-write
    if (line_no == 1) {
      if (line.substr(0, std::strlen(kMagic)) != kMagic)
        return fail(1, "not a spinroll campaign results file (its first line is not \"" +
                           std::string(kMagic) + " ...\")");
      std::istringstream words{std::string(line.substr(std::strlen(kMagic)))};
      std::string w;
      bool have_fp = false, have_runs = false;
      while (words >> w) {
        const auto eq = w.find('=');
        const std::string key = w.substr(0, eq),
                          value = eq == std::string::npos ? "" : w.substr(eq + 1);
        bool ok = true;
        if (key == "fingerprint") {
          const auto [p, ec] =
              std::from_chars(value.data(), value.data() + value.size(), h.fingerprint, 16);
          ok = ec == std::errc{} && p == value.data() + value.size() && !value.empty();
          have_fp = true;
        } else if (key == "runs") {
          ok = parse_unsigned(value, h.runs);
          have_runs = true;
        } else if (key == "shard") {
          const auto slash = value.find('/');
          ok = slash != std::string::npos &&
               parse_unsigned(std::string_view(value).substr(0, slash), h.shard) &&
               parse_unsigned(std::string_view(value).substr(slash + 1), h.shards) &&
               h.shard >= 1 && h.shard <= h.shards;
        } else if (key == "settle_s") {
          ok = parse_double(value, h.settle_s) && !value.empty();
        } else if (key == "nees_interval_s") {
          ok = parse_double(value, h.nees_interval_s) && !value.empty() && h.nees_interval_s > 0;
        }
        if (!ok) return fail(1, "the campaign line's '" + w + "' is not valid");
      }
      if (!have_fp || !have_runs)
        return fail(1, "the campaign line lacks its fingerprint or run count");
      continue;
    }
    if (!split_csv(line, cells)) return fail(0, "unbalanced quote");
    if (line_no == 2) {
      if (cells.size() < kFixedColumns || cells[0] != "run" || cells[1] != "seed")
        return fail(1, "not the campaign results header (run,seed,...)");
      const std::size_t keys = cells.size() - kFixedColumns;
      for (std::size_t i = 0; i < keys; ++i) h.grid_keys.push_back(cells[2 + i]);
      for (std::size_t i = 0; i < kFixedColumns - 2; ++i)
        if (cells[2 + keys + i] != kColumns[i])
          return fail(3 + keys + i, "expected the column '" + std::string(kColumns[i]) + "'");
      continue;
    }
    if (line.empty()) return fail(0, "empty line");
    const std::size_t keys = h.grid_keys.size();
    if (cells.size() != kFixedColumns + keys)
      return fail(0, std::to_string(cells.size()) + " cells, the header has " +
                         std::to_string(kFixedColumns + keys));
    Record r;
    if (!parse_unsigned(cells[0], r.run) || r.run >= h.runs)
      return fail(1, "the run index must be a whole number below " + std::to_string(h.runs));
    if (!parse_unsigned(cells[1], r.seed)) return fail(2, "the seed must be a whole number");
    r.cells.assign(cells.begin() + 2, cells.begin() + 2 + static_cast<std::ptrdiff_t>(keys));
    std::size_t col = 2 + keys;
    for (double* v : {&r.rms_deg, &r.max_deg, &r.offset_deg, &r.gyro_bias_error,
                      &r.gyro_scale_error_error, &r.roll_nees_mean, &r.nis_mean}) {
      if (!parse_double(cells[col], *v)) return fail(col + 1, "not a number");
      ++col;
    }
    const std::string& status = cells[col];
    if (status == "ok")
      r.status = RunStatus::ok;
    else if (status == "diverged")
      r.status = RunStatus::diverged;
    else if (status == "failed")
      r.status = RunStatus::failed;
    else
      return fail(col + 1, "the status must be ok, diverged or failed");
    ++col;
    if (r.status != RunStatus::failed && !parse_unsigned(cells[col], r.samples))
      return fail(col + 1, "the sample count must be a whole number");
    ++col;
    if (!parse_double(cells[col], r.final_nees)) return fail(col + 1, "not a number");
    ++col;
    std::istringstream series(cells[col]);
    std::string item;
    while (series >> item) {
      double v = kNaN;
      if (item != "nan" && !parse_double(item, v)) return fail(col + 1, "not a list of numbers");
      r.nees_series.push_back(v);
    }
    records.push_back(std::move(r));
  }
  if (line_no < 2) {
    e.line = line_no;
    e.message = "no campaign results header";
    return e;
  }
  return std::nullopt;
}

std::pair<double, double> chi2_mean_bounds(double dof, double n) {
  const double k = dof * n;
  const double a = 2.0 / (9.0 * k);
  const auto q = [a](double z) { return std::pow(1.0 - a + z * std::sqrt(a), 3); };
  return {dof * q(-1.959964), dof * q(1.959964)};
}

std::string point_label(const std::vector<std::string>& keys,
                        const std::vector<std::string>& cells) {
  if (keys.empty()) return "all runs";
  std::string s;
  for (std::size_t i = 0; i < keys.size() && i < cells.size(); ++i)
    s += (i ? ", " : "") + keys[i] + " = " + cells[i];
  return s;
}

std::vector<PointSummary> summarise(const ResultsHeader& header,
                                    const std::vector<Record>& records) {
  (void)header;
  std::vector<PointSummary> points;
  std::map<std::vector<std::string>, std::size_t> index;
  struct Acc {
    Mean nees, nis, final_nees, bias_sq, scale_sq;
    std::vector<Mean> over_time;
  };
  std::vector<Acc> acc;
  for (const Record& r : records) {
    auto [it, added] = index.emplace(r.cells, points.size());
    if (added) {
      PointSummary p;
      p.point = points.size();
      p.cells = r.cells;
      points.push_back(std::move(p));
      acc.emplace_back();
    }
    PointSummary& p = points[it->second];
    Acc& a = acc[it->second];
    ++p.runs;
    if (r.status == RunStatus::failed) {
      ++p.failed;
      continue;
    }
    (r.status == RunStatus::ok ? p.ok : p.diverged) += 1;
    if (std::isfinite(r.rms_deg)) p.rms_sorted.push_back(r.rms_deg);
    a.nees.add(r.roll_nees_mean);
    a.nis.add(r.nis_mean);
    a.final_nees.add(r.final_nees);
    a.bias_sq.add(r.gyro_bias_error * r.gyro_bias_error);
    a.scale_sq.add(r.gyro_scale_error_error * r.gyro_scale_error_error);
    if (a.over_time.size() < r.nees_series.size()) a.over_time.resize(r.nees_series.size());
    for (std::size_t k = 0; k < r.nees_series.size(); ++k) a.over_time[k].add(r.nees_series[k]);
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    PointSummary& p = points[i];
    const Acc& a = acc[i];
    std::sort(p.rms_sorted.begin(), p.rms_sorted.end());
    p.rms_p50 = percentile(p.rms_sorted, 0.50);
    p.rms_p95 = percentile(p.rms_sorted, 0.95);
    p.rms_max = p.rms_sorted.empty() ? kNaN : p.rms_sorted.back();
    const auto bounds = [](const Mean& m, double dof, double& mean, double& lo, double& hi) {
      mean = m.value();
      if (m.n == 0) return;
      std::tie(lo, hi) = chi2_mean_bounds(dof, static_cast<double>(m.n));
    };
    bounds(a.nees, 1.0, p.nees_mean, p.nees_lo, p.nees_hi);
    bounds(a.nis, 1.0, p.nis_mean, p.nis_lo, p.nis_hi);
    bounds(a.final_nees, 3.0, p.final_nees_mean, p.final_nees_lo, p.final_nees_hi);
    if (a.bias_sq.n) p.bias_error_rms = std::sqrt(a.bias_sq.value());
    if (a.scale_sq.n) p.scale_error_rms = std::sqrt(a.scale_sq.value());
    for (const Mean& m : a.over_time) {
      p.nees_over_time.push_back(m.value());
      p.nees_over_time_runs.push_back(m.n);
    }
  }
  return points;
}

std::string summary_json(const ResultsHeader& h, const std::vector<PointSummary>& points) {
  char fp[32];
  std::snprintf(fp, sizeof fp, "%016" PRIx64, h.fingerprint);
  std::string o =
      "{\n  \"fingerprint\": \"" + std::string(fp) + "\",\n  \"runs\": " + std::to_string(h.runs) +
      ",\n  \"settle_s\": " + json_number(h.settle_s) +
      ",\n  \"nees_interval_s\": " + json_number(h.nees_interval_s) + ",\n  \"grid_keys\": [";
  for (std::size_t i = 0; i < h.grid_keys.size(); ++i)
    o += (i ? ", " : "") + io::json_quoted(h.grid_keys[i]);
  o += "],\n  \"points\": [";
  const auto with_bounds = [](double mean, double lo, double hi) {
    const bool inside = std::isfinite(mean) && mean > lo && mean < hi;
    return "{\"mean\": " + json_number(mean) + ", \"lo\": " + json_number(lo) +
           ", \"hi\": " + json_number(hi) + ", \"inside\": " + (inside ? "true" : "false") + "}";
  };
  for (std::size_t i = 0; i < points.size(); ++i) {
    const PointSummary& p = points[i];
    o += i ? ",\n    {" : "\n    {";
    o += "\"point\": " + std::to_string(p.point) + ", \"grid\": {";
    for (std::size_t k = 0; k < h.grid_keys.size() && k < p.cells.size(); ++k)
      o += (k ? ", " : "") + io::json_quoted(h.grid_keys[k]) + ": " + json_cell(p.cells[k]);
    o += "},\n     \"runs\": " + std::to_string(p.runs) + ", \"ok\": " + std::to_string(p.ok) +
         ", \"diverged\": " + std::to_string(p.diverged) +
         ", \"failed\": " + std::to_string(p.failed);
    o += ",\n     \"rms_deg\": {\"p50\": " + json_number(p.rms_p50) +
         ", \"p95\": " + json_number(p.rms_p95) + ", \"max\": " + json_number(p.rms_max) + "}";
    o += ",\n     \"roll_nees_mean\": " + with_bounds(p.nees_mean, p.nees_lo, p.nees_hi);
    o += ",\n     \"nis_mean\": " + with_bounds(p.nis_mean, p.nis_lo, p.nis_hi);
    o += ",\n     \"final_nees_mean\": " +
         with_bounds(p.final_nees_mean, p.final_nees_lo, p.final_nees_hi);
    o += ",\n     \"gyro_bias_error_rms\": " + json_number(p.bias_error_rms) +
         ", \"gyro_scale_error_error_rms\": " + json_number(p.scale_error_rms);
    o += ",\n     \"nees_over_time\": {\"t_s\": [";
    for (std::size_t k = 0; k < p.nees_over_time.size(); ++k)
      o += (k ? ", " : "") + json_number(h.settle_s + static_cast<double>(k) * h.nees_interval_s);
    o += "], \"mean\": [";
    for (std::size_t k = 0; k < p.nees_over_time.size(); ++k)
      o += (k ? ", " : "") + json_number(p.nees_over_time[k]);
    o += "], \"runs\": [";
    for (std::size_t k = 0; k < p.nees_over_time_runs.size(); ++k)
      o += (k ? ", " : "") + std::to_string(p.nees_over_time_runs[k]);
    o += "]}}";
  }
  o += "\n  ]\n}\n";
  return o;
}

std::string summary_csv(const ResultsHeader& h, const std::vector<PointSummary>& points) {
  std::string o = "point";
  for (const auto& k : h.grid_keys) {
    o += ',';
    append_cell(o, k);
  }
  o += ",runs,ok,diverged,failed,rms_p50_deg,rms_p95_deg,rms_max_deg,roll_nees_mean,roll_nees_lo,"
       "roll_nees_hi,nis_mean,nis_lo,nis_hi,final_nees_mean,final_nees_lo,final_nees_hi,"
       "gyro_bias_error_rms,gyro_scale_error_error_rms\n";
  for (const PointSummary& p : points) {
    o += std::to_string(p.point);
    for (const auto& c : p.cells) {
      o += ',';
      append_cell(o, c);
    }
    for (const std::size_t n : {p.runs, p.ok, p.diverged, p.failed}) o += "," + std::to_string(n);
    for (const double v : {p.rms_p50, p.rms_p95, p.rms_max, p.nees_mean, p.nees_lo, p.nees_hi,
                           p.nis_mean, p.nis_lo, p.nis_hi, p.final_nees_mean, p.final_nees_lo,
                           p.final_nees_hi, p.bias_error_rms, p.scale_error_rms}) {
      o += ',';
      append_number(o, v);
    }
    o += '\n';
  }
  return o;
}

}  // namespace spinroll::campaign
