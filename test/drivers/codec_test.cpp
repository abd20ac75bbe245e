// Codecs of velest's CAN database: round trips of every signal at its limits,
// every decode error path with its per-frame counter, the layout's consistency
// with the DBC conventions, and zero allocations on the cyclic path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "velest/drivers/codec.hpp"
#include "velest/platform/alloc_counter.hpp"

using namespace velest::drivers;

namespace {

const CanLayout& L() { return default_layout(); }

const MessageLayout& row(MessageKind kind, std::uint8_t instance = 0) {
  const int i = L().index_of(kind, instance);
  EXPECT_GE(i, 0);
  return L().messages[static_cast<std::size_t>(i)];
}

double phys_min(const SignalLayout& s) { return s.physical(s.raw_min); }
double phys_max(const SignalLayout& s) { return s.physical(s.raw_max); }

// A frame for `kind` with a valid CRC whose raw bits of signal `sig` are `raw`.
CanFrame frame_with_raw(MessageKind kind, std::size_t sig, std::int64_t raw, std::uint8_t counter = 0) {
  const MessageLayout& m = row(kind);
  CanFrame f = encode_values(L(), kind, 0, SignalValues{}, counter);
  insert_raw(f.data, m.signals[sig], raw);
  insert_raw(f.data, m.crc, frame_crc(f.arbitration_id(), f.data, m.dlc, 7));
  return f;
}

}  // namespace

TEST(Crc8, J1850CheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc8_j1850(reinterpret_cast<const std::uint8_t*>(s), 9), 0x4B);  // the catalogue check value
  EXPECT_EQ(crc8_j1850(nullptr, 0), 0x00);
}

// The frame CRC is the DBC's: CRC-8/J1850 over ID low byte, ID high byte, then the payload's bytes
// but the CRC byte, for every length and CRC position.
TEST(Crc8, FrameCrcIsJ1850OverTheIdAndThePayloadButTheCrcByte) {
  std::uint32_t seed = 7;
  const auto next = [&seed] {
    seed = seed * 1664525U + 1013904223U;
    return static_cast<std::uint8_t>(seed >> 24U);
  };
  for (int trial = 0; trial < 200; ++trial) {
    const std::uint32_t id = (static_cast<std::uint32_t>(next()) << 3U | next()) & 0x7FFU;
    std::array<std::uint8_t, 8> data{};
    for (auto& b : data) {
      b = next();
    }
    for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) {
      for (std::uint8_t crc_byte = 0; crc_byte < 9; ++crc_byte) {  // 8: no CRC byte in the payload
        std::array<std::uint8_t, 10> bytes{static_cast<std::uint8_t>(id & 0xFFU), static_cast<std::uint8_t>(id >> 8U)};
        std::size_t n = 2;
        for (std::size_t i = 0; i < dlc; ++i) {
          if (i != crc_byte) {
            bytes[n++] = data[i];
          }
        }
        ASSERT_EQ(frame_crc(id, data, dlc, crc_byte), crc8_j1850(bytes.data(), n))
            << "id " << id << " dlc " << int{dlc} << " crc byte " << int{crc_byte};
      }
    }
  }
}

