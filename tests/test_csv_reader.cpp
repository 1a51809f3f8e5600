// Unit tests of the CSV layer (docs/formats.md section 2): io::parse_number, io::CsvReader
// and io::SensorLogReader, on files written to a temporary directory.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::io {
namespace {

using spinroll::test::TempDir;
using spinroll::test::write_file;

// ---------------------------------------------------------------------------------------
// parse_number

std::optional<double> parse(std::string_view cell, bool& bad) {
  return parse_number(cell, bad);
}

/// The value of a cell that must parse.
double value_of(std::string_view cell) {
  bool bad = true;
  const std::optional<double> v = parse_number(cell, bad);
  EXPECT_FALSE(bad) << "'" << cell << "'";
  EXPECT_TRUE(v.has_value()) << "'" << cell << "'";
  return v.value_or(std::numeric_limits<double>::quiet_NaN());
}

/// A cell that must be rejected as invalid data.
void expect_rejected(std::string_view cell) {
  bool bad = false;
  const std::optional<double> v = parse_number(cell, bad);
  EXPECT_TRUE(bad) << "'" << cell << "' was accepted";
  EXPECT_FALSE(v.has_value()) << "'" << cell << "' gave " << v.value_or(0.0);
}

TEST(ParseNumber, PlainDecimals) {
  EXPECT_EQ(value_of("0"), 0.0);
  EXPECT_EQ(value_of("42"), 42.0);
  EXPECT_EQ(value_of("3.25"), 3.25);
  EXPECT_EQ(value_of("0.1"), 0.1);  // correctly rounded, not just close
  EXPECT_EQ(value_of("142.549372899"), 142.549372899);
  EXPECT_EQ(value_of("0.30000000000000004"), 0.1 + 0.2);
}

TEST(ParseNumber, Signs) {
  EXPECT_EQ(value_of("-1.5"), -1.5);
  EXPECT_EQ(value_of("+2"), 2.0);
  EXPECT_EQ(value_of("+0.25"), 0.25);
  const double neg_zero = value_of("-0");
  EXPECT_EQ(neg_zero, 0.0);
  EXPECT_TRUE(std::signbit(neg_zero));
}

TEST(ParseNumber, Exponents) {
  EXPECT_EQ(value_of("1e3"), 1000.0);
  EXPECT_EQ(value_of("1E3"), 1000.0);
  EXPECT_EQ(value_of("2.5e-3"), 2.5e-3);
  EXPECT_EQ(value_of("-2.5E+2"), -250.0);
  EXPECT_EQ(value_of("7e0"), 7.0);
  EXPECT_EQ(value_of("1.7976931348623157e308"), std::numeric_limits<double>::max());
}

TEST(ParseNumber, SpacesAndTabsAround) {
  EXPECT_EQ(value_of(" 1.5"), 1.5);
  EXPECT_EQ(value_of("1.5 "), 1.5);
  EXPECT_EQ(value_of("\t-2\t"), -2.0);
  EXPECT_EQ(value_of(" \t 3e2 \t "), 300.0);
}

TEST(ParseNumber, EmptyCellIsNoValue) {
  for (const std::string_view cell : {"", " ", "\t", "  \t  "}) {
    bool bad = true;
    const std::optional<double> v = parse(cell, bad);
    EXPECT_FALSE(bad) << "'" << cell << "'";
    EXPECT_FALSE(v.has_value()) << "'" << cell << "'";
  }
}

TEST(ParseNumber, RejectsHexadecimal) {
  expect_rejected("0x1A");
  expect_rejected("0X1a");
  expect_rejected("-0x1");
  expect_rejected("0x1p3");
}

TEST(ParseNumber, RejectsNanAndInfinity) {
  for (const std::string_view cell : {"nan", "NaN", "NAN", "-nan", "nan(1)", "inf", "-inf", "+inf",
                                      "Inf", "INF", "infinity", "-Infinity"})
    expect_rejected(cell);
}

TEST(ParseNumber, RejectsMalformedNumbers) {
  for (const std::string_view cell :
       {"1e", "1e+", "1E-", "e5",   "1.2.3", "--1", "+-1", "-+1", "++1",   "+", "-",
        ".",  "- 1", "1 2", "12.x", "1,5",   "abc", "1d",  "1f",  "0b101", "١", "1\xC2\xA0"})
    expect_rejected(cell);
}

TEST(ParseNumber, RejectsOverflow) {
  expect_rejected("1e999");
  expect_rejected("-1e999");
  expect_rejected("1.8e308");
}

// ---------------------------------------------------------------------------------------
// CsvReader

class CsvReaderTest : public ::testing::Test {
 protected:
  std::string write(std::string_view name, std::string_view content) {
    const std::string path = dir_.file(name);
    write_file(path, content);
    return path;
  }
  TempDir dir_;
};

/// Reads every row of `csv` with all columns selected; the cells as optionals.
struct Table {
  std::vector<std::vector<std::optional<double>>> rows;
  std::vector<std::size_t> lines;
  ReadStatus last{ReadStatus::end};
};

Table read_all(CsvReader& csv) {
  for (std::size_t c = 0; c < csv.header().size(); ++c) csv.select(c);
  Table t;
  for (;;) {
    t.last = csv.next();
    if (t.last != ReadStatus::row) return t;
    std::vector<std::optional<double>> row;
    for (std::size_t c = 0; c < csv.header().size(); ++c)
      row.push_back(csv.present(c) ? std::optional<double>(csv.value(c)) : std::nullopt);
    t.rows.push_back(row);
    t.lines.push_back(csv.line());
  }
}

TEST_F(CsvReaderTest, ReadsHeaderAndRows) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("a.csv", "t,gyro_x,mag_y\n0,1.5,-2\n0.001,2.5,3e1\n")));
  EXPECT_EQ(csv.header(), (std::vector<std::string>{"t", "gyro_x", "mag_y"}));
  EXPECT_EQ(csv.find("gyro_x"), std::optional<std::size_t>(1));
  EXPECT_EQ(csv.find("mag_z"), std::nullopt);
  const Table t = read_all(csv);
  EXPECT_EQ(t.last, ReadStatus::end);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0], (std::vector<std::optional<double>>{0.0, 1.5, -2.0}));
  EXPECT_EQ(t.rows[1], (std::vector<std::optional<double>>{0.001, 2.5, 30.0}));
  EXPECT_EQ(t.lines, (std::vector<std::size_t>{2, 3}));
}

