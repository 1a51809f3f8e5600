// The estimate cursor (eval/estimate_cursor.hpp): an estimate read once, forward in time,
// interpolated linearly between its rows, nothing outside them, and a read error passed on.
#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "cli_helpers.hpp"
#include "spinroll/eval/estimate_cursor.hpp"

namespace spinroll::eval {
namespace {

/// Rows at 1, 2 and 4 s; the continuous roll passes pi, the wrapped one jumps.
std::string three_rows(const test::TempDir& dir, bool sigma = true) {
  const std::string path = dir.file("est.csv");
  test::write_file(path, sigma ? "t,roll,roll_unwrapped,roll_sigma\n"
                                 "1,1,1,0.1\n"
                                 "2,3,3,0.3\n"
                                 "4,-1.28318530718,5,0.2\n"
                               : "t,roll,roll_unwrapped\n"
                                 "1,1,1\n"
                                 "2,3,3\n"
                                 "4,-1.28318530718,5\n");
  return path;
}

std::optional<EstimateAt> at(EstimateCursor& cursor, double t_s) {
  std::optional<io::Error> error;
  const auto a = cursor.at(t_s, error);
  EXPECT_FALSE(error) << error->to_string();
  return a;
}

TEST(EstimateCursor, InterpolatesBetweenAndAtRows) {
  test::TempDir dir;
  EstimateCursor cursor;
  ASSERT_FALSE(cursor.open(three_rows(dir)));
  auto a = at(cursor, 1.5);
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->roll_rad, 2.0);
  ASSERT_TRUE(a->sigma_rad);
  EXPECT_DOUBLE_EQ(*a->sigma_rad, 0.2);
  EXPECT_DOUBLE_EQ(a->row_roll_change_rad, 2.0);
  EXPECT_DOUBLE_EQ(a->row_interval_s, 1.0);
  // At a row: that row's values (from the rows before and at it).
  a = at(cursor, 2.0);
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->roll_rad, 3.0);
  EXPECT_DOUBLE_EQ(*a->sigma_rad, 0.3);
  EXPECT_DOUBLE_EQ(a->row_interval_s, 1.0);
  // The same time again, then past pi: the continuous roll, not the wrapped one.
  a = at(cursor, 2.0);
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->roll_rad, 3.0);
  a = at(cursor, 3.5);
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->roll_rad, 4.5);
  EXPECT_DOUBLE_EQ(*a->sigma_rad, 0.225);
  EXPECT_DOUBLE_EQ(a->row_roll_change_rad, 2.0);
  EXPECT_DOUBLE_EQ(a->row_interval_s, 2.0);
  a = at(cursor, 4.0);  // the last row
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->roll_rad, 5.0);
}

TEST(EstimateCursor, NothingBeyondTheEnds) {
  test::TempDir dir;
  EstimateCursor cursor;
  ASSERT_FALSE(cursor.open(three_rows(dir)));
  EXPECT_FALSE(at(cursor, 0.5));  // before the first row
  EXPECT_FALSE(at(cursor, 1.0));  // at it: no row before it to interpolate from
  EXPECT_TRUE(at(cursor, 1.25));
  EXPECT_FALSE(at(cursor, 4.5));  // after the last row
  EXPECT_FALSE(at(cursor, 100.0));
}

TEST(EstimateCursor, WithoutRollSigmaThereIsNoSigma) {
  test::TempDir dir;
  EstimateCursor cursor;
  ASSERT_FALSE(cursor.open(three_rows(dir, /*sigma=*/false)));
  const auto a = at(cursor, 1.5);
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->roll_rad, 2.0);
  EXPECT_FALSE(a->sigma_rad);
}

TEST(EstimateCursor, PassesOnAReadError) {
  test::TempDir dir;
  const std::string path = dir.file("bad.csv");
  test::write_file(path, "t,roll,roll_unwrapped\n1,1,1\n2,2,2\n3,x,x\n");
  EstimateCursor cursor;
  ASSERT_FALSE(cursor.open(path));
  std::optional<io::Error> error;
  EXPECT_TRUE(cursor.at(1.5, error));
  EXPECT_FALSE(error);
  EXPECT_FALSE(cursor.at(2.5, error));
  ASSERT_TRUE(error);
  EXPECT_EQ(error->line, 4u);
}

TEST(EstimateCursor, OpeningAMissingFileIsAnError) {
  test::TempDir dir;
  EstimateCursor cursor;
  EXPECT_TRUE(cursor.open(dir.file("none.csv")));
}

}  // namespace
}  // namespace spinroll::eval
