// The committed samples of `spinroll import` (samples/import/, docs/import.md): the
// generator here writes them (SPINROLL_WRITE_SAMPLES=1) and checks them byte for byte, and
// each imports with its map as the motion it records.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <utility>

#include "import/import_helpers.hpp"

namespace spinroll::test::import {
namespace {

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
        << name << " differs from its generator (tests/import/test_samples.cpp); regenerate with "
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
}  // namespace spinroll::test::import