TEST_F(CsvReaderTest, PlainCellsOfEveryLengthReadAsParseNumberReadsThem) {
  // The reader's own path for plain decimals (exact division up to 2^53, fast_float
  // beyond) against parse_number(), to the bit, signs and -0 included.
  std::mt19937_64 rng(20261224);
  std::string text = "a,b\n";
  std::vector<std::string> cells;
  for (int i = 0; i < 20000; ++i) {
    std::string c = i % 3 == 0 ? "-" : (i % 7 == 0 ? "+" : "");
    const int digits = 1 + static_cast<int>(rng() % 26);
    const int point = static_cast<int>(rng() % static_cast<std::uint64_t>(digits + 1));
    for (int d = 0; d < digits; ++d) {
      if (d == point && d > 0) c += '.';
      c += static_cast<char>('0' + (i % 11 == 0 ? 0 : rng() % 10));
    }
    cells.push_back(c);
    text += c + "," + c + "\n";
  }
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("long.csv", text)));
  csv.select(0);
  for (const std::string& c : cells) {
    ASSERT_EQ(csv.next(), ReadStatus::row) << c;
    bool bad = true;
    const std::optional<double> want = parse_number(c, bad);
    ASSERT_FALSE(bad) << c;
    ASSERT_TRUE(csv.present(0)) << c;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(csv.value(0)), std::bit_cast<std::uint64_t>(*want)) << c;
    EXPECT_EQ(csv.text(0), c);
  }
  EXPECT_EQ(csv.next(), ReadStatus::end);
}

TEST_F(CsvReaderTest, OnlySelectedColumnsAreParsed) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("a.csv", "t,note,gyro_x\n0,not a number,1\n1,0x1A,2\n")));
  csv.select(0);
  csv.select(2);
  ASSERT_EQ(csv.next(), ReadStatus::row);
  EXPECT_EQ(csv.value(2), 1.0);
  ASSERT_EQ(csv.next(), ReadStatus::row);
  EXPECT_EQ(csv.value(2), 2.0);
  EXPECT_EQ(csv.next(), ReadStatus::end);
}

