// The import driver: ImportReader turns each record of a source (csv_source, binary_source)
// into a log row (time stamps unwrapped and made seconds, columns scaled); import_log() and
// import_merged_log() write the sensor log.
#include "spinroll/io/import.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>

#include "io/import/binary_source.hpp"
#include "io/import/csv_source.hpp"
#include "io/import/record.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/log_writer.hpp"
#include "spinroll/io/number_format.hpp"

namespace spinroll::io {
namespace {

using detail::is_whole;
using detail::RawValue;

/// `comment` as the log's leading comment lines, each line prefixed with "# ".
void append_comment_lines(std::string& out, std::string_view comment) {
  for (std::size_t pos = 0; pos < comment.size();) {
    std::size_t nl = comment.find('\n', pos);
    if (nl == std::string_view::npos) nl = comment.size();
    out += "# ";
    out += comment.substr(pos, nl - pos);
    out += '\n';
    pos = nl + 1;
  }
}

std::string shortest(double v) {
  std::string s;
  append_shortest(s, v);
  return s;
}

/// The range a wrapping counter's raw values lie in: [0, m) or, for signed binary
/// fields, [-m/2, m/2).
struct CounterRange {
  double lo;
  double hi;  // exclusive
};
CounterRange counter_range(double modulus, bool is_signed) noexcept {
  return is_signed ? CounterRange{-modulus / 2, modulus / 2} : CounterRange{0.0, modulus};
}

/// One log row: the time stamp, then each of `channels` (empty when the row has none).
void append_row(std::string& out, const LogRow& row, double t,
                const std::vector<Channel>& channels) {
  char number[kMaxNumberChars];
  out.append(number, format_shortest(number, t));
  for (const Channel c : channels) {
    out += ',';
    if (!row.has(c)) continue;
    out.append(number, c == Channel::encoder ? format_fixed(number, row[c], 0)
                                             : format_shortest(number, row[c]));
  }
  out += '\n';
}

}  // namespace

struct ImportReader::Impl {
  const ImportMap* map{nullptr};
  std::string path;
  std::ifstream in;
  Error error;
  /// One raw value per slot: slot 0 is the time stamp, slot i > 0 the map's column i - 1.
  std::vector<RawValue> raw;
  std::optional<detail::CsvSource> csv;        // format csv
  std::optional<detail::BinarySource> binary;  // format binary

  // decoding
  std::size_t rows{0};
  double prev_tick{0.0};
  double ticks{0.0};  // unwrapped
  double zero{0.0};
  double first_tick{0.0};
  double last_t{0.0};
  bool encoder_seen{false};
  double encoder_prev{0.0};
  double encoder_count{0.0};  // unwrapped
  std::size_t time_wraps{0};
  std::size_t encoder_wraps{0};

  [[nodiscard]] const RawField& field(std::size_t slot) const {
    return detail::slot_field(*map, slot);
  }

  /// At the current record's value of `slot`.
  ReadStatus fail_slot(std::size_t slot, const std::string& message) {
    return csv ? csv->fail_slot(slot, message) : binary->fail_slot(slot, message);
  }

  // --- raw values to a row ---------------------------------------------------------------

  /// A raw value of a counter that wraps at `modulus`: a whole number in its range.
  std::optional<std::string> check_counter(std::size_t slot, double v, double modulus) const {
    const RawField& f = field(slot);
    const bool is_signed = map->format == ImportMap::Format::binary && is_signed_integer(f.type);
    const CounterRange range = counter_range(modulus, is_signed);
    if (!is_whole(v)) return "counter value " + shortest(v) + " is not a whole number";
    if (v < range.lo || v >= range.hi)
      return "counter value " + shortest(v) + " is outside the range [" + shortest(range.lo) +
             ", " + shortest(range.hi) + ") of a counter that wraps at " + shortest(modulus);
    return std::nullopt;
  }

