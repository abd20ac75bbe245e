// The weights file: round trip, and every refusal with its precise message.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>

#include "golden.hpp"
#include "velest/nn/crc32.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/weights.hpp"

namespace velest::nn {
namespace {

std::vector<std::uint8_t> file_bytes(const std::string& path) {
  std::ifstream f{path, std::ios::binary};
  return {std::istreambuf_iterator<char>{f}, std::istreambuf_iterator<char>{}};
}

void fix_crc(std::vector<std::uint8_t>& b) {
  const std::uint32_t c = crc32(std::span{b}.first(b.size() - 4));
  std::memcpy(b.data() + b.size() - 4, &c, 4);
}

void set_u32(std::vector<std::uint8_t>& b, std::size_t off, std::uint32_t v) { std::memcpy(b.data() + off, &v, 4); }

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926U);
}

TEST(Weights, ParsesWhatPythonWrote) {
  ModelSpec m;
  const auto e = load_weights_file(test::data_path("rnn2_leaky.vnn"), m);
  ASSERT_FALSE(e) << e->message;
  EXPECT_EQ(m.describe(), "GRU(13->32)+GRU(32->32)+Dense(32->5), leaky_relu (slope 0.200000), 200.000000 Hz");
  ASSERT_EQ(m.inputs.size(), kPaperFeatures.size());
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    EXPECT_EQ(m.inputs[i], kPaperFeatures[i]);
  }
  EXPECT_EQ(m.layers[1].w_ih.size(), 3U * 32U * 32U);
}

TEST(Weights, SerializeIsTheInverseOfParse) {
  const auto bytes = file_bytes(test::data_path("rnn1_tanh.vnn"));
  ModelSpec m;
  ASSERT_FALSE(parse_weights(bytes, "x", m));
  EXPECT_EQ(serialize_weights(m), bytes);  // byte-identical with Python's writer
}

TEST(Weights, VersionTwoWithAVarianceHeadRoundTrips) {
  const auto bytes = file_bytes(test::data_path("rnn1_tanh_var.vnn"));
  ModelSpec m;
  const auto e = parse_weights(bytes, "x", m);
  ASSERT_FALSE(e) << e->message;
  EXPECT_EQ(m.version, 2U);
  EXPECT_TRUE(m.has_variance);
  EXPECT_EQ(m.describe(), "GRU(13->64)+Dense(64->5)+Variance(64->5), tanh, 200.000000 Hz");
  EXPECT_EQ(m.var_w.size(), 5U * 64U);
  ASSERT_EQ(m.var_scale.size(), 5U);
  ASSERT_EQ(m.input_min.size(), 13U);
  for (std::size_t i = 0; i < 13; ++i) {
    EXPECT_LT(m.input_min[i], m.input_max[i]);
    EXPECT_GT(m.input_min[i], std::numeric_limits<float>::lowest());
  }
  EXPECT_EQ(serialize_weights(m), bytes);  // byte-identical with Python's writer
}

TEST(Weights, TheMirrorFlagRoundTripsAndVersionOneHasNone) {
  const auto bytes = file_bytes(test::data_path("rnn1_tanh_var.vnn"));
  ModelSpec m;
  ASSERT_FALSE(parse_weights(bytes, "x", m));
  EXPECT_FALSE(m.mirror_trained);
  m.mirror_trained = true;
  const auto flagged = serialize_weights(m);
  ModelSpec back;
  const auto e = parse_weights(flagged, "flagged", back);
  ASSERT_FALSE(e) << e->message;
  EXPECT_TRUE(back.mirror_trained);
  EXPECT_TRUE(back.has_variance);
  EXPECT_EQ(serialize_weights(back), flagged);
  ModelSpec v1;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh_v1.vnn"), v1));
  EXPECT_FALSE(v1.mirror_trained);
  ModelSpec committed;  // the committed RNN-1 was trained with train.py --augment-mirror, RNN-2 without
  ASSERT_FALSE(load_weights_file(velest::test::source_path("nn/models/rnn1.vnn"), committed));
  EXPECT_TRUE(committed.mirror_trained);
  ASSERT_FALSE(load_weights_file(velest::test::source_path("nn/models/rnn2.vnn"), committed));
  EXPECT_FALSE(committed.mirror_trained);
}

