// Run-time DBC + mapping loading: velest.dbc parsed at run time equals the
// generated tables (the DBC-consistency test in C++); a foreign car's DBC with
// Motorola signals, other units and IDs decodes through a mapping; every error
// names its line.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "test_paths.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/dbc_loader.hpp"

using namespace velest::drivers;

namespace {

std::string source_dir() { return velest::test::source_path("."); }

void expect_same_signal(const SignalLayout& a, const SignalLayout& b, const std::string& what) {
  EXPECT_EQ(a.present, b.present) << what;
  EXPECT_EQ(a.start_bit, b.start_bit) << what;
  EXPECT_EQ(a.length, b.length) << what;
  EXPECT_EQ(a.order, b.order) << what;
  EXPECT_EQ(a.is_signed, b.is_signed) << what;
  EXPECT_DOUBLE_EQ(a.factor, b.factor) << what;
  EXPECT_DOUBLE_EQ(a.offset, b.offset) << what;
  EXPECT_EQ(a.raw_min, b.raw_min) << what;
  EXPECT_EQ(a.raw_max, b.raw_max) << what;
}

// A different car: Motorola byte order, accelerations in g, a 29-bit inverter
// ID, no counters/CRC on some frames, other names.
constexpr const char* kTeamDbc = R"(VERSION "team-car 3"

NS_ :
	CM_
	BA_DEF_

BS_:

BU_: ECU IMU

BO_ 1280 CHASSIS_IMU: 8 IMU
 SG_ AccX : 7|16@0- (0.0001,0) [-3.2|3.2] "g" ECU
 SG_ AccY : 23|16@0- (0.0001,0) [-3.2|3.2] "g" ECU
 SG_ GyrZ : 39|16@0- (0.01,0) [-300|300] "deg/s" ECU
 SG_ Alive : 48|4@1+ (1,0) [0|15] "" ECU
 SG_ Crc : 56|8@1+ (1,0) [0|255] "" ECU

BO_ 2566844416 INV_RL_STATUS: 8 ECU
 SG_ n_actual : 0|16@1- (0.5,0) [-16000|16000] "rpm" ECU
 SG_ torque : 16|16@1- (0.1,-100) [-50|50] "Nm" ECU
 SG_ mode M : 40|4@1+ (1,0) [0|15] "" ECU

BO_ 300 STEER: 4 ECU
 SG_ angle_deg : 0|16@1- (0.01,0) [-45|45] "deg" ECU

CM_ BO_ 1280 "Chassis IMU;
 a comment over two lines";
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 10000;
BA_ "GenMsgCycleTime" BO_ 1280 4;
BA_ "GenMsgCycleTime" BO_ 300 10;
)";

constexpr const char* kTeamMap = R"(# team-car 3 -> velest
Imu1.ax_mps2 = CHASSIS_IMU.AccX * 9.80665
Imu1.ay_mps2 = CHASSIS_IMU.AccY * 9.80665
Imu1.yaw_rate_radps = CHASSIS_IMU.GyrZ * 0.017453292519943295
Imu1.counter = CHASSIS_IMU.Alive
Imu1.crc = CHASSIS_IMU.Crc
Inverter[2].motor_speed_rpm = INV_RL_STATUS.n_actual
Inverter[2].motor_torque_nm = INV_RL_STATUS.torque   # trailing comment
Steering.road_wheel_angle_rad = STEER.angle_deg * 0.017453292519943295 + 0.001
)";

}  // namespace

