// The read-ahead source gives its inner source's rows, end and errors, in order, whatever
// the batch size; a rewind starts again from the first row.
#include <gtest/gtest.h>

#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/estimation/read_ahead_source.hpp"

namespace spinroll {
namespace {

std::vector<io::LogRow> numbered_rows(std::size_t n) {
  std::vector<io::LogRow> rows(n);
  for (std::size_t i = 0; i < n; ++i) {
    rows[i].t_s = 1e-3 * static_cast<double>(i);
    rows[i].set(io::Channel::gyro_x, static_cast<double>(i));
  }
  return rows;
}

// The rows of `rows` until `fail_at`, then an error there.
class FailingSource final : public RowSource {
 public:
  FailingSource(const std::vector<io::LogRow>& rows, std::size_t fail_at)
      : rows_(rows), fail_at_(fail_at) {}
  io::ReadStatus next(io::LogRow& row) override {
    if (i_ == fail_at_) return io::ReadStatus::error;
    if (i_ == rows_.size()) return io::ReadStatus::end;
    row = rows_[i_++];
    return io::ReadStatus::row;
  }
  io::Error error() const override {
    io::Error e;
    e.line = fail_at_ + 2;
    e.message = "bad cell";
    return e;
  }
  std::uint64_t bytes_read() const override { return 10 * i_; }

 private:
  const std::vector<io::LogRow>& rows_;
  std::size_t fail_at_;
  std::size_t i_{0};
};

std::vector<double> read_all(RowSource& source, io::ReadStatus& last) {
  std::vector<double> t;
  io::LogRow r;
  while ((last = source.next(r)) == io::ReadStatus::row) t.push_back(r.t_s);
  return t;
}

TEST(ReadAhead, GivesEveryRowInOrderForAnyBatchSize) {
  const auto rows = numbered_rows(10007);
  for (const std::size_t batch :
       {std::size_t{1}, std::size_t{7}, std::size_t{1024}, std::size_t{20000}}) {
    test::VectorSource inner(rows);
    ReadAheadSource source(inner, batch, 3);
    io::ReadStatus last{};
    const auto t = read_all(source, last);
    EXPECT_EQ(last, io::ReadStatus::end);
    ASSERT_EQ(t.size(), rows.size()) << "batch " << batch;
    for (std::size_t i = 0; i < t.size(); ++i) ASSERT_EQ(t[i], rows[i].t_s);
    // The end stays the end.
    io::LogRow r;
    EXPECT_EQ(source.next(r), io::ReadStatus::end);
  }
}

TEST(ReadAhead, AnErrorComesAfterTheRowsBeforeIt) {
  const auto rows = numbered_rows(5000);
  FailingSource inner(rows, 3333);
  ReadAheadSource source(inner, 1000, 2);
  io::ReadStatus last{};
  const auto t = read_all(source, last);
  EXPECT_EQ(last, io::ReadStatus::error);
  EXPECT_EQ(t.size(), 3333u);
  EXPECT_EQ(source.error().line, 3335u);
  EXPECT_EQ(source.error().message, "bad cell");
  io::LogRow r;
  EXPECT_EQ(source.next(r), io::ReadStatus::error);
}

TEST(ReadAhead, RewindStartsAgainAfterAPartialRead) {
  const auto rows = numbered_rows(4000);
  test::VectorSource inner(rows);
  ReadAheadSource source(inner, 100, 4);
  io::LogRow r;
  for (int i = 0; i < 1234; ++i) ASSERT_EQ(source.next(r), io::ReadStatus::row);
  EXPECT_EQ(r.t_s, rows[1233].t_s);
  ASSERT_TRUE(source.rewind());
  io::ReadStatus last{};
  const auto t = read_all(source, last);
  ASSERT_EQ(t.size(), rows.size());
  EXPECT_EQ(t.front(), rows.front().t_s);
  EXPECT_EQ(t.back(), rows.back().t_s);
}

TEST(ReadAhead, ProgressCountsTheBytesOfTheRowsGivenOnly) {
  const auto rows = numbered_rows(3000);
  FailingSource inner(rows, 100000);
  ReadAheadSource source(inner, 1000, 4);
  io::LogRow r;
  ASSERT_EQ(source.next(r), io::ReadStatus::row);
  // The first batch's bytes: not those of the batches read ahead of it.
  EXPECT_EQ(source.bytes_read(), 10000u);
}

}  // namespace
}  // namespace spinroll