TEST_F(CsvReaderTest, CommentsAnywhereAndBlankLines) {
  const std::string text =
      "# written by a logger\n"      // 1
      "\n"                           // 2
      "   # indented comment\n"      // 3
      "t,gyro_x\n"                   // 4  header
      "# between header and rows\n"  // 5
      "0,1\n"                        // 6
      "\n"                           // 7
      " \t \n"                       // 8  spaces and tabs only
      "#0.5,99\n"                    // 9  a commented-out row
      "1,2\n"                        // 10
      "# trailing comment\n"         // 11
      "\n";                          // 12
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("c.csv", text)));
  EXPECT_EQ(csv.line(), 4u);
  const Table t = read_all(csv);
  EXPECT_EQ(t.last, ReadStatus::end);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1], (std::vector<std::optional<double>>{1.0, 2.0}));
  EXPECT_EQ(t.lines, (std::vector<std::size_t>{6, 10}));
}

TEST_F(CsvReaderTest, CrLfLineEnds) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("crlf.csv", "# c\r\nt,gyro_x\r\n0,1.25\r\n\r\n1,-2\r\n")));
  EXPECT_EQ(csv.header(), (std::vector<std::string>{"t", "gyro_x"}));  // no '\r' in names
  const Table t = read_all(csv);
  EXPECT_EQ(t.last, ReadStatus::end);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0], (std::vector<std::optional<double>>{0.0, 1.25}));
  EXPECT_EQ(t.rows[1], (std::vector<std::optional<double>>{1.0, -2.0}));
  EXPECT_EQ(t.lines, (std::vector<std::size_t>{3, 5}));
}

TEST_F(CsvReaderTest, Utf8ByteOrderMark) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("bom.csv", "\xEF\xBB\xBFt,gyro_x\n0,1\n")));
  EXPECT_EQ(csv.header().front(), "t");
  EXPECT_EQ(csv.find("t"), std::optional<std::size_t>(0));

  CsvReader with_comment;  // a BOM before a comment line
  ASSERT_FALSE(with_comment.open(write("bom2.csv", "\xEF\xBB\xBF# c\nt,gyro_x\n0,1\n")));
  EXPECT_EQ(with_comment.header().front(), "t");
  EXPECT_EQ(with_comment.line(), 2u);
}

TEST_F(CsvReaderTest, SpacesAroundHeaderNamesAndCells) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("s.csv", " t ,\tgyro_x\t\n 0 ,\t1.5 \n")));
  EXPECT_EQ(csv.header(), (std::vector<std::string>{"t", "gyro_x"}));
  const Table t = read_all(csv);
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0], (std::vector<std::optional<double>>{0.0, 1.5}));
}

TEST_F(CsvReaderTest, EmptyCellsAreAbsent) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("e.csv", "t,gyro_x,mag_y,mag_z\n0,1,,\n1,, 2 ,\n2,,,3\n")));
  const Table t = read_all(csv);
  EXPECT_EQ(t.last, ReadStatus::end);
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0], (std::vector<std::optional<double>>{0.0, 1.0, std::nullopt, std::nullopt}));
  EXPECT_EQ(t.rows[1], (std::vector<std::optional<double>>{1.0, std::nullopt, 2.0, std::nullopt}));
  EXPECT_EQ(t.rows[2], (std::vector<std::optional<double>>{2.0, std::nullopt, std::nullopt, 3.0}));
}

TEST_F(CsvReaderTest, FileWithoutFinalNewline) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("n.csv", "t,gyro_x\n0,1\n1,2.5")));
  const Table t = read_all(csv);
  EXPECT_EQ(t.last, ReadStatus::end);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1], (std::vector<std::optional<double>>{1.0, 2.5}));
  EXPECT_EQ(t.lines.back(), 3u);

  CsvReader crlf;  // CR as the very last byte
  ASSERT_FALSE(crlf.open(write("n2.csv", "t,gyro_x\r\n0,7\r")));
  const Table t2 = read_all(crlf);
  ASSERT_EQ(t2.rows.size(), 1u);
  EXPECT_EQ(t2.rows[0], (std::vector<std::optional<double>>{0.0, 7.0}));
}