TEST(DbcLoader, VelestDbcAtRunTimeEqualsTheGeneratedTables) {
  CanLayout l;
  LayoutLoadError err;
  const std::string dbc = source_dir() + "/drivers/velest.dbc";
  ASSERT_TRUE(load_can_layout_files(dbc.c_str(), nullptr, l, err)) << err.line << ": " << err.text();
  const CanLayout& g = default_layout();
  ASSERT_EQ(l.message_count, g.message_count);
  for (std::size_t i = 0; i < g.message_count; ++i) {
    const MessageLayout& a = l.messages[i];
    const MessageLayout& b = g.messages[i];
    const std::string name{name_view(b.name)};
    EXPECT_EQ(name_view(a.name), name_view(b.name));
    EXPECT_EQ(a.id, b.id) << name;
    EXPECT_EQ(a.kind, b.kind) << name;
    EXPECT_EQ(a.instance, b.instance) << name;
    EXPECT_EQ(a.dlc, b.dlc) << name;
    EXPECT_EQ(a.cycle_ms, b.cycle_ms) << name;
    EXPECT_EQ(a.signal_count, b.signal_count) << name;
    expect_same_signal(a.counter, b.counter, name + ".counter");
    expect_same_signal(a.crc, b.crc, name + ".crc");
    for (std::size_t s = 0; s < kMaxSignals; ++s) {
      expect_same_signal(a.signals[s], b.signals[s], name + "." + std::to_string(s));
    }
  }
}

TEST(DbcLoader, ForeignCarThroughAMapping) {
  CanLayout l;
  LayoutLoadError err;
  ASSERT_TRUE(load_can_layout(kTeamDbc, kTeamMap, l, err)) << err.line << ": " << err.text();
  ASSERT_EQ(l.message_count, 3);
  EXPECT_EQ(l.messages[0].id, 300U);  // sorted
  const int inv = l.index_of(MessageKind::kInverter, 2);
  ASSERT_GE(inv, 0);
  EXPECT_EQ(l.messages[std::size_t(inv)].id, (2566844416U & CanFrame::kEffMask) | CanFrame::kEffFlag);
  EXPECT_EQ(l.index_of(MessageKind::kInverter, 0), -1);

  // the team's IMU frame, built by hand in Motorola order: 1 g, -0.5 g, 90 deg/s
  CanFrame f{};
  f.id = 1280;
  f.len = 8;
  f.data[0] = 0x27;  // 10000 = 0x2710
  f.data[1] = 0x10;
  f.data[2] = 0xEC;  // -5000 = 0xEC78
  f.data[3] = 0x78;
  f.data[4] = 0x23;  // 9000 = 0x2328
  f.data[5] = 0x28;
  f.data[6] = 0x05;  // Alive 5
  f.data[7] = frame_crc(1280, f.data, 8, 7);
  Decoder dec{l};
  DecodeResult r = dec.decode(f);
  ASSERT_TRUE(r.ok()) << to_string(r.status);
  const Imu1* imu = r.get<Imu1>();
  ASSERT_NE(imu, nullptr);
  EXPECT_NEAR(imu->ax_mps2, 9.80665F, 1e-4F);
  EXPECT_NEAR(imu->ay_mps2, -4.903325F, 1e-4F);
  EXPECT_NEAR(imu->yaw_rate_radps, 1.5707963F, 1e-5F);
  EXPECT_EQ(r.counter, 5);
  f.data[7] ^= 0xFF;
  EXPECT_EQ(dec.decode(f).status, DecodeStatus::kBadChecksum);

  // the encoder speaks the same layout
  Encoder enc{l};
  const CanFrame e = enc.encode(Steering{.road_wheel_angle_rad = 0.2F});
  EXPECT_EQ(e.id, 300U);
  EXPECT_EQ(e.len, 4);
  r = dec.decode(e);  // no counter, no CRC on this frame
  ASSERT_TRUE(r.ok()) << to_string(r.status);
  EXPECT_NEAR(r.get<Steering>()->road_wheel_angle_rad, 0.2F, 0.0002F);

  CanFrame w{};
  w.id = l.messages[std::size_t(inv)].id;
  w.len = 8;
  w.data[0] = 0x40;  // n_actual 8000 * 0.5 = 4000 rpm (0x1F40)
  w.data[1] = 0x1F;
  w.data[2] = 0xE8;  // torque raw 1000: 1000 * 0.1 - 100 = 0 Nm (0x03E8)
  w.data[3] = 0x03;
  r = dec.decode(w);
  ASSERT_TRUE(r.ok()) << to_string(r.status);
  EXPECT_EQ(r.get<Inverter>()->instance, 2);
  EXPECT_FLOAT_EQ(r.get<Inverter>()->motor_speed_rpm, 4000.0F);
  EXPECT_NEAR(r.get<Inverter>()->motor_torque_nm, 0.0F, 1e-4F);
  w.data[2] = 0x00;  // torque raw 0 = -100 Nm, outside [-50|50]
  w.data[3] = 0x00;
  EXPECT_EQ(dec.decode(w).status, DecodeStatus::kOutOfRange);
}