TEST(Weights, VersionOneStillLoadsWithoutUncertainty) {
  // rnn1_tanh_v1.vnn: rnn1_tanh's network in the version 1 format (the format
  // of every weights file before the variance head).
  const auto bytes = file_bytes(test::data_path("rnn1_tanh_v1.vnn"));
  ModelSpec v1;
  const auto e = parse_weights(bytes, "v1.vnn", v1);
  ASSERT_FALSE(e) << e->message;
  EXPECT_EQ(v1.version, 1U);
  EXPECT_FALSE(v1.has_variance);
  EXPECT_TRUE(v1.var_w.empty());
  ASSERT_EQ(v1.input_min.size(), 13U);
  EXPECT_EQ(v1.input_min[0], std::numeric_limits<float>::lowest());
  EXPECT_EQ(v1.input_max[12], std::numeric_limits<float>::max());
  EXPECT_EQ(serialize_weights(v1), bytes);  // written back as version 1
  ModelSpec v2;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh.vnn"), v2));
  EXPECT_EQ(v1.dense_w, v2.dense_w);
  EXPECT_EQ(v1.layers[0].w_hh, v2.layers[0].w_hh);
}

TEST(Weights, BadVarianceFieldsAreRefusedPrecisely) {
  ModelSpec good;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh_var.vnn"), good));
  ModelSpec m = good;
  m.var_scale[3] = 0.0F;
  auto e = parse_weights(serialize_weights(m), "w", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::bad_value);
  EXPECT_EQ(e->message, "w: a variance scale is not positive");
  m = good;
  m.input_min[2] = m.input_max[2] + 1.0F;
  e = parse_weights(serialize_weights(m), "w", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::bad_value);
  EXPECT_NE(e->message.find("input 2's range is empty"), std::string::npos) << e->message;
  m = good;
  m.var_b[1] = std::nanf("");
  e = parse_weights(serialize_weights(m), "w", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->message, "w: variance b[1] is not finite (nan)");
  // unknown flag bits: the flags field follows the dense layer
  auto b = serialize_weights(good);
  const std::size_t flags_at = b.size() - 4 - 4 * (13 + 13 + 5 * 64 + 5 + 5) - 4;
  std::uint32_t flags = 0;
  std::memcpy(&flags, b.data() + flags_at, 4);
  ASSERT_EQ(flags, kWeightsFlagVariance);
  set_u32(b, flags_at, 5);
  fix_crc(b);
  e = parse_weights(b, "w", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::bad_value);
  EXPECT_NE(e->message.find("unknown flags 0x00000005"), std::string::npos) << e->message;
  // a variance head announced but missing: truncated, one line
  set_u32(b, flags_at, 1);
  b.erase(b.end() - 4 - 4 * 5, b.end() - 4);
  fix_crc(b);
  e = parse_weights(b, "w", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::truncated) << e->message;
}

TEST(Weights, MissingFileSaysSo) {
  ModelSpec m;
  const auto e = load_weights_file("/nonexistent/model.vnn", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::io);
  EXPECT_NE(e->message.find("/nonexistent/model.vnn: cannot open"), std::string::npos) << e->message;
}

// `--weights <a directory>` aborted velest with an uncaught std::ios_base::failure.
TEST(Weights, ADirectoryIsAnErrorNotAnException) {
  ModelSpec m;
  std::optional<LoadError> e;
  ASSERT_NO_THROW(e = load_weights_file(testing::TempDir(), m));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::io);
  EXPECT_NE(e->message.find(": is a directory, not a file"), std::string::npos) << e->message;
}

TEST(Weights, EmptyFileIsTruncated) {
  const std::string path = testing::TempDir() + "/velest_empty.vnn";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fclose(f);
  ModelSpec m;
  const auto e = load_weights_file(path, m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::truncated) << e->message;
  std::remove(path.c_str());
}

TEST(Weights, EveryTruncationIsReportedAsTruncated) {
  const auto bytes = file_bytes(test::data_path("rnn2_tanh.vnn"));
  ModelSpec m;
  for (std::size_t n = 0; n < bytes.size(); n += (n < 200 ? 1 : 997)) {
    const auto e = parse_weights(std::span{bytes}.first(n), "w.vnn", m);
    ASSERT_TRUE(e) << n;
    EXPECT_EQ(e->code, LoadErrorCode::truncated) << n << ": " << e->message;
  }
  const auto e = parse_weights(std::span{bytes}.first(bytes.size() - 1), "w.vnn", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->message.rfind("w.vnn: truncated: file ends at byte ", 0), 0U) << e->message;
}

TEST(Weights, FlippedBitIsABadChecksum) {
  auto bytes = file_bytes(test::data_path("rnn1_tanh.vnn"));
  bytes[bytes.size() / 2] ^= 0x10U;
  ModelSpec m;
  const auto e = parse_weights(bytes, "w.vnn", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::bad_checksum);
  EXPECT_NE(e->message.find("bad checksum: stored 0x"), std::string::npos) << e->message;
}

