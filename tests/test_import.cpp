// `spinroll import` (docs/import.md): a logger's own CSV or binary records into the sensor
// log of docs/formats.md section 2. Round trips from a simulated log through raw records with
// ticks, scales, offsets, sign flips and axis swaps applied inversely; counter wrap-around
// of the time stamp and of the encoder; errors with their positions; the command line
// (exit status 3, no output file left behind); the committed samples, which the generator
// here writes (SPINROLL_WRITE_SAMPLES=1) and checks byte for byte.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "cli_helpers.hpp"
#include "estimation_helpers.hpp"
#include "spinroll/io/import.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::test {
namespace {

using io::Channel;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// ---------------------------------------------------------------------------------------
// Helpers

std::string shortest(double v) {
  std::string s;
  io::append_shortest(s, v);
  return s;
}

/// `v` with `decimals` decimals (printf %.*f).
std::string fmt(double v, int decimals) {
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return std::string(buf, static_cast<std::size_t>(n));
}

std::string integer(long long v) {
  return std::to_string(v);
}

/// Writes `bits`' low `n` bytes at `at`, in the given byte order.
void put(std::string& rec, std::size_t at, std::uint64_t bits, std::size_t n, bool big) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t shift = 8 * (big ? n - 1 - i : i);
    rec[at + i] = static_cast<char>((bits >> shift) & 0xffu);
  }
}
void put_int(std::string& rec, std::size_t at, long long v, std::size_t n, bool big = false) {
  put(rec, at, static_cast<std::uint64_t>(v), n, big);
}
void put_f32(std::string& rec, std::size_t at, float v, bool big) {
  put(rec, at, std::bit_cast<std::uint32_t>(v), 4, big);
}
void put_f64(std::string& rec, std::size_t at, double v, bool big) {
  put(rec, at, std::bit_cast<std::uint64_t>(v), 8, big);
}

io::ImportMap load_map(const std::string& path) {
  io::ImportMap map;
  const auto e = io::load_import_map(path, map);
  EXPECT_FALSE(e) << (e ? e->to_string() : "");
  return map;
}

struct Imported {
  std::vector<io::LogRow> rows;
  std::optional<io::Error> error;
  std::size_t time_wraps{0};
  std::size_t encoder_wraps{0};
};

/// Every row the reader gives, or its error.
Imported read_all(const io::ImportMap& map, const std::string& raw) {
  Imported out;
  io::ImportReader reader;
  if (auto e = reader.open(raw, map)) {
    out.error = e;
    return out;
  }
  io::LogRow row;
  for (;;) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) {
      out.error = reader.error();
      break;
    }
    if (s == io::ReadStatus::end) break;
    out.rows.push_back(row);
  }
  out.time_wraps = reader.time_wraps();
  out.encoder_wraps = reader.encoder_wraps();
  return out;
}

/// A map and a raw file written into `dir`, imported; the error when there is one.
Imported import_text(const TempDir& dir, const std::string& map_text, const std::string& raw,
                     const std::string& raw_name = "raw.csv") {
  write_file(dir.file("map.toml"), map_text);
  write_file(dir.file(raw_name), raw);
  io::ImportMap map;
  if (auto e = io::load_import_map(dir.file("map.toml"), map)) {
    Imported out;
    out.error = e;
    return out;
  }
  return read_all(map, dir.file(raw_name));
}

/// A sensor log as the contract reader sees it.
std::vector<io::LogRow> read_log(const std::string& path) {
  io::SensorLogReader reader;
  std::vector<io::LogRow> rows;
  if (auto e = reader.open(path)) {
    ADD_FAILURE() << e->to_string();
    return rows;
  }
  io::LogRow row;
  for (;;) {
    const io::ReadStatus s = reader.next(row);
    if (s == io::ReadStatus::error) ADD_FAILURE() << reader.error().to_string();
    if (s != io::ReadStatus::row) break;
    rows.push_back(row);
  }
  EXPECT_TRUE(reader.unknown_columns().empty());
  return rows;
}

/// One second of the bench scenario, spinning from the start (encoder edges, multi-rate
/// sensors, jittered time stamps): the log the raw records are made from.
std::vector<io::LogRow> bench_rows() {
  sim::Scenario s = load_scenario("bench-7000-10000dps.toml");
  s.duration_s = 1.0;
  s.body.initial_rate_rad_s = 150.0;
  // The simulator writes an encoder edge that falls on a sample row's time as a row of
  // its own one rounding step later: a tick counter cannot tell them apart, so such a row
  // goes into the one before it (the raw logger would have written them as one record).
  std::vector<io::LogRow> rows;
  for (const io::LogRow& r : simulate(s, 3)) {
    if (!rows.empty() && r.t_s - rows.back().t_s < 1e-9) {
      for (std::size_t c = 0; c < io::kChannelCount; ++c)
        if (r.has(static_cast<Channel>(c)) && !rows.back().has(static_cast<Channel>(c)))
          rows.back().set(static_cast<Channel>(c), r.value[c]);
      continue;
    }
    rows.push_back(r);
  }
  return rows;
}

/// Compares an imported log with the simulated one: time stamps relative to the first
/// within `dt_s`, every mapped channel present in the same rows, within `tol(channel, v)`.
template <typename Tol>
void expect_same_log(const std::vector<io::LogRow>& imported,
                     const std::vector<io::LogRow>& original, const std::vector<Channel>& channels,
                     double dt_s, const Tol& tol) {
  ASSERT_EQ(imported.size(), original.size());
  const double t0 = original.front().t_s;
  double first_encoder = 0.0, first_encoder_import = 0.0;
  bool encoder_seen = false;
  std::size_t encoder_rows = 0;
  for (std::size_t i = 0; i < original.size(); ++i) {
    const io::LogRow& a = imported[i];
    const io::LogRow& b = original[i];
    ASSERT_NEAR(a.t_s, b.t_s - t0, dt_s) << "row " << i;
    for (const Channel c : channels) {
      ASSERT_EQ(a.has(c), b.has(c)) << "row " << i << " " << io::channel_name(c);
      if (!b.has(c)) continue;
      if (c == Channel::encoder) {
        // The encoder's zero is arbitrary (docs/formats.md section 2.3): counts from the first.
        if (!encoder_seen) {
          first_encoder = b[c];
          first_encoder_import = a[c];
          encoder_seen = true;
        }
        ASSERT_EQ(a[c] - first_encoder_import, b[c] - first_encoder) << "row " << i;
        ++encoder_rows;
        continue;
      }
      ASSERT_NEAR(a[c], b[c], tol(c, b[c])) << "row " << i << " " << io::channel_name(c);
    }
  }
  EXPECT_GT(encoder_rows, 100u);  // the encoder counter wrapped many times
}

