// Counter wrap-around in `spinroll import` (docs/import.md): time-stamp counters in CSV and
// binary files, a configured zero, steps backwards as errors with their position; encoder
// counters unwrapped both ways, flipped by a negative scale.
#include <gtest/gtest.h>

#include <cstddef>
#include <string>
#include <vector>

#include "import/import_helpers.hpp"

namespace spinroll::test::import {
namespace {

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

}  // namespace
}  // namespace spinroll::test::import