TEST_F(CsvReaderTest, HeaderWithoutNewlineAndNoRows) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("h.csv", "t,gyro_x")));
  EXPECT_EQ(csv.header().size(), 2u);
  EXPECT_EQ(csv.next(), ReadStatus::end);
}

TEST_F(CsvReaderTest, LinesLongerThanOneMebibyte) {
  const std::size_t big = (std::size_t{1} << 20) + 12345;
  std::string text = "# " + std::string(3 * big, 'c') + "\n";  // 1: a 3 MiB comment
  text += "t,note,gyro_x\n";                                   // 2
  text += "0," + std::string(big, 'x') + ",1\n";               // 3: a long ignored cell
  text += "1,," + std::string(big, ' ') + "2" + std::string(big, '\t') + "\n";  // 4
  text += "2,y,3\n";                                                            // 5
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("long.csv", text)));
  EXPECT_EQ(csv.line(), 2u);
  csv.select(0);
  csv.select(2);
  std::vector<double> gyro;
  std::vector<std::size_t> lines;
  ReadStatus s;
  while ((s = csv.next()) == ReadStatus::row) {
    gyro.push_back(csv.value(2));
    lines.push_back(csv.line());
  }
  EXPECT_EQ(s, ReadStatus::end) << csv.error().to_string();
  EXPECT_EQ(gyro, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(lines, (std::vector<std::size_t>{3, 4, 5}));
  EXPECT_EQ(csv.bytes_read(), text.size());
}

TEST_F(CsvReaderTest, LineNumbersInErrorsCountEveryPhysicalLine) {
  const std::string text =
      "# comment\n"  // 1
      "\n"           // 2
      "t,gyro_x\n"   // 3
      "# comment\n"  // 4
      "0,1\n"        // 5
      "\r\n"         // 6
      "\n"           // 7
      "1,12.x\n";    // 8
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("bad.csv", text)));
  const Table t = read_all(csv);
  ASSERT_EQ(t.last, ReadStatus::error);
  EXPECT_EQ(t.rows.size(), 1u);
  const Error& e = csv.error();
  EXPECT_EQ(e.kind, Error::Kind::data);
  EXPECT_EQ(e.file, dir_.file("bad.csv"));
  EXPECT_EQ(e.line, 8u);
  EXPECT_EQ(e.column, 2u);
  EXPECT_EQ(e.column_name, "gyro_x");
  EXPECT_NE(e.message.find("12.x"), std::string::npos) << e.message;
  EXPECT_EQ(e.to_string().rfind(dir_.file("bad.csv") + ":8:2 (column gyro_x): ", 0), 0u)
      << e.to_string();
}

TEST_F(CsvReaderTest, TruncatedRow) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("tr.csv", "t,gyro_x,mag_y\n0,1,2\n1,2\n")));
  const Table t = read_all(csv);
  ASSERT_EQ(t.last, ReadStatus::error);
  EXPECT_EQ(csv.error().line, 3u);
  EXPECT_EQ(csv.error().column, 3u);  // the first missing cell
  EXPECT_EQ(csv.error().column_name, "mag_y");
}

TEST_F(CsvReaderTest, TooManyCells) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("tm.csv", "t,gyro_x\n0,1\n1,2,3,4\n")));
  const Table t = read_all(csv);
  ASSERT_EQ(t.last, ReadStatus::error);
  EXPECT_EQ(csv.error().line, 3u);
  EXPECT_EQ(csv.error().column, 3u);  // the first cell beyond the header
  EXPECT_EQ(csv.error().kind, Error::Kind::data);

  CsvReader trailing;  // a trailing comma is one cell too many
  ASSERT_FALSE(trailing.open(write("tc.csv", "t,gyro_x\n0,1,\n")));
  EXPECT_EQ(read_all(trailing).last, ReadStatus::error);
  EXPECT_EQ(trailing.error().line, 2u);
}