TEST(Bits, IntelAndMotorolaExtraction) {
  const std::array<std::uint8_t, 8> d{0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC, 0xDE, 0xF0};
  SignalLayout intel{0, 0xFFFF, 1, 0, 8, 16, ByteOrder::kIntel, false, true};
  EXPECT_EQ(extract_raw(d, intel), 0x5634);
  SignalLayout moto{0, 0xFFFF, 1, 0, 7, 16, ByteOrder::kMotorola, false, true};
  EXPECT_EQ(extract_raw(d, moto), 0x1234);
  SignalLayout moto12{0, 0xFFF, 1, 0, 3, 12, ByteOrder::kMotorola, false, true};
  EXPECT_EQ(extract_raw(d, moto12), 0x234);
  SignalLayout sgn{-8, 7, 1, 0, 60, 4, ByteOrder::kIntel, true, true};
  EXPECT_EQ(extract_raw(d, sgn), -1);  // 0xF sign-extended
  SignalLayout all{0, 0, 1, 0, 0, 64, ByteOrder::kIntel, false, true};
  EXPECT_EQ(static_cast<std::uint64_t>(extract_raw(d, all)), 0xF0DEBC9A78563412ULL);

  for (const SignalLayout& s : {intel, moto, moto12, sgn}) {
    std::array<std::uint8_t, 8> w = d;
    insert_raw(w, s, 5);
    EXPECT_EQ(extract_raw(w, s), 5);
    // only the signal's bits changed
    std::array<std::uint8_t, 8> back = w;
    insert_raw(back, s, extract_raw(d, s));
    EXPECT_EQ(back, d);
  }
}

TEST(Layout, FollowsTheDatabaseConventions) {
  std::set<std::uint32_t> ids;
  for (std::size_t i = 0; i < L().message_count; ++i) {
    const MessageLayout& m = L().messages[i];
    SCOPED_TRACE(std::string(name_view(m.name)));
    if (i > 0) {
      EXPECT_LT(L().messages[i - 1].id, m.id) << "sorted by id";
    }
    ids.insert(m.id);
    EXPECT_EQ(m.dlc, 8);
    EXPECT_FALSE(m.id & CanFrame::kEffFlag);
    ASSERT_TRUE(m.counter.present);
    ASSERT_TRUE(m.crc.present);
    EXPECT_EQ(m.counter.start_bit, 52);
    EXPECT_EQ(m.counter.length, 4);
    EXPECT_EQ(m.crc.start_bit, 56);
    EXPECT_EQ(m.crc.length, 8);
    EXPECT_EQ(m.signal_count, signal_count(m.kind));
    // no two signals share a bit
    std::uint64_t used = 0;
    auto claim = [&](const SignalLayout& s) {
      ASSERT_LE(s.start_bit + s.length, 64);
      const std::uint64_t mask = (s.length == 64 ? ~0ULL : ((1ULL << s.length) - 1)) << s.start_bit;
      EXPECT_EQ(used & mask, 0U) << "overlap at bit " << int(s.start_bit);
      used |= mask;
      EXPECT_LE(s.raw_min, s.raw_max);
    };
    claim(m.counter);
    claim(m.crc);
    for (std::size_t s = 0; s < m.signal_count; ++s) {
      claim(m.signals[s]);
    }
    // ID plan
    const bool sensor = m.id >= 0x100 && m.id <= 0x1FF;
    const bool reference = m.id >= 0x300 && m.id <= 0x3FF;
    const bool output = m.id >= 0x400 && m.id <= 0x4FF;
    EXPECT_TRUE(sensor || reference || output);
  }
  EXPECT_EQ(ids.size(), L().message_count);
}

TEST(Layout, RatesAreThePapersRates) {
  EXPECT_EQ(row(MessageKind::kImu1).cycle_ms, 5);  // 200 Hz
  EXPECT_EQ(row(MessageKind::kImu2).cycle_ms, 8);  // 125 Hz
  for (std::uint8_t w = 0; w < 4; ++w) {
    EXPECT_EQ(row(MessageKind::kInverter, w).cycle_ms, 10);  // 100 Hz
  }
  EXPECT_EQ(row(MessageKind::kSteering).cycle_ms, 5);
  EXPECT_EQ(row(MessageKind::kOpticalVelocity).cycle_ms, 10);
  EXPECT_EQ(row(MessageKind::kGnssVelocity).cycle_ms, 50);
  EXPECT_EQ(row(MessageKind::kEstimateVelocity).cycle_ms, 5);
  EXPECT_EQ(row(MessageKind::kDiagTiming).cycle_ms, 100);
  EXPECT_EQ(Imu1::kCycleMs, 5U);
  EXPECT_EQ(Inverter::kIds[3], row(MessageKind::kInverter, 3).id);
  EXPECT_EQ(Imu1::kId, row(MessageKind::kImu1).id);
}

