// velest-import's CSV path: a team's files in their own units become frames of
// velest's DBC that the app's decode + SensorFrontend turn back into the same
// values; every malformed input is an error naming file and line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <tuple>

#include "import_test_util.hpp"
#include "velest/app/frontend.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/estimation/zoh.hpp"

namespace {

namespace vi = velest::import;
using testing::HasSubstr;
using vi::testing::error_of;
using vi::testing::Scratch;

constexpr const char* kMapping = R"(
[csv]
time_column = "t_ms"
time_unit = "ms"
t0_unix_s = 1780000000.0
max_gap_s = 0.1

[signals]
imu1_ax        = { column = "AccX",  unit = "g" }
imu1_ay        = { column = "AccY",  unit = "g", scale = -1 }   # the logger's y points right
imu1_yaw_rate  = { column = "GyroZ", unit = "deg/s" }
wheel_speed_fl = { column = "WheelFL", unit = "km/h" }
wheel_speed_rl = { column = "n_RL", unit = "rpm", at = "motor" }
steering_angle = { column = "Steer", unit = "deg" }

[reference]
vy = { column = "Vy", unit = "km/h" }
)";

// IMU at 200 Hz in one file, wheels + steering + reference at 100 Hz in another.
struct TwoFiles {
  Scratch dir{"two_files"};
  std::string mapping = dir.write("team.toml", kMapping);
  std::string imu, wheels;
  TwoFiles() {
    std::ostringstream a;
    a << "# logger v3\nt_ms,AccX,AccY,GyroZ\n";
    for (int k = 0; k < 40; ++k) {
      a << 5 * k << ",0.5,0.25,-10\n";
    }
    imu = dir.write("imu.csv", a.str());
    std::ostringstream c;
    c << "Steer,t_ms,WheelFL,n_RL,Vy,comment\n";
    for (int k = 0; k < 20; ++k) {
      c << "-3," << 10 * k + 1 << ",36,3000," << 0.1 * k << ",x\n";
    }
    wheels = dir.write("wheels.csv", c.str());
  }
};

