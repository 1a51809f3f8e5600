// Errors of `spinroll import` with their positions (docs/import.md): a raw CSV file's line,
// column and column name, a binary file's record and byte offset, the map's line.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "import/import_helpers.hpp"

namespace spinroll::test::import {
namespace {

// ---------------------------------------------------------------------------------------
// Errors with positions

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

TEST(ImportErrors, WhatItWouldWriteIsHeldToTheLogLimits) {
  // A map whose scale or tick rate makes values no log may hold (the other commands refuse
  // them): refused at the raw cell, with the log's limit named, and no log written.
  TempDir dir;
  std::string map = kCsvMap;
  map.replace(map.find("scale = 0.0174532925199432958"), 29, "scale = 1e4");
  Imported got = import_text(dir, map, "tick,gx,gz\n1,0,5\n2,0,6\n3,0,25000\n");
  ASSERT_TRUE(got.error);
  EXPECT_EQ(got.error->kind, io::Error::Kind::data);
  EXPECT_EQ(got.error->line, 4u);
  EXPECT_NE(got.error->message.find("limits.rate_rad_s"), std::string::npos) << got.error->message;
  map = kCsvMap;
  map.replace(map.find("tick_rate_hz = 1e6"), 18, "tick_rate_hz = 1e-300");
  got = import_text(dir, map, "tick,gx,gz\n1,0,5\n2,0,6\n");
  ASSERT_TRUE(got.error);
  EXPECT_NE(got.error->message.find("limits.time_s"), std::string::npos) << got.error->message;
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

}  // namespace
}  // namespace spinroll::test::import