TEST(DbcLoader, ErrorsNameTheirLine) {
  CanLayout l;
  const CanLayout before = l;
  LayoutLoadError err;
  auto fails_at = [&](const std::string& dbc, const std::string& map, LayoutLoadError::Where where, std::size_t line,
                      const std::string& needle) {
    EXPECT_FALSE(load_can_layout(dbc, map, l, err)) << map;
    EXPECT_EQ(err.where, where) << err.text();
    EXPECT_EQ(err.line, line) << err.text();
    EXPECT_NE(std::string(err.text()).find(needle), std::string::npos) << err.text();
  };
  const std::string dbc = kTeamDbc;
  fails_at(dbc, "Imu1.ax_mps2 = CHASSIS_IMU.AccX\nImu7.ax_mps2 = CHASSIS_IMU.AccX\n", LayoutLoadError::Where::kMapping,
           2, "not a velest message struct");
  fails_at(dbc, "\n\nImu1.ax = CHASSIS_IMU.AccX\n", LayoutLoadError::Where::kMapping, 3, "not a signal of Imu1");
  fails_at(dbc, "Imu1.ax_mps2 = CHASSIS_IMU.Nope\n", LayoutLoadError::Where::kMapping, 1, "has no signal 'Nope'");
  fails_at(dbc, "Imu1.ax_mps2 = NOPE.AccX\n", LayoutLoadError::Where::kMapping, 1, "no message 'NOPE'");
  fails_at(dbc, "Imu1.ax_mps2 = CHASSIS_IMU.AccX\nImu1.ax_mps2 = CHASSIS_IMU.AccY\n", LayoutLoadError::Where::kMapping,
           2, "mapped twice");
  fails_at(dbc, "Imu2.ax_mps2 = CHASSIS_IMU.AccX\nImu1.ay_mps2 = CHASSIS_IMU.AccY\n", LayoutLoadError::Where::kMapping,
           2, "already mapped");
  fails_at(dbc, "Inverter[4].motor_speed_rpm = INV_RL_STATUS.n_actual\n", LayoutLoadError::Where::kMapping, 1,
           "bad instance");
  fails_at(dbc, "Inverter[1].motor_speed_rpm = INV_RL_STATUS.mode\n", LayoutLoadError::Where::kMapping, 1,
           "multiplexed");
  fails_at(dbc, "Imu1.crc = CHASSIS_IMU.Alive\n", LayoutLoadError::Where::kMapping, 1, "one whole byte");
  fails_at(dbc, "Imu1.ax_mps2 = CHASSIS_IMU.AccX * 9.8 extra\n", LayoutLoadError::Where::kMapping, 1,
           "unexpected text");
  std::string bad = dbc;
  bad.replace(bad.find(" SG_ AccY : 23|16@0-"), 20, " SG_ AccY : 23|16@2-");
  fails_at(bad, kTeamMap, LayoutLoadError::Where::kDbc, 13, "byte order");
  bad = dbc;
  bad.replace(bad.find("BO_ 300 STEER: 4 ECU"), 20, "BO_ 300 STEER: 9 ECU");
  fails_at(bad, kTeamMap, LayoutLoadError::Where::kDbc, 23, "DLC must be 0..8");
  bad = dbc;
  bad.replace(bad.find(" SG_ angle_deg : 0|16"), 21, " SG_ angle_deg : 24|16");
  fails_at(bad, kTeamMap, LayoutLoadError::Where::kDbc, 24, "does not fit");
  fails_at(dbc + "CM_ \"never closed\n", kTeamMap, LayoutLoadError::Where::kDbc, 31, "unterminated");
  fails_at(dbc, "", LayoutLoadError::Where::kDbc, 0, "nothing mapped");
  EXPECT_EQ(l.message_count, before.message_count);  // unchanged on failure
  EXPECT_FALSE(load_can_layout_files("/nonexistent.dbc", nullptr, l, err));
  EXPECT_EQ(err.where, LayoutLoadError::Where::kFile);
}