// ---------------------------------------------------------------------------------------
// Round trips

constexpr std::uint64_t kTwo32 = std::uint64_t{1} << 32;

TEST(ImportRoundTrip, CsvWithTicksScalesOffsetsSignFlipsAndSwaps) {
  const std::vector<io::LogRow> log = bench_rows();
  ASSERT_GT(log.size(), 10000u);
  // A logger's view of the log: ';'-separated, a preamble, '//' comments, a column the
  // map does not use, a 32-bit nanosecond counter that wraps after 0.25 s, the gyro in
  // 0.01 deg/s counts, the magnetometer in gauss with its axes swapped (logger x is
  // -mag_z, logger y is mag_y) and an offset, 12-bit accelerometers around 2048 with x
  // and y swapped, and a 4-bit encoder counting down.
  std::string raw = "BenchLogger 3.0\n// exported for the round-trip test\n";
  raw += "idx;tick_ns;gz;mx;my;ax;ay;l1;l2;enc;roll;rate\n";
  const std::uint64_t start = kTwo32 - 250000000;
  const double t0 = log.front().t_s;
  std::uint64_t prev_tick = 0;
  for (std::size_t i = 0; i < log.size(); ++i) {
    const io::LogRow& r = log[i];
    const auto ns = static_cast<std::uint64_t>(std::llround((r.t_s - t0) * 1e9));
    ASSERT_TRUE(i == 0 || ns > prev_tick) << "two rows within a nanosecond";
    prev_tick = ns;
    const auto cell = [&r](Channel c, const std::string& text) { return r.has(c) ? text : ""; };
    raw += integer(static_cast<long long>(i)) + ";" +
           integer(static_cast<long long>((start + ns) % kTwo32));
    raw += ";" + cell(Channel::gyro_x, integer(std::llround(r[Channel::gyro_x] / kDeg / 0.01)));
    raw += ";" + cell(Channel::mag_z, fmt(-0.01 * r[Channel::mag_z] + 0.3, 7));
    raw += ";" + cell(Channel::mag_y, fmt(0.01 * r[Channel::mag_y], 7));
    raw += ";" + cell(Channel::acc_z, integer(2048 + std::llround(r[Channel::acc_z] / 0.05)));
    raw += ";" + cell(Channel::acc_y, integer(2048 + std::llround(r[Channel::acc_y] / 0.05)));
    raw += ";" + cell(Channel::light_1, fmt(r[Channel::light_1], 6));
    raw += ";" + cell(Channel::light_2, fmt(r[Channel::light_2], 6));
    const auto enc = static_cast<long long>(r[Channel::encoder]);
    raw += ";" + cell(Channel::encoder, integer(((-enc % 16) + 16) % 16));
    raw += ";" + cell(Channel::roll_true, shortest(r[Channel::roll_true]));
    raw += ";" + cell(Channel::rate_true, shortest(r[Channel::rate_true])) + "\n";
    if (i == log.size() / 2) raw += "  // half way\n";
  }
  const std::string map_text = R"(# logger -> contract
[input]
format = "csv"
delimiter = ";"
comment = "//"
skip_lines = 1
[time]
field = "tick_ns"
tick_rate_hz = 1e9
wrap_bits = 32
[gyro_x]
field = "gz"
scale = 1.7453292519943295e-4  # 0.01 deg/s per count
[acc_y]
field = "ay"
offset = 2048
scale = 0.05
[acc_z]
field = "ax"
offset = 2048
scale = 0.05
[mag_y]
field = "my"
scale = 100.0                  # gauss -> uT
[mag_z]
field = "mx"
offset = 0.3
scale = -100.0
[light_1]
field = "l1"
[light_2]
column = 9
[encoder]
field = "enc"
wrap = 16
scale = -1
[roll_true]
field = "roll"
[rate_true]
field = "rate"
)";
  TempDir dir;
  write_file(dir.file("map.toml"), map_text);
  write_file(dir.file("raw.csv"), raw);
  const io::ImportMap map = load_map(dir.file("map.toml"));
  io::ImportSummary summary;
  const auto e =
      io::import_log(map, dir.file("raw.csv"), dir.file("log.csv"), "round trip", summary);
  ASSERT_FALSE(e) << e->to_string();
  EXPECT_EQ(summary.rows, log.size());
  EXPECT_EQ(summary.time_wraps, 1u);
  EXPECT_GT(summary.encoder_wraps, 10u);
  const std::string text = read_file(dir.file("log.csv"));
  EXPECT_EQ(
      text.rfind(
          "# round "
          "trip\nt,gyro_x,acc_y,acc_z,mag_y,mag_z,light_1,light_2,encoder,roll_true,rate_true\n",
          0),
      0u);

  const std::vector<io::LogRow> imported = read_log(dir.file("log.csv"));
  const std::vector<Channel> channels = {
      Channel::gyro_x,  Channel::acc_y,   Channel::acc_z,   Channel::mag_y,     Channel::mag_z,
      Channel::light_1, Channel::light_2, Channel::encoder, Channel::roll_true, Channel::rate_true};
  expect_same_log(imported, log, channels, 1e-9 + 1e-12, [](Channel c, double v) {
    switch (c) {
      case Channel::gyro_x:
        return 0.005 * kDeg * (1 + 1e-9);
      case Channel::acc_y:
      case Channel::acc_z:
        return 0.025 * (1 + 1e-9);
      case Channel::mag_y:
      case Channel::mag_z:
        return 0.5e-7 * 100 * (1 + 1e-6) + 1e-12 * std::fabs(v);
      case Channel::light_1:
      case Channel::light_2:
        return 0.5e-6 * (1 + 1e-9);
      default:
        return 0.0;  // truth columns: shortest round-trip text, exact
    }
  });
}