  ReadStatus decode(LogRow& row) {
    const ImportTime& tm = map->time;
    const RawValue& tv = raw[0];
    if (!tv.present) return fail_slot(0, "missing time stamp");
    if (!std::isfinite(tv.v)) return fail_slot(0, "the time stamp is not a finite number");
    const double tick = tv.v;
    if (tm.wrap > 0.0)
      if (auto msg = check_counter(0, tick, tm.wrap)) return fail_slot(0, *msg);
    if (rows == 0) {
      ticks = tick;
      first_tick = tick;
      zero = tm.zero_ticks.value_or(tick);
    } else {
      double step = tick - prev_tick;
      const bool wrapped = tm.wrap > 0.0 && step < 0.0;
      if (wrapped) step += tm.wrap;
      if (step == 0.0)
        return fail_slot(
            0, "tick " + shortest(tick) + " repeats the previous one: time stamps must increase");
      if (step < 0.0)
        return fail_slot(
            0, "tick " + shortest(tick) + " is before the previous one (" + shortest(prev_tick) +
                   "): time goes backwards (if the counter wraps around, set wrap_bits "
                   "or wrap in [time])");
      if (tm.max_step_s && step / tm.tick_rate_hz > *tm.max_step_s)
        return fail_slot(0, "a step of " + shortest(step / tm.tick_rate_hz) + " s after tick " +
                                shortest(prev_tick) +
                                " is longer than time.max_step_s = " + shortest(*tm.max_step_s) +
                                (wrapped ? " s: a backwards step cannot be a single wrap-around"
                                         : " s: records are missing"));
      ticks += step;
      if (wrapped) ++time_wraps;
    }
    prev_tick = tick;
    const double t = (ticks - zero) / tm.tick_rate_hz;
    if (rows > 0 && !(t > last_t))
      return fail_slot(0, "time stamp " + shortest(t) + " s is not after the previous one (" +
                              shortest(last_t) + " s) in double precision");
    last_t = t;
    // What is written must be a log the other commands read: the log reader's limits.
    if (auto m = check_time(t, LogLimits{})) return fail_slot(0, *m);

    row.t_s = t;
    row.t_text_size = 0;
    row.mask = 0;
    for (std::size_t i = 0; i < map->columns.size(); ++i) {
      const ImportColumn& c = map->columns[i];
      const std::size_t slot = i + 1;
      const RawValue& v = raw[slot];
      if (!v.present) continue;
      if (std::isnan(v.v)) {
        if (c.missing_nan) continue;
        return fail_slot(slot, "NaN (set missing = \"nan\" in [" +
                                   std::string(channel_name(c.channel)) +
                                   "] if it means no sample)");
      }
      if (c.missing && v.v == *c.missing) continue;
      if (!std::isfinite(v.v)) return fail_slot(slot, "not a finite number");
      double x = v.v;
      if (c.channel == Channel::encoder && c.wrap > 0.0) {
        if (auto msg = check_counter(slot, x, c.wrap)) return fail_slot(slot, *msg);
        if (!encoder_seen) {
          encoder_count = x;
        } else {
          double step = x - encoder_prev;
          if (step >= c.wrap / 2) {
            step -= c.wrap;
            ++encoder_wraps;
          } else if (step < -c.wrap / 2) {
            step += c.wrap;
            ++encoder_wraps;
          }
          encoder_count += step;
        }
        encoder_seen = true;
        encoder_prev = x;
        x = encoder_count;
      }
      const double value = (x - c.offset) * c.scale + 0.0;  // + 0.0: no "-0" in the log
      if (!std::isfinite(value))
        return fail_slot(slot, "raw value " + shortest(v.v) + " overflows with offset and scale");
      if (c.channel == Channel::encoder && value != std::floor(value))
        return fail_slot(slot, "encoder count " + shortest(value) + " (raw " + shortest(v.v) +
                                   ") is not an integer after offset and scale");
      if (auto m = check_value(c.channel, value, LogLimits{}))
        return fail_slot(slot, *m + " (raw " + shortest(v.v) + ", after offset and scale)");
      row.set(c.channel, value);
    }
    ++rows;
    return ReadStatus::row;
  }
};

ImportReader::ImportReader() : impl_(std::make_unique<Impl>()) {}
ImportReader::~ImportReader() = default;

std::optional<Error> ImportReader::open(const std::string& raw_path, const ImportMap& map) {
  impl_ = std::make_unique<Impl>();  // the sources refer to its members: a fresh one
  Impl& m = *impl_;
  m.map = &map;
  m.path = raw_path == "-" ? std::string("<stdin>") : raw_path;
  if (auto msg = map.validate()) {
    m.error = Error{};
    m.error.file = map.path;
    m.error.message = *msg;
    return m.error;
  }
  m.raw.assign(1 + map.columns.size(), RawValue{});
  m.in.open(raw_path == "-" ? std::string("/dev/stdin") : raw_path, std::ios::binary);
  if (!m.in) {
    detail::fail_file(m.error, m.path, std::string("cannot open: ") + std::strerror(errno),
                      Error::Kind::io);
    return m.error;
  }
  if (map.format == ImportMap::Format::csv) {
    m.csv.emplace(m.in, m.path, map, m.error);
    return m.csv->open();
  }
  m.binary.emplace(m.in, m.path, map, m.error);
  return std::nullopt;
}

ReadStatus ImportReader::next(LogRow& row) {
  Impl& m = *impl_;
  if (!m.csv && !m.binary) return ReadStatus::error;  // open() failed (error() says why)
  const bool any_rows = m.rows > 0;
  const ReadStatus s = m.csv ? m.csv->next(any_rows, m.raw) : m.binary->next(any_rows, m.raw);
  if (s != ReadStatus::row) return s;
  return m.decode(row);
}

const Error& ImportReader::error() const noexcept {
  return impl_->error;
}
std::size_t ImportReader::rows_read() const noexcept {
  return impl_->rows;
}
double ImportReader::first_tick() const noexcept {
  return impl_->first_tick;
}

std::size_t ImportReader::time_wraps() const noexcept {
  return impl_->time_wraps;
}
std::size_t ImportReader::encoder_wraps() const noexcept {
  return impl_->encoder_wraps;
}

std::optional<Error> import_log(const ImportMap& map, const std::string& raw_path,
                                const std::string& output_path, std::string_view comment,
                                ImportSummary& summary) {
  summary = ImportSummary{};
  ImportReader reader;
  if (auto e = reader.open(raw_path, map)) return e;
  AtomicFile file;  // removed again unless committed
  if (auto e = file.open(output_path)) return e;
  std::string& out = file.buffer();
  append_comment_lines(out, comment);
  const std::vector<Channel> channels = map.channels();
  append_log_header(out, channels);
  LogRow row;
  double first_t = 0.0;
  for (;;) {
    const ReadStatus s = reader.next(row);
    if (s == ReadStatus::error) return reader.error();
    if (s == ReadStatus::end) break;
    if (reader.rows_read() == 1) first_t = row.t_s;
    summary.duration_s = row.t_s - first_t;
    append_row(out, row, row.t_s, channels);
    file.written();
  }
  if (auto e = file.commit()) return e;
  summary.rows = reader.rows_read();
  summary.time_wraps = reader.time_wraps();
  summary.encoder_wraps = reader.encoder_wraps();
  return std::nullopt;
}

// Several files, one map

std::optional<Error> import_merged_log(const MergedImportMap& maps,
                                       const std::vector<std::string>& raw_paths,
                                       const std::string& output_path, std::string_view comment,
                                       ImportSummary& summary) {
  summary = ImportSummary{};
  if (raw_paths.size() != maps.files.size()) {
    Error e;
    e.file = maps.path;
    e.message = "the map is for " + std::to_string(maps.files.size()) + " file(s), " +
                std::to_string(raw_paths.size()) + " given";
    return e;
  }
  const std::size_t n = raw_paths.size();
  // With start_at_zero, each file's zero tick is moved to the earliest first record's
  // instant, so that every t is a difference of ticks over the file's own tick rate.
  std::vector<ImportMap> files = maps.files;
  std::vector<std::unique_ptr<ImportReader>> readers;
  std::vector<LogRow> head(n);
  std::vector<bool> live(n, false);
  const auto advance = [&](std::size_t i) -> std::optional<Error> {
    const ReadStatus s = readers[i]->next(head[i]);
    if (s == ReadStatus::error) return readers[i]->error();
    live[i] = s == ReadStatus::row;
    return std::nullopt;
  };
  const auto open_all = [&]() -> std::optional<Error> {
    readers.clear();
    for (std::size_t i = 0; i < n; ++i) {
      readers.push_back(std::make_unique<ImportReader>());
      if (auto e = readers[i]->open(raw_paths[i], files[i])) return e;
      if (auto e = advance(i)) return e;
    }
    return std::nullopt;
  };
  if (auto e = open_all()) return e;
  if (maps.start_at_zero) {
    std::optional<std::size_t> earliest;
    for (std::size_t i = 0; i < n; ++i)
      if (live[i] && (!earliest || head[i].t_s < head[*earliest].t_s)) earliest = i;
    if (earliest) {
      const ImportTime& k = files[*earliest].time;
      const double first = readers[*earliest]->first_tick();
      const double since_zero = first - k.zero_ticks.value_or(0.0);  // ticks of file k
      for (std::size_t i = 0; i < n; ++i) {
        ImportTime& ti = files[i].time;
        ti.zero_ticks = i == *earliest ? first
                                       : ti.zero_ticks.value_or(0.0) +
                                             since_zero * ti.tick_rate_hz / k.tick_rate_hz;
      }
      if (auto e = open_all()) return e;
    }
  }
  AtomicFile file;  // removed again unless committed
  if (auto e = file.open(output_path)) return e;
  std::string& out = file.buffer();
  append_comment_lines(out, comment);
  const std::vector<Channel> channels = maps.channels();
  append_log_header(out, channels);
  bool first = true;
  double first_t = 0.0;
  for (;;) {
    // The earliest head; every file whose head has that time stamp joins its row.
    std::optional<std::size_t> next;
    for (std::size_t i = 0; i < n; ++i)
      if (live[i] && (!next || head[i].t_s < head[*next].t_s)) next = i;
    if (!next) break;
    const double t_raw = head[*next].t_s;
    LogRow row;
    row.mask = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!live[i] || head[i].t_s != t_raw) continue;
      for (const Channel c : channels)
        if (head[i].has(c)) row.set(c, head[i][c]);
      if (auto e = advance(i)) return e;
    }
    const double t = t_raw;
    if (first) first_t = t;
    first = false;
    summary.duration_s = t - first_t;
    ++summary.rows;
    append_row(out, row, t, channels);
    file.written();
  }
  if (auto e = file.commit()) return e;
  for (const auto& r : readers) {
    summary.time_wraps += r->time_wraps();
    summary.encoder_wraps += r->encoder_wraps();
  }
  return std::nullopt;
}

}  // namespace spinroll::io