TEST_F(CsvReaderTest, NulByteIsAnError) {
  CsvReader csv;
  ASSERT_FALSE(csv.open(write("nul.csv", std::string("t,gyro_x\n0,1\n1,2\0003\n", 19))));
  const Table t = read_all(csv);
  ASSERT_EQ(t.last, ReadStatus::error);
  EXPECT_EQ(csv.error().line, 3u);
  EXPECT_EQ(csv.error().column, 2u);
  EXPECT_EQ(csv.error().kind, Error::Kind::data);
}

TEST_F(CsvReaderTest, DuplicateHeaderNames) {
  CsvReader csv;
  const auto e = csv.open(write("dup.csv", "# c\nt,gyro_x,mag_y,gyro_x\n0,1,2,3\n"));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, Error::Kind::data);
  EXPECT_EQ(e->line, 2u);
  EXPECT_EQ(e->column, 4u);
  EXPECT_NE(e->message.find("gyro_x"), std::string::npos) << e->message;

  CsvReader unknown;  // unknown names may not repeat either
  EXPECT_TRUE(unknown.open(write("dup2.csv", "t,foo,foo\n0,1,2\n")));
}

TEST_F(CsvReaderTest, EmptyColumnName) {
  CsvReader csv;
  const auto e = csv.open(write("ec.csv", "t,,gyro_x\n0,1,2\n"));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->line, 1u);
  EXPECT_EQ(e->column, 2u);
}

TEST_F(CsvReaderTest, EmptyFileAndCommentsOnlyHaveNoHeader) {
  CsvReader empty;
  const auto e1 = empty.open(write("empty.csv", ""));
  ASSERT_TRUE(e1);
  EXPECT_EQ(e1->kind, Error::Kind::data);
  EXPECT_EQ(e1->line, 1u);

  CsvReader comments;
  const auto e2 = comments.open(write("comments.csv", "# a\n\n# b\n"));
  ASSERT_TRUE(e2);
  EXPECT_EQ(e2->kind, Error::Kind::data);
  EXPECT_GE(e2->line, 1u);
}

TEST_F(CsvReaderTest, MissingFileIsAnIoError) {
  CsvReader csv;
  const auto e = csv.open(dir_.file("does-not-exist.csv"));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, Error::Kind::io);
  EXPECT_EQ(e->file, dir_.file("does-not-exist.csv"));
}

// ---------------------------------------------------------------------------------------
// SensorLogReader

class SensorLogTest : public CsvReaderTest {};

struct LogRead {
  std::vector<LogRow> rows;
  ReadStatus last{ReadStatus::end};
};

LogRead read_log(SensorLogReader& log) {
  LogRead r;
  LogRow row;
  while ((r.last = log.next(row)) == ReadStatus::row) r.rows.push_back(row);
  return r;
}

TEST_F(SensorLogTest, ColumnsInAnyOrder) {
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("o.csv", "mag_z,encoder,gyro_x,t,mag_y\n-0.5,3,150,0.25,0.75\n")));
  EXPECT_TRUE(log.has_column(Channel::gyro_x));
  EXPECT_TRUE(log.has_column(Channel::mag_y));
  EXPECT_TRUE(log.has_column(Channel::encoder));
  EXPECT_FALSE(log.has_column(Channel::acc_y));
  EXPECT_TRUE(log.unknown_columns().empty());
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::end);
  ASSERT_EQ(r.rows.size(), 1u);
  const LogRow& row = r.rows[0];
  EXPECT_EQ(row.t_s, 0.25);
  EXPECT_EQ(row[Channel::gyro_x], 150.0);
  EXPECT_EQ(row[Channel::mag_y], 0.75);
  EXPECT_EQ(row[Channel::mag_z], -0.5);
  EXPECT_EQ(row[Channel::encoder], 3.0);
  EXPECT_FALSE(row.has(Channel::acc_y));
}

TEST_F(SensorLogTest, EveryContractColumnIsKnown) {
  std::string header = "t";
  std::string cells = "0";
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    header += "," + std::string(channel_name(static_cast<Channel>(i)));
    cells += "," + std::to_string(i + 1);
  }
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("all.csv", header + "\n" + cells + "\n")));
  EXPECT_TRUE(log.unknown_columns().empty());
  const LogRead r = read_log(log);
  ASSERT_EQ(r.rows.size(), 1u);
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    const auto c = static_cast<Channel>(i);
    EXPECT_TRUE(r.rows[0].has(c)) << channel_name(c);
    EXPECT_EQ(r.rows[0][c], static_cast<double>(i + 1)) << channel_name(c);
  }
}