TEST(ImportRoundTrip, BigEndianBinaryRecordsWithEveryKindOfField) {
  const std::vector<io::LogRow> log = bench_rows();
  // 40-byte big-endian records after an 8-byte file header: a u32 nanosecond counter
  // that wraps, the gyro as i16 in 0.5 deg/s counts, the magnetometer as f32 with logger
  // x = -mag_z and y = mag_y (NaN when there is no sample), i32 accelerometers in mm/s^2,
  // u16 light in 1e-4 and a 12-bit encoder in a u16 (65535: no sample), the true roll as
  // f64 (NaN in the rows without truth), then a flags byte and padding the map ignores.
  constexpr std::size_t kRecord = 40;
  constexpr bool kBig = true;
  std::string raw = std::string("RAWLOG\0\0", 8);
  const std::uint64_t start = kTwo32 - 250000000;
  const double t0 = log.front().t_s;
  for (const io::LogRow& r : log) {
    std::string rec(kRecord, '\0');
    const auto ns = static_cast<std::uint64_t>(std::llround((r.t_s - t0) * 1e9));
    put(rec, 0, (start + ns) % kTwo32, 4, kBig);
    put_int(rec, 4, r.has(Channel::gyro_x) ? std::llround(r[Channel::gyro_x] / kDeg / 0.5) : -32768,
            2, kBig);
    const float nan = std::nanf("");
    put_f32(rec, 6, r.has(Channel::mag_z) ? static_cast<float>(-r[Channel::mag_z]) : nan, kBig);
    put_f32(rec, 10, r.has(Channel::mag_y) ? static_cast<float>(r[Channel::mag_y]) : nan, kBig);
    const long long none32 = -2147483648LL;
    put_int(rec, 14, r.has(Channel::acc_y) ? std::llround(r[Channel::acc_y] * 1000) : none32, 4,
            kBig);
    put_int(rec, 18, r.has(Channel::acc_z) ? std::llround(r[Channel::acc_z] * 1000) : none32, 4,
            kBig);
    put_int(rec, 22, r.has(Channel::light_1) ? std::llround(r[Channel::light_1] * 1e4) : 65535, 2,
            kBig);
    put_int(rec, 24, r.has(Channel::light_2) ? std::llround(r[Channel::light_2] * 1e4) : 65535, 2,
            kBig);
    const auto enc = static_cast<long long>(r[Channel::encoder]);
    put_int(rec, 26, r.has(Channel::encoder) ? ((enc % 4096) + 4096) % 4096 : 65535, 2, kBig);
    put_f64(rec, 28, r.has(Channel::roll_true) ? r[Channel::roll_true] : std::nan(""), kBig);
    rec[36] = '\x5a';
    raw += rec;
  }
  const std::string map_text = R"([input]
format = "binary"
record_size = 40
endian = "big"
header_bytes = 8
[time]
byte_offset = 0
type = "u32"
tick_rate_hz = 1e9
wrap_bits = 32
[gyro_x]
byte_offset = 4
type = "i16"
scale = 0.008726646259971648  # 0.5 deg/s
missing = -32768
[acc_y]
byte_offset = 14
type = "i32"
scale = 0.001
missing = -2147483648
[acc_z]
byte_offset = 18
type = "i32"
scale = 0.001
missing = -2147483648
[mag_y]
byte_offset = 10
type = "f32"
missing = "nan"
[mag_z]
byte_offset = 6
type = "f32"
scale = -1
missing = "nan"
[light_1]
byte_offset = 22
type = "u16"
scale = 1e-4
missing = 65535
[light_2]
byte_offset = 24
type = "u16"
scale = 1e-4
missing = 65535
[encoder]
byte_offset = 26
type = "u16"
wrap = 4096
missing = 65535
[roll_true]
byte_offset = 28
type = "f64"
missing = "nan"
)";
  TempDir dir;
  const Imported got = import_text(dir, map_text, raw, "raw.bin");
  ASSERT_FALSE(got.error) << got.error->to_string();
  EXPECT_EQ(got.time_wraps, 1u);
  const std::vector<Channel> channels = {Channel::gyro_x,  Channel::acc_y,   Channel::acc_z,
                                         Channel::mag_y,   Channel::mag_z,   Channel::light_1,
                                         Channel::light_2, Channel::encoder, Channel::roll_true};
  expect_same_log(got.rows, log, channels, 1e-9 + 1e-12, [](Channel c, double v) {
    switch (c) {
      case Channel::gyro_x:
        return 0.25 * kDeg * (1 + 1e-9);
      case Channel::acc_y:
      case Channel::acc_z:
        return 0.5e-3 * (1 + 1e-9);
      case Channel::mag_y:
      case Channel::mag_z:
        return std::fabs(v) * 6e-8;  // f32
      case Channel::light_1:
      case Channel::light_2:
        return 0.5e-4 * (1 + 1e-9);
      default:
        return 0.0;
    }
  });
}