// Every signal of every frame at its minimum, its maximum, zero (where in range)
// and a value between: the decoded value is the input to half a resolution step.
TEST(Codec, EverySignalRoundTripsAtItsLimits) {
  Decoder dec;
  for (std::size_t i = 0; i < L().message_count; ++i) {
    const MessageLayout& m = L().messages[i];
    SCOPED_TRACE(std::string(name_view(m.name)));
    for (int variant = 0; variant < 4; ++variant) {
      SignalValues in{};
      for (std::size_t s = 0; s < m.signal_count; ++s) {
        const SignalLayout& sig = m.signals[s];
        const double lo = phys_min(sig);
        const double hi = phys_max(sig);
        const double mid = lo + (hi - lo) * (0.37 + 0.05 * static_cast<double>(s));
        const double v[] = {lo, hi, std::clamp(0.0, lo, hi), mid};
        in[s] = v[variant];
      }
      const CanFrame f = encode_values(L(), m.kind, m.instance, in, static_cast<std::uint8_t>(variant));
      dec.reset_counters();
      const DecodeResult r = dec.decode(f);
      ASSERT_EQ(r.status, DecodeStatus::kOk) << to_string(r.status) << " variant " << variant;
      EXPECT_EQ(r.counter, variant);
      SignalValues out{};
      MessageKind kind{};
      std::uint8_t instance = 99;
      values_of(r.message, out, kind, instance);
      EXPECT_EQ(kind, m.kind);
      EXPECT_EQ(instance, m.instance);
      for (std::size_t s = 0; s < m.signal_count; ++s) {
        const double step = m.signals[s].factor;
        // float fields: relative float rounding on top of the quantisation
        const double tol = step / 2 + std::abs(in[s]) * 1e-6 + 1e-12;
        EXPECT_NEAR(out[s], in[s], tol) << "signal " << signal_names(m.kind)[s] << " variant " << variant;
      }
      // encoding the decoded message again gives the same frame
      EXPECT_EQ(encode_values(L(), kind, instance, out, static_cast<std::uint8_t>(variant)), f);
    }
  }
}

TEST(Codec, TypedRoundTrip) {
  Imu1 imu{.ax_mps2 = 12.345F, .ay_mps2 = -16.5F, .yaw_rate_radps = 1.2345F};
  CanFrame f = encode(imu, 7);
  EXPECT_EQ(f.id, 0x100U);
  EXPECT_EQ(f.len, 8);
  Decoder dec;
  DecodeResult r = dec.decode(f);
  ASSERT_TRUE(r.ok());
  const Imu1* got = r.get<Imu1>();
  ASSERT_NE(got, nullptr);
  EXPECT_NEAR(got->ax_mps2, 12.345F, 0.001F);
  EXPECT_NEAR(got->ay_mps2, -16.5F, 0.001F);
  EXPECT_NEAR(got->yaw_rate_radps, 1.2345F, 0.0001F);
  EXPECT_EQ(r.get<Imu2>(), nullptr);

  Inverter inv{.instance = 3, .motor_speed_rpm = -1234.0F, .motor_torque_nm = 21.37F};
  f = encode(inv, 0);
  EXPECT_EQ(f.id, Inverter::kIds[3]);
  r = dec.decode(f);
  ASSERT_TRUE(r.ok());
  ASSERT_NE(r.get<Inverter>(), nullptr);
  EXPECT_EQ(r.get<Inverter>()->instance, 3);
  EXPECT_FLOAT_EQ(r.get<Inverter>()->motor_speed_rpm, -1234.0F);
  EXPECT_NEAR(r.get<Inverter>()->motor_torque_nm, 21.37F, 0.005F);

  EstimateAcceleration acc{
      .ax_mps2 = 3.0F, .ay_mps2 = -2.0F, .ax_valid = true, .ay_valid = false, .source = EstimatorSource::kGru};
  r = dec.decode(encode(acc, 1));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r.get<EstimateAcceleration>(), acc);

  GnssVelocity g{.vx_mps = 20.0F,
                 .vy_mps = -1.0F,
                 .speed_std_mps = 0.05F,
                 .fix_type = GnssFixType::kRtkFixed,
                 .num_satellites = 17};
  r = dec.decode(encode(g, 1));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.get<GnssVelocity>()->fix_type, GnssFixType::kRtkFixed);
  EXPECT_EQ(r.get<GnssVelocity>()->num_satellites, 17);

  DiagIdent id{.model_id = 0xDEADBEEFU,
               .config_id = 0xBEEF,
               .estimator = EstimatorSource::kFused,
               .nn_kernel = NnKernelFamily::kNeon};
  r = dec.decode(encode(id, 1));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r.get<DiagIdent>(), id);
}

