// `spinroll import` round trips (docs/import.md): a simulated log through a logger's CSV and
// through binary records with ticks, scales, offsets, sign flips and axis swaps applied
// inversely, imported back within the raw format's resolution; every binary field type.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "estimation_helpers.hpp"
#include "import/import_helpers.hpp"

namespace spinroll::test::import {
namespace {

// ---------------------------------------------------------------------------------------
// The simulated log and its comparison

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
scale = 1e-7
[light_2]
byte_offset = 26
type = "i64"
scale = 1e-7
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
  // 2^60 and -2^40 read exactly; scaled into what a log's light may hold (1e12,
  // docs/limits.md).
  EXPECT_EQ(r[Channel::light_1], std::ldexp(1.0, 60) * 1e-7);
  EXPECT_EQ(r[Channel::light_2], -std::ldexp(1.0, 40) * 1e-7);
  EXPECT_EQ(r[Channel::roll_true], -1.5);
  EXPECT_EQ(r[Channel::rate_true], 0.1);
}

}  // namespace
}  // namespace spinroll::test::import
