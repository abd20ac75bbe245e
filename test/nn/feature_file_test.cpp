// The feature file: round trip, reading Python's files, refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>

#include "golden.hpp"
#include "velest/nn/feature_file.hpp"

namespace velest::nn {
namespace {

FeatureTable sample_table() {
  FeatureTable t;
  t.sample_rate_hz = 100.0;
  t.t0_s = 12.5;
  const std::array<Signal, 2> in{Signal::steering_angle, Signal::wheel_speed_rl};
  const std::array<Output, 1> tg{Output::vy};
  const std::array<Output, 2> tr{Output::vx, Output::vy};
  t.columns = standard_columns(in, tg, tr);
  t.meta = "source=test\n";
  for (int i = 0; i < 10; ++i) {
    const float f = static_cast<float>(i);
    const std::array<float, 5> row{f, 2 * f, i == 3 ? std::nanf("") : -f, f * f, 0.5F};
    t.append_row(row);
  }
  return t;
}

TEST(FeatureFile, RoundTrip) {
  const FeatureTable t = sample_table();
  EXPECT_EQ(t.columns[2].name, "target.vy");
  EXPECT_EQ(t.columns[4].name, "truth.vy");
  EXPECT_EQ(t.columns[1].unit, "rad/s");
  const auto bytes = encode_feature_file(t);
  FeatureTable u;
  const auto e = decode_feature_file(bytes, "x", u);
  ASSERT_FALSE(e) << e->message;
  EXPECT_EQ(u.rows(), 10U);
  EXPECT_EQ(u.sample_rate_hz, 100.0);
  EXPECT_EQ(u.t0_s, 12.5);
  EXPECT_EQ(u.meta, "source=test\n");
  EXPECT_EQ(*u.column("wheel_speed_rl"), 1U);
  EXPECT_TRUE(std::isnan(u.at(3, 2)));
  EXPECT_EQ(u.at(9, 3), 81.0F);
  EXPECT_EQ(encode_feature_file(u), bytes);
}

TEST(FeatureFile, WritesAndReadsFiles) {
  const std::string path = testing::TempDir() + "/velest_ff_test.vfeat";
  ASSERT_FALSE(write_feature_file(path, sample_table()));
  FeatureTable u;
  ASSERT_FALSE(read_feature_file(path, u));
  EXPECT_EQ(u.rows(), 10U);
  std::remove(path.c_str());
}

TEST(FeatureFile, ReadsWhatPythonWrote) {
  FeatureTable t;
  const auto e = read_feature_file(test::data_path("rnn2_tanh.vfeat"), t);
  ASSERT_FALSE(e) << e->message;
  EXPECT_EQ(t.rows(), 400U);
  EXPECT_EQ(t.columns.front().name, "imu1_ax");
  EXPECT_EQ(t.columns.back().name, "expected.ay");
  EXPECT_NE(t.meta.find("golden=rnn2_tanh"), std::string::npos);
}

TEST(FeatureFile, RefusesDamage) {
  const auto good = encode_feature_file(sample_table());
  FeatureTable u;
  for (std::size_t n = 0; n < good.size(); ++n) {
    const auto e = decode_feature_file(std::span{good}.first(n), "f", u);
    ASSERT_TRUE(e) << n;
    EXPECT_EQ(e->code, LoadErrorCode::truncated) << n << ": " << e->message;
  }
  auto b = good;
  b[b.size() - 10] ^= 1U;
  EXPECT_EQ(decode_feature_file(b, "f", u)->code, LoadErrorCode::bad_checksum);
  b = good;
  b[1] = 'X';
  EXPECT_EQ(decode_feature_file(b, "f", u)->code, LoadErrorCode::bad_magic);
}

// A table with columns but no rows (a drive shorter than one sample): its
// data buffer is empty, and decoding must not copy into a null pointer
// (UndefinedBehaviorSanitizer in the debug-asan build; found by fuzzing).
TEST(FeatureFile, ZeroRowsRoundTrip) {
  FeatureTable t = sample_table();
  t.data.clear();
  const auto bytes = encode_feature_file(t);
  FeatureTable u;
  const auto e = decode_feature_file(bytes, "empty", u);
  ASSERT_FALSE(e) << e->message;
  EXPECT_EQ(u.rows(), 0U);
  EXPECT_EQ(u.columns.size(), t.columns.size());
}

TEST(FeatureFile, ADirectoryIsAnErrorNotAnException) {
  FeatureTable u;
  std::optional<LoadError> e;
  ASSERT_NO_THROW(e = read_feature_file(testing::TempDir(), u));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::io);
  EXPECT_NE(e->message.find("is a directory"), std::string::npos) << e->message;
}

TEST(FeatureFile, WriterRefusesBadTables) {
  FeatureTable t = sample_table();
  EXPECT_THROW(t.append_row(std::array<float, 2>{1.0F, 2.0F}), std::invalid_argument);
  t.columns[0].name = "Bad Name";
  EXPECT_THROW((void)encode_feature_file(t), std::invalid_argument);
}

}  // namespace
}  // namespace velest::nn