TEST(Codec, EncoderClampsAndMasks) {
  Decoder dec;
  Imu1 big{.ax_mps2 = 1e6F, .ay_mps2 = -1e6F, .yaw_rate_radps = std::numeric_limits<float>::quiet_NaN()};
  DecodeResult r = dec.decode(encode(big, 0x13));  // counter masked to 4 bits: 3
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.counter, 3);
  EXPECT_FLOAT_EQ(r.get<Imu1>()->ax_mps2, 60.0F);
  EXPECT_FLOAT_EQ(r.get<Imu1>()->ay_mps2, -60.0F);
  EXPECT_FLOAT_EQ(r.get<Imu1>()->yaw_rate_radps, 0.0F);
  Imu1 inf{.ax_mps2 = std::numeric_limits<float>::infinity()};
  r = dec.decode(encode(inf, 4));
  ASSERT_TRUE(r.ok());
  EXPECT_FLOAT_EQ(r.get<Imu1>()->ax_mps2, 60.0F);
}

TEST(Codec, EncoderKeepsCountersPerFrame) {
  Encoder enc;
  Decoder dec;
  for (int k = 0; k < 40; ++k) {
    for (std::uint8_t w = 0; w < 4; ++w) {
      const DecodeResult r = dec.decode(enc.encode(Inverter{.instance = w, .motor_speed_rpm = float(k)}));
      ASSERT_TRUE(r.ok()) << to_string(r.status);
      EXPECT_EQ(r.counter, k % 16);
    }
    ASSERT_TRUE(dec.decode(enc.encode(Message{Imu1{}})).ok());
  }
  EXPECT_EQ(dec.stats(MessageKind::kInverter, 2).ok, 40U);
  EXPECT_EQ(dec.stats(MessageKind::kImu1).ok, 40U);
  EXPECT_EQ(dec.total_errors(), 0U);
  EXPECT_EQ(enc.encode(Message{}).len, 0);
}

TEST(DecodeErrors, UnknownIdentifiers) {
  Decoder dec;
  CanFrame f = encode(Imu1{}, 0);
  CanFrame other = f;
  other.id = 0x7FF;
  EXPECT_EQ(dec.decode(other).status, DecodeStatus::kUnknownId);
  other.id = 0x100 | CanFrame::kEffFlag;  // same number, 29-bit form
  EXPECT_EQ(dec.decode(other).status, DecodeStatus::kUnknownId);
  other.id = 0x100 | CanFrame::kRtrFlag;
  EXPECT_EQ(dec.decode(other).status, DecodeStatus::kUnknownId);
  other.id = 0x100 | CanFrame::kErrFlag;
  EXPECT_EQ(dec.decode(other).status, DecodeStatus::kUnknownId);
  EXPECT_EQ(dec.unknown_id(), 4U);
  EXPECT_EQ(dec.total_errors(), 4U);
  EXPECT_EQ(dec.decode(f).message_index, L().find(0x100));
}