TEST(ImportRoundTrip, LittleEndianTypesReadBack) {
  // One record holding each type at its extremes, little-endian (the default).
  std::string rec(48, '\0');
  put_int(rec, 0, 7, 4);                           // u32 tick
  put_int(rec, 4, 255, 1);                         // u8
  put_int(rec, 5, -128, 1);                        // i8
  put_int(rec, 6, 65535, 2);                       // u16
  put_int(rec, 8, -32768, 2);                      // i16
  put_int(rec, 10, 4294967295LL, 4);               // u32
  put_int(rec, 14, -2147483648LL, 4);              // i32
  put(rec, 18, std::uint64_t{1} << 60, 8, false);  // u64
  put_int(rec, 26, -(1LL << 40), 8);               // i64
  put_f32(rec, 34, -1.5f, false);                  // f32
  put_f64(rec, 38, 0.1, false);                    // f64
  const std::string map_text = R"([input]
format = "binary"
record_size = 48
[time]
byte_offset = 0
type = "u32"
tick_rate_hz = 1
[gyro_x]
byte_offset = 4
type = "u8"
[acc_y]
byte_offset = 5
type = "i8"
[acc_z]
byte_offset = 6
type = "u16"
[mag_x]
byte_offset = 8
type = "i16"
[mag_y]
byte_offset = 10
type = "u32"
[mag_z]
byte_offset = 14
type = "i32"
[light_1]
byte_offset = 18
type = "u64"
[light_2]
byte_offset = 26
type = "i64"
[roll_true]
byte_offset = 34
type = "f32"
[rate_true]
byte_offset = 38
type = "f64"
)";
  TempDir dir;
  const Imported got = import_text(dir, map_text, rec, "raw.bin");
  ASSERT_FALSE(got.error) << got.error->to_string();
  ASSERT_EQ(got.rows.size(), 1u);
  const io::LogRow& r = got.rows[0];
  EXPECT_EQ(r.t_s, 0.0);
  EXPECT_EQ(r[Channel::gyro_x], 255.0);
  EXPECT_EQ(r[Channel::acc_y], -128.0);
  EXPECT_EQ(r[Channel::acc_z], 65535.0);
  EXPECT_EQ(r[Channel::mag_x], -32768.0);
  EXPECT_EQ(r[Channel::mag_y], 4294967295.0);
  EXPECT_EQ(r[Channel::mag_z], -2147483648.0);
  EXPECT_EQ(r[Channel::light_1], std::ldexp(1.0, 60));
  EXPECT_EQ(r[Channel::light_2], -std::ldexp(1.0, 40));
  EXPECT_EQ(r[Channel::roll_true], -1.5);
  EXPECT_EQ(r[Channel::rate_true], 0.1);
}

// ---------------------------------------------------------------------------------------
// Time-stamp counters

TEST(ImportTime, SixteenBitCounterWrapsSeveralTimes) {
  // No header, tab-separated, columns by position; 7000 ticks of a 1 kHz 16-bit counter
  // per record from 65000: the counter wraps five times in 40 records.
  std::string raw = "# tick\tgyro\n";
  for (int k = 0; k < 40; ++k)
    raw += integer((65000 + 7000LL * k) % 65536) + "\t" + integer(k) + "\n";
  const std::string map_text = R"([input]
format = "csv"
delimiter = "\t"
header = false
comment = "#"
[time]
column = 1
tick_rate_hz = 1000
wrap_bits = 16
[gyro_x]
column = 2
)";
  TempDir dir;
  const Imported got = import_text(dir, map_text, raw);
  ASSERT_FALSE(got.error) << got.error->to_string();
  ASSERT_EQ(got.rows.size(), 40u);
  EXPECT_EQ(got.time_wraps, 5u);
  for (std::size_t k = 0; k < got.rows.size(); ++k) {
    EXPECT_EQ(got.rows[k].t_s, 7.0 * static_cast<double>(k)) << k;  // exact: whole ticks
    EXPECT_EQ(got.rows[k][Channel::gyro_x], static_cast<double>(k));
  }

  // A configured zero: t = (unwrapped - zero_ticks) / tick_rate_hz, the unwrapped count
  // starting at the first raw tick.
  std::string zeroed = map_text;
  zeroed.replace(zeroed.find("wrap_bits = 16"), 14, "wrap = 65536\nzero_ticks = 64000");
  const Imported z = import_text(dir, zeroed, raw);
  ASSERT_FALSE(z.error) << z.error->to_string();
  EXPECT_EQ(z.rows.front().t_s, 1.0);
  EXPECT_EQ(z.rows.back().t_s, 1.0 + 7.0 * 39);
}

TEST(ImportTime, SignedBinaryCounterWraps) {
  // An i16 counter runs from 32760 over to -32768 and on.
  std::string raw;
  for (int k = 0; k < 6; ++k) {
    std::string rec(4, '\0');
    long long tick = 32760 + 5LL * k;
    if (tick > 32767) tick -= 65536;
    put_int(rec, 0, tick, 2);
    put_int(rec, 2, k, 2);
    raw += rec;
  }
  const std::string map_text = R"([input]
format = "binary"
record_size = 4
[time]
byte_offset = 0
type = "i16"
tick_rate_hz = 10
wrap_bits = 16
[gyro_x]
byte_offset = 2
type = "u16"
)";
  TempDir dir;
  const Imported got = import_text(dir, map_text, raw, "raw.bin");
  ASSERT_FALSE(got.error) << got.error->to_string();
  ASSERT_EQ(got.rows.size(), 6u);
  EXPECT_EQ(got.time_wraps, 1u);
  for (std::size_t k = 0; k < 6; ++k) EXPECT_EQ(got.rows[k].t_s, 0.5 * static_cast<double>(k));
}