TEST(Weights, CorruptedSizeFieldIsACorruptionNotAStrangeModel) {
  auto bytes = file_bytes(test::data_path("rnn1_tanh.vnn"));
  set_u32(bytes, 12, 99);  // n_inputs, checksum not fixed
  ModelSpec m;
  const auto e = parse_weights(bytes, "w.vnn", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::bad_checksum) << e->message;
}

TEST(Weights, BadMagicVersionAndValues) {
  const auto good = file_bytes(test::data_path("rnn1_tanh.vnn"));
  ModelSpec m;
  auto b = good;
  b[0] = 'X';
  EXPECT_EQ(parse_weights(b, "w", m)->code, LoadErrorCode::bad_magic);
  b = good;
  set_u32(b, 8, 3);
  fix_crc(b);
  const auto v = parse_weights(b, "w", m);
  EXPECT_EQ(v->code, LoadErrorCode::bad_version);
  EXPECT_EQ(v->message, "w: weights file version 3, this build reads versions 1 to 2");
  b = good;
  set_u32(b, 24, 7);  // hidden size 64 -> 7: the sizes no longer add up: truncated/trailing, never accepted
  fix_crc(b);
  EXPECT_TRUE(parse_weights(b, "w", m));
  b = good;
  set_u32(b, 28, 5);  // activation
  fix_crc(b);
  const auto a = parse_weights(b, "w", m);
  EXPECT_EQ(a->code, LoadErrorCode::bad_value);
  EXPECT_NE(a->message.find("unknown candidate activation 5"), std::string::npos) << a->message;
  b = good;
  b.push_back(0);
  EXPECT_EQ(parse_weights(b, "w", m)->code, LoadErrorCode::bad_checksum);
}

TEST(Weights, UnknownSignalNameIsNamed) {
  ModelSpec m;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh.vnn"), m));
  auto b = serialize_weights(m);
  // First input name: u8 length 7 "imu1_ax" at offset 40; make it "imu9_ax".
  ASSERT_EQ(b[40], 7U);
  b[44] = '9';
  fix_crc(b);
  const auto e = parse_weights(b, "w", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::unknown_name);
  EXPECT_NE(e->message.find("'imu9_ax'"), std::string::npos) << e->message;
}

TEST(Weights, NonFiniteWeightIsRefused) {
  ModelSpec m;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh.vnn"), m));
  m.layers[0].w_hh[17] = std::nanf("");
  const auto e = parse_weights(serialize_weights(m), "w", m);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::bad_value);
  EXPECT_NE(e->message.find("layer 0 W_hh[17] is not finite"), std::string::npos) << e->message;
}

TEST(Weights, WrongArchitectureIsRefusedByTheNetwork) {
  ModelSpec m;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn2_tanh.vnn"), m));
  static Rnn1 net;
  const auto e = net.load(m, "rnn2.vnn");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::architecture);
  EXPECT_EQ(e->message,
            "rnn2.vnn: wrong architecture: the file holds GRU(13->32)+GRU(32->32)+Dense(32->5), tanh, 200.000000 Hz, "
            "this network is GRU(<=13-><=64)+Dense(-><=5)");
  EXPECT_FALSE(net.loaded());
  ModelSpec big;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh.vnn"), big));
  static GruNetwork<13, 5, 32> small;  // hidden 64 does not fit 32
  EXPECT_EQ(small.load(big, "x")->code, LoadErrorCode::architecture);
  static GruNetwork<12, 5, 64> fewer_inputs;
  EXPECT_EQ(fewer_inputs.load(big, "x")->code, LoadErrorCode::architecture);
}

TEST(Weights, FeaturesTheAppCannotBuildAreNamed) {
  ModelSpec m;
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh.vnn"), m));
  SignalSet one_imu = SignalSet::all();
  one_imu.erase(Signal::imu2_ax).erase(Signal::imu2_yaw_rate);
  const auto e = check_runnable(m, one_imu, 200.0F, "m.vnn");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::missing_signal);
  EXPECT_EQ(e->message, "m.vnn: the model needs signals this configuration cannot build: imu2_ax, imu2_yaw_rate");
  EXPECT_FALSE(check_runnable(m, SignalSet::all(), 200.0F, "m.vnn"));
  const auto r = check_runnable(m, SignalSet::all(), 100.0F, "m.vnn");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code, LoadErrorCode::sample_rate);
}

}  // namespace
}  // namespace velest::nn