TEST(DecodeErrors, WrongDlc) {
  Decoder dec;
  CanFrame f = encode(Steering{.road_wheel_angle_rad = 0.1F}, 0);
  f.len = 7;
  const DecodeResult r = dec.decode(f);
  EXPECT_EQ(r.status, DecodeStatus::kWrongDlc);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(std::holds_alternative<std::monostate>(r.message));
  EXPECT_EQ(dec.stats(MessageKind::kSteering).wrong_dlc, 1U);
  EXPECT_EQ(dec.stats(MessageKind::kSteering).errors(), 1U);
}

TEST(DecodeErrors, BadChecksumForEveryFlippedBit) {
  Decoder dec;
  const CanFrame good = encode(Imu2{.ax_mps2 = 3.0F}, 0);
  for (int bit = 0; bit < 64; ++bit) {
    CanFrame f = good;
    f.data[static_cast<std::size_t>(bit / 8)] ^= static_cast<std::uint8_t>(1U << (bit % 8));
    EXPECT_EQ(dec.decode(f).status, DecodeStatus::kBadChecksum) << "bit " << bit;
  }
  EXPECT_EQ(dec.stats(MessageKind::kImu2).bad_checksum, 64U);
  // the same payload under another ID fails too (the ID is part of the CRC)
  CanFrame moved = encode(Imu1{.ax_mps2 = 3.0F}, 0);
  moved.id = Imu2::kId;
  EXPECT_EQ(dec.decode(moved).status, DecodeStatus::kBadChecksum);
}

TEST(DecodeErrors, AliveCounter) {
  Decoder dec;
  const Steering s{};
  EXPECT_TRUE(dec.decode(encode(s, 5)).ok());  // first frame: any counter
  EXPECT_TRUE(dec.decode(encode(s, 6)).ok());
  EXPECT_EQ(dec.decode(encode(s, 6)).status, DecodeStatus::kBadCounter);  // repeated: frozen sender
  EXPECT_TRUE(dec.decode(encode(s, 7)).ok());
  EXPECT_TRUE(dec.decode(encode(s, 9)).ok());  // one frame lost: accepted, counted
  EXPECT_EQ(dec.stats(MessageKind::kSteering).lost, 1U);
  EXPECT_EQ(dec.decode(encode(s, 14)).status, DecodeStatus::kBadCounter);  // jump of 5
  EXPECT_TRUE(dec.decode(encode(s, 15)).ok());                             // resynchronised
  EXPECT_TRUE(dec.decode(encode(s, 0)).ok());                              // wraps
  EXPECT_EQ(dec.stats(MessageKind::kSteering).bad_counter, 2U);
  EXPECT_EQ(dec.stats(MessageKind::kSteering).ok, 6U);
  dec.reset_counters();
  EXPECT_TRUE(dec.decode(encode(s, 0)).ok());  // after a reset a repeat is fine
  // counters are per frame: other IDs unaffected
  EXPECT_TRUE(dec.decode(encode(Imu1{}, 0)).ok());
}

// A counter with a range narrower than its bits (0..9 in 4 bits, as some cars count): every pair of
// consecutive values, in and out of the range, is judged by the step modulo the range's size.
TEST(DecodeErrors, AliveCounterStepsAreModuloItsRange) {
  CanLayout layout = L();
  const int idx = layout.index_of(MessageKind::kSteering, 0);
  ASSERT_GE(idx, 0);
  MessageLayout& m = layout.messages[static_cast<std::size_t>(idx)];
  m.counter.raw_min = 0;
  m.counter.raw_max = 9;
  const auto frame = [&](int counter) {
    CanFrame f = encode_values(layout, MessageKind::kSteering, 0, SignalValues{}, 0);
    insert_raw(f.data, m.counter, counter);
    insert_raw(f.data, m.crc,
               frame_crc(f.arbitration_id(), f.data, m.dlc, static_cast<std::uint8_t>(m.crc.start_bit / 8U)));
    return f;
  };
  Decoder dec{layout};
  std::uint64_t lost = 0;
  for (int last = 0; last < 16; ++last) {
    for (int c = 0; c < 16; ++c) {
      dec.reset_counters();
      ASSERT_TRUE(dec.decode(frame(last)).ok());
      const int step = ((c - last) % 10 + 10) % 10;
      const bool accepted = step >= 1 && step <= Decoder::kDefaultMaxCounterJump;
      EXPECT_EQ(dec.decode(frame(c)).status, accepted ? DecodeStatus::kOk : DecodeStatus::kBadCounter)
          << last << " -> " << c;
      lost += accepted ? static_cast<std::uint64_t>(step - 1) : 0U;
    }
  }
  EXPECT_EQ(dec.stats(MessageKind::kSteering).lost, lost);
  EXPECT_GT(lost, 0U);
}