TEST_F(SensorLogTest, EmptyCellsForMultiRateSensors) {
  const std::string text =
      "t,gyro_x,mag_y,mag_z\n"
      "0,1,0.5,0.25\n"
      "0.001,2,,\n"
      "0.0015,,0.75,-0.25\n"
      "0.002,3,,\n";
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("mr.csv", text)));
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::end);
  ASSERT_EQ(r.rows.size(), 4u);
  EXPECT_TRUE(r.rows[0].has(Channel::gyro_x) && r.rows[0].has(Channel::mag_y));
  EXPECT_TRUE(r.rows[1].has(Channel::gyro_x));
  EXPECT_FALSE(r.rows[1].has(Channel::mag_y));
  EXPECT_FALSE(r.rows[1].has(Channel::mag_z));
  EXPECT_FALSE(r.rows[2].has(Channel::gyro_x));
  EXPECT_EQ(r.rows[2][Channel::mag_z], -0.25);
  EXPECT_EQ(r.rows[3][Channel::gyro_x], 3.0);
  EXPECT_FALSE(r.rows[3].has(Channel::mag_z));
  EXPECT_EQ(log.rows_read(), 4u);
}

TEST_F(SensorLogTest, UnknownColumnsListedOnce) {
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("u.csv",
                              "t,temperature,gyro_x,Gyro_X,mag_y,comment\n"
                              "0,20,1,2,3,x\n1,21,1,2,3,y\n")));
  EXPECT_EQ(log.unknown_columns(), (std::vector<std::string>{"temperature", "Gyro_X", "comment"}));
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::end);  // unknown columns are not parsed
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[1][Channel::gyro_x], 1.0);
  EXPECT_EQ(log.unknown_columns().size(), 3u);  // reading rows adds nothing
}

TEST_F(SensorLogTest, DuplicateContractColumn) {
  SensorLogReader log;
  const auto e = log.open(write("d.csv", "t,mag_y,gyro_x,mag_y\n0,1,2,3\n"));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, Error::Kind::data);
  EXPECT_EQ(e->line, 1u);
  EXPECT_EQ(e->column, 4u);
}

TEST_F(SensorLogTest, MissingTimeColumn) {
  SensorLogReader log;
  const auto e = log.open(write("not.csv", "# c\ngyro_x,mag_y\n1,2\n"));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, Error::Kind::data);
  EXPECT_EQ(e->line, 2u);
  EXPECT_GE(e->column, 1u);

  SensorLogReader numbers;  // no header at all: the first line is data
  const auto e2 = numbers.open(write("nohdr.csv", "0,1\n0.001,2\n"));
  ASSERT_TRUE(e2);
  EXPECT_EQ(e2->kind, Error::Kind::data);
  EXPECT_EQ(e2->line, 1u);
}

TEST_F(SensorLogTest, HeaderButNoRows) {
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("h.csv", "t,gyro_x\n# nothing\n\n")));
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::error);
  EXPECT_TRUE(r.rows.empty());
  EXPECT_EQ(log.error().kind, Error::Kind::data);
  EXPECT_EQ(log.error().file, dir_.file("h.csv"));
  EXPECT_GE(log.error().line, 1u);
}

TEST_F(SensorLogTest, EncoderMustBeAnInteger) {
  SensorLogReader ok;
  ASSERT_FALSE(ok.open(write("e1.csv", "t,encoder\n0,0\n1,-3\n2,+17\n3,\n")));
  const LogRead r = read_log(ok);
  EXPECT_EQ(r.last, ReadStatus::end) << ok.error().to_string();
  ASSERT_EQ(r.rows.size(), 4u);
  EXPECT_EQ(r.rows[1][Channel::encoder], -3.0);
  EXPECT_EQ(r.rows[2][Channel::encoder], 17.0);
  EXPECT_FALSE(r.rows[3].has(Channel::encoder));

  SensorLogReader bad;
  ASSERT_FALSE(bad.open(write("e2.csv", "t,gyro_x,encoder\n0,1,4\n# c\n1,1,4.5\n")));
  const LogRead rb = read_log(bad);
  EXPECT_EQ(rb.last, ReadStatus::error);
  EXPECT_EQ(rb.rows.size(), 1u);
  EXPECT_EQ(bad.error().kind, Error::Kind::data);
  EXPECT_EQ(bad.error().line, 4u);
  EXPECT_EQ(bad.error().column, 3u);
  EXPECT_EQ(bad.error().column_name, "encoder");
}