TEST(ImportCsv, TwoFilesDecodeBackToTheSameValuesThroughTheAppsFrontend) {
  TwoFiles f;
  const auto car = vi::testing::reference_car();
  const auto m = vi::read_mapping(f.mapping);
  const vi::ImportedDrive d = vi::import_csv(m, car, {f.imu, f.wheels}, 200.0);
  // 40 IMU1 rows + 20 rows x (FL inverter, RL inverter, steering).
  EXPECT_EQ(d.frames.size(), 40U + 3U * 20U);
  EXPECT_EQ(d.t0_ns, 1780000000'000'000'000LL);
  for (std::size_t i = 1; i < d.frames.size(); ++i) {
    EXPECT_LE(d.frames[i - 1].t_ns, d.frames[i].t_ns);
  }
  velest::drivers::Decoder dec;
  velest::app::SensorFrontend fe{car};
  velest::estimation::ZeroOrderHold zoh;
  for (const auto& fr : d.frames) {
    const auto r = dec.decode(fr.frame);
    ASSERT_TRUE(r.ok()) << velest::drivers::to_string(r.status);
    (void)fe.push(r.message, fr.t_ns, zoh);
  }
  velest::nn::SignalFrame s{};
  velest::app::fill_signals(zoh.tick(d.end_ns), s);
  using velest::nn::index;
  using velest::nn::Signal;
  EXPECT_NEAR(s[index(Signal::imu1_ax)], 0.5 * 9.80665, 0.001);
  EXPECT_NEAR(s[index(Signal::imu1_ay)], -0.25 * 9.80665, 0.001);
  EXPECT_NEAR(s[index(Signal::imu1_yaw_rate)], -10.0 * std::numbers::pi / 180.0, 0.0001);
  // km/h at the rolling radius -> rad/s; one motor rpm is 2 pi / 60 / 14 = 0.0075 rad/s at the wheel.
  EXPECT_NEAR(s[index(Signal::wheel_speed_fl)], 10.0 / car.geometry.wheel_radius_m[0], 0.004);
  EXPECT_NEAR(s[index(Signal::wheel_speed_rl)], 3000.0 * std::numbers::pi / 30.0 / car.gear_ratio, 0.004);
  EXPECT_NEAR(s[index(Signal::steering_angle)], -3.0 * std::numbers::pi / 180.0, 0.0001);
  EXPECT_TRUE(std::isnan(s[index(Signal::imu2_ax)]));  // never mapped: never reported
  // Unmapped signals of a mapped frame (the torques) are not claimed.
  EXPECT_EQ(d.signals.size(), 6U);
  // The reference: zero-order hold onto the 200 Hz grid from t0 (= the first IMU row).
  ASSERT_EQ(d.reference.size(), 1U);
  const auto& vy = d.reference_grid[0];
  EXPECT_TRUE(std::isnan(vy[0]));        // t = 0 ms: the first Vy row is at 1 ms
  EXPECT_NEAR(vy[1], 0.0, 1e-12);        // 5 ms
  EXPECT_NEAR(vy[3], 0.1 / 3.6, 1e-12);  // 15 ms holds the 11 ms row
  EXPECT_NEAR(vy.back(), 1.9 / 3.6, 1e-12);
}

TEST(ImportCsv, WheelConversionsInvertTheFrontend) {
  const auto car = vi::testing::reference_car();
  for (const double omega : {-5.0, 0.0, 12.345, 80.0}) {
    const velest::drivers::Inverter inv{2, static_cast<float>(vi::wheel_rad_s_to_motor_rpm(car, omega)),
                                        static_cast<float>(vi::wheel_nm_to_motor_nm(car, 140.0))};
    velest::app::SensorFrontend fe{car};
    velest::estimation::ZeroOrderHold zoh;
    (void)fe.push(inv, 1000, zoh);
    const auto& w = zoh.tick(1000).wheel[2];
    EXPECT_NEAR(w.value.omega_rad_s, omega, 1e-5);
    EXPECT_NEAR(w.value.torque_nm, 140.0, 1e-4);
  }
}

TEST(ImportCsv, EachFileMayNameItsOwnTimeColumn) {
  Scratch dir{"time_columns"};
  const auto m = vi::parse_mapping(
      "[csv]\ntime_column = [\"t_imu\", \"t_steer\"]\n[signals]\n"
      "imu1_ax = { column = \"ax\", unit = \"m/s^2\" }\nimu1_ay = { column = \"ay\", unit = \"m/s^2\" }\n"
      "imu1_yaw_rate = { column = \"r\", unit = \"rad/s\" }\nsteering_angle = { column = \"d\", unit = \"rad\" }\n",
      "m.toml");
  const auto car = vi::testing::reference_car();
  const std::string imu = dir.write("imu.csv", "t_imu,ax,ay,r\n0,1,2,0.1\n0.005,1,2,0.1\n");
  const std::string steer = dir.write("steer.csv", "d,t_steer\n0.01,0.002\n");
  const auto d = vi::import_csv(m, car, {imu, steer}, 200.0);
  ASSERT_EQ(d.frames.size(), 3U);
  EXPECT_EQ(d.frames[1].t_ns - d.frames[0].t_ns, 2'000'000);  // merged in time order
  const std::string other = dir.write("other.csv", "time,d\n0,0\n");
  EXPECT_THAT(error_of([&] {
                (void)vi::import_csv(m, car, {imu, other}, 200.0);
              }),
              HasSubstr(other + ":1: no time column \"t_imu\" or \"t_steer\""));
}

TEST(ImportCsv, FixedRateRows) {
  Scratch dir{"fixed_rate"};
  const auto m = vi::parse_mapping(
      "[csv]\nrate_hz = 100\n[signals]\nsteering_angle = { column = \"S\", unit = \"rad\" }\n", "m.toml");
  // With a spreadsheet's UTF-8 byte order mark and CRLF line ends.
  const auto d = vi::import_csv(m, vi::testing::reference_car(),
                                {dir.write("a.csv", "\xEF\xBB\xBFS\r\n0.1\r\n0.2\r\n0.3\r\n")}, 100.0);
  ASSERT_EQ(d.frames.size(), 3U);
  EXPECT_EQ(d.frames[2].t_ns - d.frames[0].t_ns, 20'000'000);
}

// ---------------------------------------------------------------------------------------------- errors
struct OneFile {
  Scratch dir{"errors"};
  const velest::app::CarConfig car = vi::testing::reference_car();
  std::string import(const std::string& csv, const std::string& csv_head = "[csv]\ntime_column = \"t\"\n") {
    const auto m = vi::parse_mapping(csv_head +
                                         "[signals]\nimu1_ax = { column = \"ax\", unit = \"g\" }\n"
                                         "imu1_ay = { column = \"ay\", unit = \"g\" }\n"
                                         "steering_angle = { column = \"d\", unit = \"deg\" }\n",
                                     "m.toml");
    const std::string path = dir.write("log.csv", csv);
    return error_of([&] { (void)vi::import_csv(m, car, {path}, 200.0); });
  }
  std::string file() const { return dir.path("log.csv"); }
};

TEST(ImportCsvErrors, MissingColumnNamesTheMappingLineAndTheFile) {
  OneFile f;
  const auto e = f.import("t,ax,d\n0,0,0\n");
  EXPECT_THAT(e, HasSubstr("m.toml:5: column \"ay\" (imu1_ay) is missing from the header of " + f.file()));
}

// Each malformed log is refused with its file, its line and what is wrong there.
struct BadCsv {
  const char* what;
  const char* csv;
  const char* error;  ///< what the message has after the file's path
};
constexpr BadCsv kBadCsvs[] = {
    {"no time column", "time,ax,ay,d\n0,0,0,0\n", ":1: no time column \"t\""},
    {"a cell that is not a number", "t,ax,ay,d\n0,0,0,0\n0.005,0,abc,0\n",
     ":3: column \"ay\" (imu1_ay): \"abc\" is not a finite number"},
    {"an empty cell is a missing value, not a zero", "t,ax,ay,d\n0,0,0,0\n0.005,0,,0\n",
     ":3: column \"ay\" (imu1_ay): missing value"},
    {"NaN is a missing value", "t,ax,ay,d\n0,0,0,0\n0.005,0,NaN,0\n", ":3: column \"ay\" (imu1_ay): missing value"},
    {"a gap between rows", "t,ax,ay,d\n0,0,0,0\n0.005,0,0,0\n# paused\n0.405,0,0,0\n",
     ":5: gap of 0.400 s after line 3"},
    {"time going back", "t,ax,ay,d\n0,0,0,0\n0.010,0,0,0\n0.005,0,0,0\n",
     ":4: time 0.005000 s is not after the previous row's 0.010000 s (line 3)"},
    {"time standing still", "t,ax,ay,d\n0,0,0,0\n0,0,0,0\n", ":3: time 0.000000 s is not after"},
    {"a ragged row", "t,ax,ay,d\n0,0,0,0\n0.005,0,0\n", ":3: 3 fields, the header (line 1) has 4"},
    {"a value outside the DBC's range, not clamped", "t,ax,ay,d\n0,7,0,0\n",
     ":2: column \"ax\" (imu1_ax) = 68.6465 in velest units"},
};

TEST(ImportCsvErrors, EachMalformedLogNamesItsFileLineAndFault) {
  for (const BadCsv& c : kBadCsvs) {
    SCOPED_TRACE(c.what);
    OneFile f;
    EXPECT_THAT(f.import(c.csv), HasSubstr(f.file() + c.error));
  }
}

TEST(ImportCsvErrors, ValueOutsideTheDbcRangeNamesTheDbcSignal) {
  OneFile f;
  EXPECT_THAT(f.import("t,ax,ay,d\n0,7,0,0\n"), HasSubstr("outside the range of IMU1.ax_mps2 in drivers/velest.dbc"));
}

// A car with one IMU at the CG: its columns feed IMU1 and IMU2 both, and the
// import decodes back to the same readings on both.
TEST(ImportCsv, OneColumnFeedsTwoSignals) {
  Scratch dir{"one_column_two_signals"};
  const auto car = vi::testing::reference_car();
  const auto m = vi::parse_mapping(
      "[csv]\ntime_column = \"t\"\n[signals]\n"
      "imu1_ax = { column = \"ax\", unit = \"g\" }\nimu1_ay = { column = \"ay\", unit = \"g\" }\n"
      "imu1_yaw_rate = { column = \"r\", unit = \"deg/s\" }\n"
      "imu2_ax = { column = \"ax\", unit = \"g\" }\nimu2_ay = { column = \"ay\", unit = \"g\" }\n"
      "imu2_yaw_rate = { column = \"r\", unit = \"deg/s\" }\n",
      "m.toml");
  std::string csv = "t,ax,ay,r\n";
  for (int k = 0; k < 10; ++k) {
    csv += std::to_string(0.01 * k) + ",0.5,-0.25,12\n";
  }
  const vi::ImportedDrive d = vi::import_csv(m, car, {dir.write("log.csv", csv)}, 200.0);
  EXPECT_EQ(d.frames.size(), 20U);  // IMU1 and IMU2 each row
  velest::drivers::Decoder dec;
  velest::app::SensorFrontend fe{car};
  velest::estimation::ZeroOrderHold zoh;
  for (const auto& fr : d.frames) {
    const auto r = dec.decode(fr.frame);
    ASSERT_TRUE(r.ok()) << velest::drivers::to_string(r.status);
    (void)fe.push(r.message, fr.t_ns, zoh);
  }
  velest::nn::SignalFrame s{};
  velest::app::fill_signals(zoh.tick(d.end_ns), s);
  using velest::nn::index;
  using velest::nn::Signal;
  for (const auto& [ax, ay, r] : {std::tuple{Signal::imu1_ax, Signal::imu1_ay, Signal::imu1_yaw_rate},
                                  std::tuple{Signal::imu2_ax, Signal::imu2_ay, Signal::imu2_yaw_rate}}) {
    EXPECT_NEAR(s[index(ax)], 0.5 * 9.80665, 0.005);
    EXPECT_NEAR(s[index(ay)], -0.25 * 9.80665, 0.005);
    EXPECT_NEAR(s[index(r)], 12.0 * std::numbers::pi / 180.0, 0.001);
  }
}

TEST(ImportCsvErrors, NoSampleModeStillRefusesHalfASampleAndSensorGaps) {
  OneFile f;
  const std::string head = "[csv]\ntime_column = \"t\"\nempty_cells = \"no_sample\"\n";
  // Steering every row, IMU1 only sometimes: fine while it keeps reporting.
  EXPECT_EQ(f.import("t,ax,ay,d\n0,0,0,0\n0.005,,,0\n0.010,0,0,0\n", head), "");
  EXPECT_THAT(f.import("t,ax,ay,d\n0,0,0,0\n0.005,0,,0\n", head),
              HasSubstr(":3: IMU1: column \"ay\" (imu1_ay) is empty while the sensor's other columns"));
  std::string csv = "t,ax,ay,d\n0,0,0,0\n";
  for (int k = 1; k <= 30; ++k) {
    csv += std::to_string(0.005 * k) + ",,,0\n";
  }
  csv += "0.155,0,0,0\n";
  EXPECT_THAT(f.import(csv, head), HasSubstr(":33: IMU1 (\"ax\", \"ay\"): no sample for 0.155 s since line 2"));
}

TEST(ImportCsvErrors, OneSensorsColumnsMustBeInOneFile) {
  TwoFiles f;
  const auto car = vi::testing::reference_car();
  const auto m = vi::parse_mapping(
      "[csv]\ntime_column = \"t_ms\"\ntime_unit = \"ms\"\n[signals]\n"
      "imu1_ax = { column = \"AccX\", unit = \"g\" }\nimu1_ay = { column = \"WheelFL\", unit = \"g\" }\n",
      "m.toml");
  EXPECT_THAT(error_of([&] {
                (void)vi::import_csv(m, car, {f.imu, f.wheels}, 200.0);
              }),
              HasSubstr("m.toml:6: column \"WheelFL\" (imu1_ay) is in " + f.wheels +
                        " but the other columns of IMU1 are in " + f.imu));
  const auto m2 = vi::parse_mapping(
      "[csv]\ntime_column = \"t_ms\"\ntime_unit = \"ms\"\n[signals]\nimu1_ax = { column = \"AccX\", unit = \"g\" }\n",
      "m2.toml");
  EXPECT_THAT(error_of([&] {
                (void)vi::import_csv(m2, car, {f.imu, f.imu}, 200.0);
              }),
              HasSubstr("m2.toml:5: column \"AccX\" (imu1_ax) is in both"));
}

}  // namespace