TEST(DecodeErrors, OutOfRangeNamesTheSignal) {
  Decoder dec;
  // raw 0x7FFF of IMU1 ay is 65.534 m/s^2 > 60
  DecodeResult r = dec.decode(frame_with_raw(MessageKind::kImu1, 1, 0x7FFF));
  EXPECT_EQ(r.status, DecodeStatus::kOutOfRange);
  EXPECT_EQ(r.bad_signal, 1);
  EXPECT_EQ(signal_names(MessageKind::kImu1)[1], "ay_mps2");
  // GNSS fix type 9 is not in the value table's range 0..5
  r = dec.decode(frame_with_raw(MessageKind::kGnssVelocity, 3, 9));
  EXPECT_EQ(r.status, DecodeStatus::kOutOfRange);
  EXPECT_EQ(r.bad_signal, 3);
  // optical quality 101 %
  r = dec.decode(frame_with_raw(MessageKind::kOpticalVelocity, 2, 101));
  EXPECT_EQ(r.status, DecodeStatus::kOutOfRange);
  // at the limit is fine
  r = dec.decode(frame_with_raw(MessageKind::kOpticalVelocity, 2, 100, 1));
  EXPECT_EQ(r.status, DecodeStatus::kOk);
  EXPECT_EQ(dec.stats(MessageKind::kImu1).out_of_range, 1U);
  EXPECT_EQ(dec.stats(MessageKind::kGnssVelocity).out_of_range, 1U);
  EXPECT_EQ(dec.stats(MessageKind::kOpticalVelocity).out_of_range, 1U);
  EXPECT_EQ(dec.total_errors(), 3U);
  EXPECT_EQ(dec.total_ok(), 1U);
}

TEST(Codec, NoAllocationOnTheCyclicPath) {
  ASSERT_TRUE(velest::platform::alloc_counter_linked());
  Decoder dec;
  Encoder enc;
  std::array<CanFrame, 8> frames{};
  velest::platform::AllocationCounter c;
  std::uint64_t ok = 0;
  for (int k = 0; k < 1000; ++k) {
    frames[0] = enc.encode(Imu1{.ax_mps2 = float(k) * 0.01F});
    frames[1] = enc.encode(Inverter{.instance = std::uint8_t(k & 3)});
    frames[2] = enc.encode(EstimateStd{});
    frames[3] = encode(Steering{}, std::uint8_t(k));
    frames[4] = frames[0];
    frames[4].len = 3;
    for (std::size_t i = 0; i < 5; ++i) {
      ok += dec.decode(frames[i]).ok() ? 1U : 0U;
    }
  }
  EXPECT_EQ(c.count(), 0U);
  EXPECT_GT(ok, 3000U);
}