TEST(ImportTime, BackwardsStepsAreErrorsWithTheirPosition) {
  TempDir dir;
  const std::string head =
      "[input]\nformat = \"csv\"\n[gyro_x]\nfield = \"g\"\n[time]\nfield = \"tick\"\ntick_rate_hz "
      "= 1000\n";
  // Without a wrap, a tick below the previous one is time going backwards.
  Imported got = import_text(dir, head, "tick,g\n100,1\n200,2\n150,3\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->kind, io::Error::Kind::data);
  EXPECT_EQ(got.error->line, 4u);
  EXPECT_EQ(got.error->column, 1u);
  EXPECT_EQ(got.error->column_name, "tick");
  EXPECT_NE(got.error->message.find("before the previous one"), std::string::npos)
      << got.error->message;

  // A repeated tick is not an increase, with or without a wrap.
  got = import_text(dir, head + "wrap_bits = 16\n", "tick,g\n100,1\n100,2\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 3u);
  EXPECT_NE(got.error->message.find("repeats"), std::string::npos) << got.error->message;

  // With a 16-bit wrap, a step back of 5 ticks reads as a wrap of 65.531 s: max_step_s
  // tells that it cannot be one.
  got = import_text(dir, head + "wrap_bits = 16\nmax_step_s = 1.0\n",
                    "tick,g\n100,1\n200,2\n195,3\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 4u);
  EXPECT_EQ(got.error->column, 1u);
  EXPECT_NE(got.error->message.find("cannot be a single wrap-around"), std::string::npos)
      << got.error->message;
  // Without max_step_s it is a wrap (the counter alone cannot tell).
  got = import_text(dir, head + "wrap_bits = 16\n", "tick,g\n100,1\n200,2\n195,3\n");
  ASSERT_FALSE(got.error) << got.error->to_string();
  EXPECT_DOUBLE_EQ(got.rows.back().t_s, 65.631);

  // A tick outside the counter's range is no wrap either.
  got = import_text(dir, head + "wrap_bits = 16\n", "tick,g\n100,1\n70000,2\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 3u);
  EXPECT_NE(got.error->message.find("outside the range [0, 65536)"), std::string::npos)
      << got.error->message;

  // A missing time stamp.
  got = import_text(dir, head, "tick,g\n100,1\n,2\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 3u);
  EXPECT_NE(got.error->message.find("missing time stamp"), std::string::npos);
}

// ---------------------------------------------------------------------------------------
// Encoder counters

TEST(ImportEncoder, EightBitCounterUnwrapsBothWays) {
  const std::string map_text = R"([input]
format = "csv"
[time]
field = "t_ms"
tick_rate_hz = 1000
[encoder]
field = "enc"
wrap_bits = 8
offset = 250
)";
  // Up over 255 -> 0, an empty cell (no sample), down over 0 -> 255.
  const std::string raw = "t_ms,enc\n0,250\n1,253\n2,255\n3,1\n4,\n5,4\n6,2\n7,0\n8,254\n9,251\n";
  TempDir dir;
  Imported got = import_text(dir, map_text, raw);
  ASSERT_FALSE(got.error) << got.error->to_string();
  ASSERT_EQ(got.rows.size(), 10u);
  EXPECT_EQ(got.encoder_wraps, 2u);
  const std::vector<double> expected = {0, 3, 5, 7, -1, 10, 8, 6, 4, 1};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (expected[i] < 0) {
      EXPECT_FALSE(got.rows[i].has(Channel::encoder));
      continue;
    }
    ASSERT_TRUE(got.rows[i].has(Channel::encoder)) << i;
    EXPECT_EQ(got.rows[i][Channel::encoder], expected[i]) << i;
  }

  // A counter wired backwards: scale = -1 makes it count up with positive roll.
  std::string flipped = map_text + "scale = -1\n";
  got = import_text(dir, flipped, raw);
  ASSERT_FALSE(got.error) << got.error->to_string();
  EXPECT_EQ(got.rows[5][Channel::encoder], -10.0);

  // A scale that leaves a fraction is an error at the cell (the count must be an integer).
  got = import_text(dir, map_text + "scale = 0.5\n", raw);
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 3u);
  EXPECT_EQ(got.error->column, 2u);
  EXPECT_NE(got.error->message.find("not an integer"), std::string::npos) << got.error->message;
}

// ---------------------------------------------------------------------------------------
// Errors with positions

const char* const kCsvMap = R"([input]
format = "csv"
comment = "#"
[time]
field = "tick"
tick_rate_hz = 1e6
[gyro_x]
field = "gz"
scale = 0.0174532925199432958
)";

TEST(ImportErrors, BadCsvCellNamesLineAndColumn) {
  TempDir dir;
  const Imported got = import_text(dir, kCsvMap, "# logger\ntick,gx,gz\n1,0,5\n2,0,6\n3,0,12x\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->kind, io::Error::Kind::data);
  EXPECT_EQ(got.error->file, dir.file("raw.csv"));
  EXPECT_EQ(got.error->line, 5u);
  EXPECT_EQ(got.error->column, 3u);
  EXPECT_EQ(got.error->column_name, "gz");
  EXPECT_NE(got.error->message.find("gyro_x: not a decimal number: '12x'"), std::string::npos)
      << got.error->message;
  EXPECT_NE(got.error->to_string().find("raw.csv:5:3 (column gz)"), std::string::npos);
}

TEST(ImportErrors, CsvRowShapeAndHeaderErrors) {
  TempDir dir;
  Imported got = import_text(dir, kCsvMap, "tick,gx,gz\n1,0,5\n2,0\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 3u);
  EXPECT_NE(got.error->message.find("truncated row: 2 cells, the header has 3"), std::string::npos);

  got = import_text(dir, kCsvMap, "tick,gx,gz\n1,0,5,7\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 2u);
  EXPECT_EQ(got.error->column, 4u);
  EXPECT_NE(got.error->message.find("too many cells"), std::string::npos);

  got = import_text(dir, kCsvMap, "tick,gx,gyro\n1,0,5\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->line, 1u);
  EXPECT_NE(got.error->message.find("no column 'gz'"), std::string::npos) << got.error->message;
  EXPECT_NE(got.error->message.find("map.toml:7"), std::string::npos) << got.error->message;

  got = import_text(dir, kCsvMap, "# only a comment\ntick,gx,gz\n");
  ASSERT_TRUE(got.error);
  EXPECT_NE(got.error->message.find("no data rows"), std::string::npos);

  // NaN text is invalid unless the map says it means "no sample".
  got = import_text(dir, kCsvMap, "tick,gx,gz\n1,0,nan\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->column, 3u);
  got = import_text(dir, std::string(kCsvMap) + "missing = \"nan\"\n",
                    "tick,gx,gz\n1,0,NaN\n2,0,4\n");
  ASSERT_FALSE(got.error) << got.error->to_string();
  EXPECT_FALSE(got.rows[0].has(Channel::gyro_x));
  EXPECT_TRUE(got.rows[1].has(Channel::gyro_x));
}

const char* const kBinaryMap = R"([input]
format = "binary"
record_size = 12
header_bytes = 4
[time]
byte_offset = 0
type = "u32"
tick_rate_hz = 1000
[gyro_x]
byte_offset = 4
type = "f64"
)";

std::string binary_records(std::size_t n) {
  std::string raw = "HDR1";
  for (std::size_t k = 0; k < n; ++k) {
    std::string rec(12, '\0');
    put_int(rec, 0, static_cast<long long>(10 * k), 4);
    put_f64(rec, 4, 0.5 * static_cast<double>(k), false);
    raw += rec;
  }
  return raw;
}

TEST(ImportErrors, TruncatedBinaryRecordNamesRecordAndByteOffset) {
  TempDir dir;
  const Imported ok = import_text(dir, kBinaryMap, binary_records(10), "raw.bin");
  ASSERT_FALSE(ok.error) << ok.error->to_string();
  ASSERT_EQ(ok.rows.size(), 10u);
  EXPECT_EQ(ok.rows[9].t_s, 0.09);
  EXPECT_EQ(ok.rows[9][Channel::gyro_x], 4.5);

  const Imported got = import_text(dir, kBinaryMap, binary_records(10) + "12345", "raw.bin");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->kind, io::Error::Kind::data);
  EXPECT_EQ(got.error->file, dir.file("raw.bin"));
  EXPECT_NE(got.error->message.find("record 10 (byte offset 124): truncated record: the file "
                                    "ends after 5 of its 12 bytes"),
            std::string::npos)
      << got.error->message;
  EXPECT_EQ(got.rows.size(), 10u);  // every complete record came first

  // A value error names the record, its offset and the field.
  std::string bad = binary_records(4);
  put_f64(bad, 4 + 2 * 12 + 4, std::nan(""), false);
  const Imported nan = import_text(dir, kBinaryMap, bad, "raw.bin");
  ASSERT_TRUE(nan.error);
  EXPECT_NE(
      nan.error->message.find("record 2 (byte offset 28), gyro_x (f64 at record byte 4): NaN"),
      std::string::npos)
      << nan.error->message;

  const Imported empty = import_text(dir, kBinaryMap, "HDR", "raw.bin");
  ASSERT_TRUE(empty.error);
  EXPECT_NE(empty.error->message.find("shorter than its header"), std::string::npos);
  const Imported none = import_text(dir, kBinaryMap, "HDR1", "raw.bin");
  ASSERT_TRUE(none.error);
  EXPECT_NE(none.error->message.find("no records"), std::string::npos);
}

/// The map error of `text`, located in map.toml.
io::Error map_error(const std::string& text) {
  TempDir dir;
  write_file(dir.file("map.toml"), text);
  io::ImportMap map;
  const auto e = io::load_import_map(dir.file("map.toml"), map);
  if (!e) {
    ADD_FAILURE() << "no error for:\n" << text;
    return {};
  }
  EXPECT_EQ(e->kind, io::Error::Kind::data);
  EXPECT_EQ(e->file, dir.file("map.toml"));
  return *e;
}

TEST(ImportMap, UnknownKeysSectionsAndBadFieldsNameTheMapLine) {
  io::Error e = map_error(std::string(kCsvMap) + "scael = 2\n");
  EXPECT_EQ(e.line, 10u);
  EXPECT_NE(e.message.find("unknown key 'gyro_x.scael'"), std::string::npos) << e.message;

  e = map_error(std::string(kCsvMap) + "[gyro_q]\nfield = \"x\"\n");
  EXPECT_EQ(e.line, 10u);
  EXPECT_NE(e.message.find("unknown section 'gyro_q'"), std::string::npos) << e.message;

  e = map_error(std::string(kCsvMap) + "[t]\nfield = \"x\"\n");
  EXPECT_EQ(e.line, 10u);
  EXPECT_NE(e.message.find("[time]"), std::string::npos) << e.message;

  e = map_error(std::string(kBinaryMap) + "[acc_y]\nbyte_offset = 10\ntype = \"i32\"\n");
  EXPECT_EQ(e.line, 13u);
  EXPECT_NE(e.message.find("does not fit in the record"), std::string::npos) << e.message;

  e = map_error(std::string(kBinaryMap) + "[acc_y]\nfield = \"ay\"\n");
  EXPECT_EQ(e.line, 13u);
  EXPECT_NE(e.message.find("is for CSV input"), std::string::npos) << e.message;

  e = map_error(std::string(kCsvMap) + "wrap = 256\n");
  EXPECT_EQ(e.line, 10u);
  EXPECT_NE(e.message.find("only [time] and [encoder] wrap"), std::string::npos) << e.message;

  e = map_error(std::string(kCsvMap) + "[acc_y]\nscale = 2\n");
  EXPECT_EQ(e.line, 10u);
  EXPECT_NE(e.message.find("needs field"), std::string::npos) << e.message;

  e = map_error("[input]\nformat = \"csv\"\n[time]\nfield = \"tick\"\n[gyro_x]\nfield = \"g\"\n");
  EXPECT_EQ(e.line, 3u);
  EXPECT_NE(e.message.find("needs tick_rate_hz"), std::string::npos) << e.message;

  e = map_error("[input]\nformat = \"xml\"\n");
  EXPECT_EQ(e.line, 2u);

  e = map_error("[input]\nformat = \"csv\"\n[time]\nfield = \"tick\"\ntick_rate_hz = 1\n");
  EXPECT_NE(e.message.find("names no sensor-log column"), std::string::npos) << e.message;
}

// ---------------------------------------------------------------------------------------
// The command line

TEST(ImportCli, ImportsAndInvalidDataExitsThreeLeavingNoFile) {
  TempDir dir;
  write_file(dir.file("map.toml"), kCsvMap);
  write_file(dir.file("good.csv"), "tick,gx,gz\n100,0,5\n350,0,-6\n");
  RunResult r = run_spinroll({"import", dir.file("good.csv"), "-o", dir.file("log.csv"), "--map",
                              dir.file("map.toml"), "-v"});
  ASSERT_EQ(r.status, 0) << r;
  const std::vector<std::string> lines = split_lines(read_file(dir.file("log.csv")));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0].rfind("# spinroll import ", 0), 0u);
  EXPECT_EQ(lines[1], "t,gyro_x");
  EXPECT_EQ(lines[2], "0," + shortest(5 * 0.0174532925199432958));
  EXPECT_EQ(lines[3], "0.00025," + shortest(-6 * 0.0174532925199432958));
  EXPECT_NE(r.err.find("2 rows"), std::string::npos) << r;

  // A bad cell: exit status 3, the position on stderr, no output file, no temporary file.
  write_file(dir.file("raw.csv"), "# logger\ntick,gx,gz\n1,0,5\n2,0,6\n3,0,12x\n");
  r = run_spinroll(
      {"import", dir.file("raw.csv"), "-o", dir.file("out.csv"), "--map", dir.file("map.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("raw.csv:5:3 (column gz): gyro_x: not a decimal number"), std::string::npos)
      << r;
  EXPECT_FALSE(file_exists(dir.file("out.csv")));
  EXPECT_EQ(dir.entries(),
            (std::vector<std::string>{"good.csv", "log.csv", "map.toml", "raw.csv"}));

  // An existing output file is left as it was.
  r = run_spinroll(
      {"import", dir.file("raw.csv"), "-o", dir.file("log.csv"), "--map", dir.file("map.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_EQ(split_lines(read_file(dir.file("log.csv"))), lines);

  // A truncated binary record.
  write_file(dir.file("bin.toml"), kBinaryMap);
  write_file(dir.file("raw.bin"), binary_records(10) + "12345");
  r = run_spinroll(
      {"import", dir.file("raw.bin"), "-o", dir.file("out.csv"), "--map", dir.file("bin.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("raw.bin: record 10 (byte offset 124): truncated record"), std::string::npos)
      << r;
  EXPECT_FALSE(file_exists(dir.file("out.csv")));

  // An unknown map key: the map's line.
  write_file(dir.file("typo.toml"), std::string(kCsvMap) + "scael = 2\n");
  r = run_spinroll(
      {"import", dir.file("good.csv"), "-o", dir.file("out.csv"), "--map", dir.file("typo.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("typo.toml:10:1: unknown key 'gyro_x.scael'"), std::string::npos) << r;
  EXPECT_FALSE(file_exists(dir.file("out.csv")));

  // A raw file that does not exist: failure while running (1); no --map: usage (2).
  r = run_spinroll(
      {"import", dir.file("nope.csv"), "-o", dir.file("out.csv"), "--map", dir.file("map.toml")});
  EXPECT_EQ(r.status, 1) << r;
  r = run_spinroll({"import", dir.file("good.csv"), "-o", dir.file("out.csv")});
  EXPECT_EQ(r.status, 2) << r;
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"bin.toml", "good.csv", "log.csv", "map.toml",
                                                     "raw.bin", "raw.csv", "typo.toml"}));
}

// ---------------------------------------------------------------------------------------
// The committed samples (samples/import/, docs/import.md) and their generator

/// The motion both samples record: spin-up from 10 rev/s at `accel` rev/s^2 from roll
/// 0.3 rad, a transverse field of 20 uT along reference +y, gravity with reference z up,
/// an accelerometer 1 cm off the axis, a light source at 30 deg, a 24-count encoder.
struct Motion {
  double accel_rev_s2;
  double roll(double t) const { return 0.3 + 2 * kPi * (10 * t + 0.5 * accel_rev_s2 * t * t); }
  double rate(double t) const { return 2 * kPi * (10 + accel_rev_s2 * t); }
  double gyro(double t) const { return 0.98 * rate(t) + 0.01; }  // scale error -2 %, bias
  double mag_y(double t) const { return 20.0 * std::cos(roll(t)); }
  double mag_z(double t) const { return -20.0 * std::sin(roll(t)); }
  double acc_y(double t) const { return 9.80665 * std::sin(roll(t)) - rate(t) * rate(t) * 0.01; }
  double acc_z(double t) const {
    return 9.80665 * std::cos(roll(t)) + 2 * kPi * accel_rev_s2 * 0.01;
  }
  /// 0 to 1: the source seen straight on by a sensor at body angle phi.
  double light(double t, double phi_deg) const {
    return std::pow(std::max(0.0, std::cos(roll(t) + phi_deg * kDeg - 30 * kDeg)), 4);
  }
  long long encoder(double t) const {
    return static_cast<long long>(std::floor(roll(t) * 24 / (2 * kPi)));
  }
};

/// samples/import/bench-logger.csv: 200 rows at 1 kHz from a bench logger.
std::string bench_logger_csv() {
  const Motion m{2.0};
  std::string s = "BenchLogger 2.1 serial 0042: raw dump, 1 kHz, 32-bit 1 MHz tick\n";
  s += "// gz: deg/s; mx, my: mG (logger axes); ax, ay: 12-bit counts, 0.1 m/s^2, zero 2048\n";
  s += "tick_us;gz_dps;mx_mG;my_mG;ax_cnt;ay_cnt;ldr1;ldr2;enc\n";
  for (int k = 0; k < 200; ++k) {
    if (k == 120) s += "// motor: full power\n";
    const double t = 1e-3 * k;
    const std::uint64_t tick = (kTwo32 - 100000 + 1000 * static_cast<std::uint64_t>(k)) % kTwo32;
    s += std::to_string(tick) + ";" + fmt(m.gyro(t) / kDeg, 2) + ";";
    if (k % 2 == 0)  // the magnetometer at 500 Hz; logger x = -mag_y, y = mag_z
      s += integer(std::llround(-10 * m.mag_y(t))) + ";" + integer(std::llround(10 * m.mag_z(t)));
    else
      s += ";";
    s += ";" + integer(2048 + std::llround(m.acc_y(t) / 0.1)) + ";" +
         integer(2048 + std::llround(m.acc_z(t) / 0.1));
    s += ";" + integer(std::llround(200 + 600 * m.light(t, 0))) + ";" +
         integer(std::llround(200 + 600 * m.light(t, 90)));
    s += ";" + integer(((230 + m.encoder(t)) % 256 + 256) % 256) + "\n";
  }
  return s;
}

constexpr double kMagLsbUt = 100.0 / 6842.0;        // 6842 counts per gauss
constexpr double kAccLsb = 16 * 9.80665 / 32768.0;  // +-16 g in 16 bits
constexpr std::size_t kFlashRecord = 20;

/// samples/import/flash-records.bin: a 16-byte header, then 300 little-endian 20-byte
/// records at 500 Hz from a flight recorder's flash.
std::string flash_records() {
  const Motion m{1.5};
  std::string s = "SPINREC1";
  std::string n(8, '\0');
  put_int(n, 0, 300, 4);
  put_int(n, 4, static_cast<long long>(kFlashRecord), 4);
  s += n;
  for (int k = 0; k < 300; ++k) {
    const double t = 2e-3 * k;
    std::string rec(kFlashRecord, '\0');
    put_int(rec, 0, (65000 + 2000LL * k) % 65536, 2);           // u16 tick, 1 MHz
    put_int(rec, 2, std::llround(m.gyro(t) / kDeg / 0.14), 2);  // i16 gyro, 0.14 deg/s
    const bool mag = k % 2 == 0;                                // 250 Hz, else -32768
    put_int(rec, 4, mag ? std::llround(-m.mag_y(t) / kMagLsbUt) : -32768, 2);  // logger x = -mag_y
    put_int(rec, 6, mag ? std::llround(m.mag_z(t) / kMagLsbUt) : -32768, 2);   // logger y = mag_z
    put_int(rec, 8, std::llround(m.acc_y(t) / kAccLsb), 2);                    // i16 radial
    put_int(rec, 10, std::llround(m.acc_z(t) / kAccLsb), 2);                   // i16 tangential
    put_int(rec, 12, std::llround(400 + 3000 * m.light(t, 0)), 2);             // u16 12-bit
    put_int(rec, 14, std::llround(400 + 3000 * m.light(t, 90)), 2);
    put_int(rec, 16, ((17 - m.encoder(t)) % 256 + 256) % 256, 1);  // u8, counts down
    put_int(rec, 17, 0x01, 1);                                     // flags
    put_int(rec, 18, k, 2);                                        // sequence number
    s += rec;
  }
  return s;
}

std::string sample(const std::string& name) {
  return source_dir() + "/samples/import/" + name;
}

TEST(ImportSamples, CommittedFilesMatchTheGenerator) {
  const std::pair<std::string, std::string> files[] = {{"bench-logger.csv", bench_logger_csv()},
                                                       {"flash-records.bin", flash_records()}};
  const char* write = std::getenv("SPINROLL_WRITE_SAMPLES");
  for (const auto& [name, data] : files) {
    if (write != nullptr && std::string(write) == "1") write_file(sample(name), data);
    EXPECT_TRUE(read_file(sample(name)) == data)
        << name << " differs from its generator (tests/test_import.cpp); regenerate with "
        << "SPINROLL_WRITE_SAMPLES=1 spinroll_tests --gtest_filter=ImportSamples.*";
  }
}

TEST(ImportSamples, BenchLoggerCsvImports) {
  const io::ImportMap map = load_map(sample("bench-logger-csv.toml"));
  const Imported got = read_all(map, sample("bench-logger.csv"));
  ASSERT_FALSE(got.error) << got.error->to_string();
  ASSERT_EQ(got.rows.size(), 200u);
  EXPECT_EQ(got.time_wraps, 1u);
  EXPECT_EQ(got.encoder_wraps, 1u);
  const Motion m{2.0};
  for (const std::size_t k :
       {std::size_t{0}, std::size_t{99}, std::size_t{100}, std::size_t{150}}) {
    const io::LogRow& r = got.rows[k];
    const double t = 1e-3 * static_cast<double>(k);
    EXPECT_NEAR(r.t_s, t, 1e-15) << k;
    EXPECT_NEAR(r[Channel::gyro_x], m.gyro(t), 0.005 * kDeg) << k;
    EXPECT_NEAR(r[Channel::acc_y], m.acc_y(t), 0.05 + 1e-9) << k;
    EXPECT_NEAR(r[Channel::acc_z], m.acc_z(t), 0.05 + 1e-9) << k;
    EXPECT_EQ(r.has(Channel::mag_y), k % 2 == 0) << k;
    if (k % 2 == 0) {
      EXPECT_NEAR(r[Channel::mag_y], m.mag_y(t), 0.05 + 1e-9) << k;
      EXPECT_NEAR(r[Channel::mag_z], m.mag_z(t), 0.05 + 1e-9) << k;
    }
    EXPECT_EQ(r[Channel::encoder], static_cast<double>(230 + m.encoder(t))) << k;
  }
  EXPECT_EQ(got.rows[100].t_s, 0.1);
  EXPECT_EQ(got.rows[0][Channel::gyro_x], 3528.57 * 0.017453292519943295);
  // The roll the magnetometer gives (docs/formats.md section 1) is the motion's.
  const io::LogRow& r = got.rows[150];
  EXPECT_NEAR(
      std::remainder(std::atan2(-r[Channel::mag_z], r[Channel::mag_y]) - m.roll(0.15), 2 * kPi),
      0.0, 0.01);
}

TEST(ImportSamples, FlashRecordsImport) {
  const io::ImportMap map = load_map(sample("flash-records.toml"));
  const Imported got = read_all(map, sample("flash-records.bin"));
  ASSERT_FALSE(got.error) << got.error->to_string();
  ASSERT_EQ(got.rows.size(), 300u);
  EXPECT_EQ(got.time_wraps, 10u);  // 598 ms of a 65.536 ms counter, from 65000
  const Motion m{1.5};
  for (const std::size_t k :
       {std::size_t{0}, std::size_t{33}, std::size_t{150}, std::size_t{299}}) {
    const io::LogRow& r = got.rows[k];
    const double t = 2e-3 * static_cast<double>(k);
    EXPECT_NEAR(r.t_s, t, 1e-15) << k;
    EXPECT_NEAR(r[Channel::gyro_x], m.gyro(t), 0.07 * kDeg) << k;
    EXPECT_NEAR(r[Channel::acc_y], m.acc_y(t), kAccLsb / 2 + 1e-9) << k;
    EXPECT_NEAR(r[Channel::acc_z], m.acc_z(t), kAccLsb / 2 + 1e-9) << k;
    EXPECT_EQ(r.has(Channel::mag_y), k % 2 == 0) << k;
    EXPECT_EQ(r.has(Channel::mag_z), k % 2 == 0) << k;
    if (k % 2 == 0) {
      EXPECT_NEAR(r[Channel::mag_y], m.mag_y(t), kMagLsbUt / 2 + 1e-9) << k;
      EXPECT_NEAR(r[Channel::mag_z], m.mag_z(t), kMagLsbUt / 2 + 1e-9) << k;
    }
    // The counter counts down; scale = -1 turns it up with positive roll.
    EXPECT_EQ(r[Channel::encoder] - got.rows[0][Channel::encoder],
              static_cast<double>(m.encoder(t) - m.encoder(0)))
        << k;
  }
  EXPECT_EQ(got.rows[299].t_s, 0.598);
}

}  // namespace
}  // namespace spinroll::test