// velest-can-2.0: a road car's drive from standstill to 100 m/s (360 km/h)
// imports with the default car file (velest-can-1.0 refused wheel speeds above
// 34.6 m/s, and the velocity sensors above 60 m/s), and decodes back through
// the app's frontend within half the low-speed resolution of velest-can-1.0:
// 1 motor rpm (0.0017 m/s at the wheel) and 0.002 m/s.
TEST(ImportCsv, ADriveTo100MetresPerSecondRoundTripsAtTheLowSpeedResolution) {
  Scratch dir{"to_100_mps"};
  const auto car = vi::testing::reference_car();
  const auto m = vi::parse_mapping(
      "[csv]\ntime_column = \"t\"\n[signals]\n"
      "wheel_speed_fl = { column = \"w\", unit = \"km/h\" }\nwheel_speed_fr = { column = \"w\", unit = \"km/h\" }\n"
      "wheel_speed_rl = { column = \"w\", unit = \"km/h\" }\nwheel_speed_rr = { column = \"w\", unit = \"km/h\" }\n"
      "[reference_sensors]\noptical_vx = { column = \"v\", unit = \"m/s\" }\n"
      "optical_vy = { column = \"vy\", unit = \"m/s\" }\n"
      "gnss_vx = { column = \"v\", unit = \"m/s\" }\ngnss_vy = { column = \"vy\", unit = \"m/s\" }\n",
      "m.toml");
  std::vector<double> v;  // 1 mm/s steps to 2 m/s, then 0.1 m/s steps to 100 m/s
  for (int k = 0; k <= 2000; ++k) {
    v.push_back(0.001 * k);
  }
  for (int k = 21; k <= 1000; ++k) {
    v.push_back(0.1 * k);
  }
  std::ostringstream csv;
  csv.precision(10);
  csv << "t,w,v,vy\n";
  for (std::size_t k = 0; k < v.size(); ++k) {
    csv << 0.01 * static_cast<double>(k) << ',' << v[k] * 3.6 << ',' << v[k] << ',' << -0.02 * v[k] << '\n';
  }
  const vi::ImportedDrive d = vi::import_csv(m, car, {dir.write("log.csv", csv.str())}, 100.0);
  velest::drivers::Decoder dec;
  velest::app::SensorFrontend fe{car};
  velest::estimation::ZeroOrderHold zoh;
  std::size_t k = 0;
  double worst_wheel = 0.0;
  double worst_vx = 0.0;
  for (std::size_t i = 0; i < d.frames.size(); ++i) {
    const auto r = dec.decode(d.frames[i].frame);
    ASSERT_TRUE(r.ok()) << velest::drivers::to_string(r.status);
    (void)fe.push(r.message, d.frames[i].t_ns, zoh);
    if (i + 1 < d.frames.size() && d.frames[i + 1].t_ns == d.frames[i].t_ns) {
      continue;  // the row's other frames
    }
    const auto& f = zoh.tick(d.frames[i].t_ns);
    ASSERT_LT(k, v.size());
    for (std::size_t w = 0; w < velest::estimation::kNumWheels; ++w) {
      worst_wheel =
          std::max(worst_wheel, std::abs(f.wheel[w].value.omega_rad_s * car.geometry.wheel_radius_m[w] - v[k]));
    }
    for (const auto& h : f.velocity) {
      worst_vx = std::max(worst_vx, std::abs(h.value.vx_m_s - v[k]));
      EXPECT_NEAR(h.value.vy_m_s, -0.02 * v[k], 0.0011) << v[k];
    }
    ++k;
  }
  EXPECT_EQ(k, v.size());
  const double rpm_at_wheel_m_s = 2.0 * std::numbers::pi / 60.0 / car.gear_ratio * car.geometry.wheel_radius_m[0];
  EXPECT_LE(worst_wheel, 0.5 * rpm_at_wheel_m_s + 1e-5);
  EXPECT_LE(worst_vx, 0.001 + 1e-4);
}