// velest-can-2.0: road and race cars to 100 m/s. The velocity frames carry vx
// to +-130 m/s at the 0.002 m/s of velest-can-1.0 (which stopped at 60), and
// the inverters' motor speed +-130000 rpm at 1 rpm (was +-20000: 34.6 m/s at
// fs-car.toml's gear ratio 14 and 0.231 m radius; 100 m/s there is 57,870 rpm).
TEST(Codec, SpeedsTo100MpsRoundTripAtTheLowSpeedResolution) {
  EXPECT_LE(row(MessageKind::kInverter).signals[0].factor, 1.0);
  EXPECT_GE(phys_max(row(MessageKind::kInverter).signals[0]), 120000.0);
  EXPECT_LE(phys_min(row(MessageKind::kInverter).signals[0]), -120000.0);
  for (const MessageKind k :
       {MessageKind::kOpticalVelocity, MessageKind::kGnssVelocity, MessageKind::kEstimateVelocity}) {
    EXPECT_LE(row(k).signals[0].factor, 0.002) << kind_name(k);
    EXPECT_GE(phys_max(row(k).signals[0]), 100.0) << kind_name(k);
    EXPECT_LE(phys_min(row(k).signals[0]), -100.0) << kind_name(k);
  }
  Encoder enc;
  Decoder dec;
  // a drive from standstill to 100 m/s and back down to -1 m/s, in steps finer than the LSB
  for (int i = -1000; i <= 100000; i += (i < 2000 ? 1 : 97)) {
    const float v = 0.001F * static_cast<float>(i);
    const float rpm = 578.7F * v;  // fs-car.toml: 60 * 14 / (2 pi 0.231) rpm per m/s
    DecodeResult r =
        dec.decode(enc.encode(Inverter{.instance = 1, .motor_speed_rpm = rpm, .motor_torque_nm = -12.34F}));
    ASSERT_TRUE(r.ok()) << v << " m/s: " << to_string(r.status);
    EXPECT_NEAR(r.get<Inverter>()->motor_speed_rpm, rpm, 0.5F + 1e-6F * std::abs(rpm)) << v;
    EXPECT_NEAR(r.get<Inverter>()->motor_torque_nm, -12.34F, 0.005F) << v;
    r = dec.decode(enc.encode(OpticalVelocity{.vx_mps = v, .vy_mps = -0.5F * v / 10.0F, .quality_pct = 97.0F}));
    ASSERT_TRUE(r.ok()) << v;
    EXPECT_NEAR(r.get<OpticalVelocity>()->vx_mps, v, 0.001F + 1e-6F * std::abs(v)) << v;
    EXPECT_NEAR(r.get<OpticalVelocity>()->vy_mps, -0.05F * v, 0.001F + 1e-6F * std::abs(v)) << v;
    EXPECT_FLOAT_EQ(r.get<OpticalVelocity>()->quality_pct, 97.0F);
    r = dec.decode(enc.encode(GnssVelocity{.vx_mps = v,
                                           .vy_mps = 1.0F,
                                           .speed_std_mps = 0.05F,
                                           .fix_type = GnssFixType::kRtkFixed,
                                           .num_satellites = 23}));
    ASSERT_TRUE(r.ok()) << v;
    EXPECT_NEAR(r.get<GnssVelocity>()->vx_mps, v, 0.001F + 1e-6F * std::abs(v)) << v;
    EXPECT_EQ(r.get<GnssVelocity>()->fix_type, GnssFixType::kRtkFixed);
    EXPECT_EQ(r.get<GnssVelocity>()->num_satellites, 23);
    r = dec.decode(enc.encode(EstimateVelocity{.vx_mps = v,
                                               .vy_mps = -2.0F,
                                               .yaw_rate_radps = 0.5F,
                                               .vx_valid = true,
                                               .vy_valid = false,
                                               .yaw_rate_valid = true}));
    ASSERT_TRUE(r.ok()) << v;
    EXPECT_NEAR(r.get<EstimateVelocity>()->vx_mps, v, 0.001F + 1e-6F * std::abs(v)) << v;
    EXPECT_NEAR(r.get<EstimateVelocity>()->yaw_rate_radps, 0.5F, 0.0001F);
    EXPECT_TRUE(r.get<EstimateVelocity>()->vx_valid);
    EXPECT_FALSE(r.get<EstimateVelocity>()->vy_valid);
    EXPECT_TRUE(r.get<EstimateVelocity>()->yaw_rate_valid);
  }
}