TEST_F(SensorLogTest, IrregularIncreasingTimeIsFine) {
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("t.csv", "t,gyro_x\n-1,1\n0,1\n1e-9,1\n0.5,1\n100,1\n")));
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::end) << log.error().to_string();
  ASSERT_EQ(r.rows.size(), 5u);
  EXPECT_EQ(r.rows[2].t_s, 1e-9);
}

TEST_F(SensorLogTest, TimeMustStrictlyIncrease) {
  for (const std::string_view second : {"0.001", "0.0005", "0.00100", "1e-3"}) {
    SensorLogReader log;
    ASSERT_FALSE(log.open(
        write("t.csv", "t,gyro_x\n0,1\n# c\n\n0.001,1\n" + std::string(second) + ",1\n2,1\n")));
    const LogRead r = read_log(log);
    EXPECT_EQ(r.last, ReadStatus::error) << second;
    EXPECT_EQ(r.rows.size(), 2u) << second;
    const Error& e = log.error();
    EXPECT_EQ(e.kind, Error::Kind::data);
    EXPECT_EQ(e.line, 6u) << second;
    EXPECT_EQ(e.column, 1u);
    EXPECT_EQ(e.column_name, "t");
  }
}

TEST_F(SensorLogTest, TimeStampsInMessagesAreNotRoundedAway) {
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("t.csv", "t,gyro_x\n2e-7,1\n1e-7,1\n")));
  ASSERT_EQ(read_log(log).last, ReadStatus::error);
  // With 6 fixed decimals both would read "0.000000".
  EXPECT_NE(log.error().message.find("1e-07"), std::string::npos) << log.error().message;
  EXPECT_NE(log.error().message.find("2e-07"), std::string::npos) << log.error().message;
}

TEST_F(SensorLogTest, EmptyTimeCell) {
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("t.csv", "gyro_x,t\n1,0\n1, \n")));
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::error);
  EXPECT_EQ(log.error().line, 3u);
  EXPECT_EQ(log.error().column, 2u);
  EXPECT_EQ(log.error().column_name, "t");
}

TEST_F(SensorLogTest, BadNumberInAKnownColumn) {
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("b.csv", "t,gyro_x,mag_y\n0,1,2\n1,1,nan\n")));
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::error);
  EXPECT_EQ(log.error().line, 3u);
  EXPECT_EQ(log.error().column, 3u);
  EXPECT_EQ(log.error().column_name, "mag_y");
}

TEST_F(SensorLogTest, CrLfBomAndCommentsTogether) {
  const std::string text =
      "\xEF\xBB\xBF# logger v2\r\n"
      "\r\n"
      "gyro_x,t,extra\r\n"
      "150.5,0,a\r\n"
      "# pause\r\n"
      ",0.001,b\r\n"
      "151,0.002,c";
  SensorLogReader log;
  ASSERT_FALSE(log.open(write("w.csv", text)));
  EXPECT_EQ(log.unknown_columns(), std::vector<std::string>{"extra"});
  const LogRead r = read_log(log);
  EXPECT_EQ(r.last, ReadStatus::end) << log.error().to_string();
  ASSERT_EQ(r.rows.size(), 3u);
  EXPECT_EQ(r.rows[0][Channel::gyro_x], 150.5);
  EXPECT_FALSE(r.rows[1].has(Channel::gyro_x));
  EXPECT_EQ(r.rows[2].t_s, 0.002);
  EXPECT_EQ(r.rows[2][Channel::gyro_x], 151.0);
  EXPECT_EQ(log.line(), 7u);
}

}  // namespace
}  // namespace spinroll::io
