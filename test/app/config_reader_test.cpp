#include "velest/app/config_reader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <iterator>
#include <string>
#include <vector>

#include "velest/app/app_config.hpp"
#include "velest/app/car.hpp"
#include "velest/nn/features.hpp"
#include "velest/nn/kernel.hpp"

using testing::ElementsAre;
using testing::HasSubstr;
using velest::app::ConfigReader;

TEST(ConfigReader, ReadsTypedValues) {
  auto r = ConfigReader::from_string(R"(
[vehicle]
gear_ratio = 14
wheel_fl_m = [0.765, 0.6]
name = "car"
[run]
strict = true
prio = 80
)",
                                     "car.toml");
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.number("vehicle", "gear_ratio", 1.0, 50.0), 14.0);
  EXPECT_THAT(r.numbers<2>("vehicle", "wheel_fl_m", -5, 5), ElementsAre(0.765, 0.6));
  EXPECT_EQ(r.string("vehicle", "name"), "car");
  EXPECT_TRUE(r.boolean("run", "strict"));
  EXPECT_EQ(r.integer("run", "prio", 1, 99), 80);
  EXPECT_DOUBLE_EQ(r.number_or("run", "period_s", 0.001, 1.0, 0.005), 0.005);
  r.reject_unread();
  EXPECT_TRUE(r.ok()) << r.errors().front();
}

TEST(ConfigReader, NamesTheKeyOfEveryProblem) {
  auto r = ConfigReader::from_string(R"(
[vehicle]
gear_ratio = "fourteen"
wheel_fl_m = [0.765]
wheel_radius_m = -0.2
gear_ratoi = 14
[estimator]
output = "kalman"
[typo_table]
x = 1
)",
                                     "car.toml");
  ASSERT_TRUE(r.ok());
  r.number("vehicle", "gear_ratio", 1, 50);
  r.numbers<2>("vehicle", "wheel_fl_m", -5, 5);
  r.number("vehicle", "wheel_radius_m", 0.05, 1.0);
  r.number("vehicle", "mass_kg", 50, 2000);
  r.choice("estimator", "output", {"mkf", "gru", "fused"});
  r.reject_unread();
  EXPECT_THAT(
      r.errors(),
      ElementsAre(HasSubstr("car.toml: [vehicle].gear_ratio: expected a number, got \"fourteen\""),
                  HasSubstr("car.toml: [vehicle].wheel_fl_m: expected an array of 2 numbers"),
                  HasSubstr("car.toml: [vehicle].wheel_radius_m: value -0.2 is out of range"),
                  HasSubstr("car.toml: [vehicle].mass_kg: missing"),
                  HasSubstr("car.toml: [estimator].output: \"kalman\" is not one of \"mkf\", \"gru\", \"fused\""),
                  HasSubstr("car.toml: [typo_table]: unknown table"),
                  HasSubstr("car.toml: [vehicle].gear_ratoi: unknown key")));
}

TEST(ConfigReader, SyntaxErrorHasLineAndColumn) {
  auto r = ConfigReader::from_string("[vehicle]\ngear_ratio = = 3\n", "bad.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.errors().front(), HasSubstr("bad.toml:2:"));
}

// toml++ 3.3 reaches __builtin_unreachable on some non-ASCII characters
// between tokens (found by fuzzing); TOML allows them only in strings and
// comments, so such text is refused before toml++ sees it.
TEST(ConfigReader, NonAsciiOutsideStringsIsRefusedBeforeTomlxxSeesIt) {
  auto r = ConfigReader::from_string("[vehicle]\n gear_ratio = 14 \xcf\x81\n", "car.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.errors().front(), HasSubstr("car.toml:2:18: a non-ASCII character outside a string or a comment"));
  EXPECT_TRUE(ConfigReader::from_string("# Lenkwinkel in \xc2\xb0\n[can]\ninterface = \"can\xc2\xb0\"\n"
                                        "dbc = '\xce\xbc.dbc'\nmapping = \"\"\"\na\xc2\xb0\"\"\"\n",
                                        "ok.toml")
                  .ok());
  EXPECT_FALSE(ConfigReader::from_string("[can]\nmapping = \"\"\"\\\n  \xc2\xb0\"\"\"\n", "ml.toml").ok());
  EXPECT_TRUE(velest::app::toml_text_problem("a = 1\xc2\xa0\n").has_value());                    // a no-break space
  EXPECT_TRUE(velest::app::toml_text_problem("a = \"\"\"x\\\xef\xbb\xbf\"\"\"\n").has_value());  // found by fuzzing
  EXPECT_TRUE(velest::app::toml_text_problem("a = \"x\\ \xc2\xb5\"\n").has_value());
  EXPECT_TRUE(velest::app::toml_text_problem("t = 17x\x13\"\"=\"--\xef\xbb\xb4 y\"\n").has_value());  // fuzzing
  EXPECT_TRUE(velest::app::toml_text_problem("ts = 17''''\xcf\x9a\n").has_value());  // a bad number, no string
  EXPECT_FALSE(velest::app::toml_text_problem("a = [\n  \"\xc2\xb0\",\n  # \xc2\xb5\n  '\xc2\xb0'\n]\n"
                                              "b = { c = \"\xc2\xb0\" }\n\"k\xc2\xb0\" = 1")
                   .has_value());
}

TEST(ConfigReader, ADirectoryIsOneClearError) {
  auto r = ConfigReader::from_file(testing::TempDir());
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.errors().front(), HasSubstr("is a directory, not a file"));
}

TEST(ConfigReader, MissingFileIsOneClearError) {
  auto r = ConfigReader::from_file("/nonexistent/car.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.errors().front(), HasSubstr("/nonexistent/car.toml"));
}

// "avx512" is a kernel like the others (VELEST_DIAG_NETWORK_RUN.nn_kernel reports it): accepted where
// this CPU runs it, one clear error where it does not.
TEST(AppConfig, Avx512IsAcceptedWhereTheCpuRunsItAndOneClearErrorElsewhere) {
  std::vector<std::string> errors;
  const velest::app::AppConfig c = velest::app::parse_app_config("[gru]\nkernel = \"avx512\"\n", "car.toml", errors);
  const auto have = velest::nn::available_kernels();
  const bool runs_here = std::find(have.begin(), have.end(), velest::nn::Kernel::avx512) != have.end();
  // (The other errors are the car keys this one-table file lacks.)
  std::vector<std::string> kernel_errors;
  std::copy_if(errors.begin(), errors.end(), std::back_inserter(kernel_errors),
               [](const std::string& e) { return e.find("[gru].kernel") != std::string::npos; });
  if (runs_here) {
    EXPECT_TRUE(kernel_errors.empty()) << testing::PrintToString(kernel_errors);
    EXPECT_EQ(c.gru.kernel, velest::nn::Kernel::avx512);
  } else {
    ASSERT_EQ(kernel_errors.size(), 1U) << testing::PrintToString(errors);
    EXPECT_THAT(kernel_errors.front(), HasSubstr("cannot run here"));
  }
  std::vector<std::string> fine;
  (void)velest::app::parse_app_config("[gru]\nkernel = \"reference\"\n", "car.toml", fine);
  for (const std::string& e : fine) {
    EXPECT_EQ(e.find("[gru].kernel"), std::string::npos) << e;
  }
}

// A car file written before the grip became a state of the filter has the slip-slope keys: each gets an error
// that says what became of it, not "unknown key" (ConfigReader::retired).
TEST(AppConfig, OutputListsNameTheirStatesAndEachBadName) {
  std::vector<std::string> errors;
  const velest::app::AppConfig c = velest::app::parse_app_config(
      "[estimator]\nfused_outputs = \"vy,yaw_rate\"\nfused_std_network = \"\"\n", "car.toml", errors);
  std::vector<std::string> list_errors;
  std::copy_if(errors.begin(), errors.end(), std::back_inserter(list_errors),
               [](const std::string& e) { return e.find("[estimator].fused_") != std::string::npos; });
  EXPECT_TRUE(list_errors.empty()) << list_errors.front();
  EXPECT_EQ(c.estimator.fused_outputs, (std::array<bool, 5>{false, true, true, false, false}));
  EXPECT_EQ(c.estimator.fused_std_network, (std::array<bool, 5>{}));  // "" = none
  std::vector<std::string> bad;
  (void)velest::app::parse_app_config("[estimator]\nfused_outputs = \"\"\nfused_std_network = \"vx,beta\"\n",
                                      "car.toml", bad);
  std::vector<std::string> bad_lists;
  std::copy_if(bad.begin(), bad.end(), std::back_inserter(bad_lists),
               [](const std::string& e) { return e.find("[estimator].fused_") != std::string::npos; });
  EXPECT_THAT(bad_lists, ElementsAre(HasSubstr("car.toml: [estimator].fused_outputs: \"\" is not one of vx, vy"),
                                     HasSubstr("car.toml: [estimator].fused_std_network: \"beta\" is not one of")));
}

TEST(AppConfig, RetiredKeysSayWhatBecameOfThem) {
  std::vector<std::string> errors;
  (void)velest::app::parse_app_config("[mkf]\ngrip_slip_rel = 0.3\ngrip_min_force_ratio = 0.05\n", "car.toml", errors);
  std::vector<std::string> grip_errors;
  std::copy_if(errors.begin(), errors.end(), std::back_inserter(grip_errors),
               [](const std::string& e) { return e.find("[mkf].grip_") != std::string::npos; });
  EXPECT_THAT(grip_errors, ElementsAre(HasSubstr("car.toml: [mkf].grip_slip_rel: no longer used: the grip is a state"),
                                       HasSubstr("car.toml: [mkf].grip_min_force_ratio: no longer used")));
  ConfigReader r = ConfigReader::from_string("[mkf]\nx = 1\n", "car.toml");
  r.retired("mkf", "y", "gone");  // absent: nothing to say
  r.retired("mkf", "x", "gone");
  r.reject_unread();
  EXPECT_THAT(r.errors(), ElementsAre("car.toml: [mkf].x: no longer used: gone"));
}

// The tuned values have one home each in the libraries' defaults (what tests and other programs get), and the
// shipped car file says the same: a value tuned in one place and not the other would be tested with one and run
// with the other.
TEST(AppConfig, ShippedCarFileCarriesTheLibrariesTunedDefaults) {
  std::vector<std::string> errors;
  const velest::app::AppConfig c = velest::app::load_app_config(velest::app::default_car_file(), errors);
  ASSERT_TRUE(errors.empty()) << testing::PrintToString(errors);
  const velest::estimation::MkfConfig m{};
  const velest::app::EstimatorConfig e{};
  struct Tuned {
    const char* key;
    double shipped;
    double library;
  };
  const std::array<Tuned, 30> tuned{{
      {"[mkf] wheel_omega_rad_s", c.mkf.wheel.omega_rad_s, m.wheel.omega_rad_s},
      {"[mkf] wheel_heading_m_s", c.mkf.wheel.heading_m_s, m.wheel.heading_m_s},
      {"[mkf] wheel_heading_slip_rel", c.mkf.wheel.heading_slip_rel, m.wheel.heading_slip_rel},
      {"[mkf] wheel_heading_slip_per_rad2", c.mkf.wheel.heading_slip_per_rad2, m.wheel.heading_slip_per_rad2},
      {"[mkf] tyre_force_n", c.mkf.tyre.force_n, m.tyre.force_n},
      {"[mkf] tyre_force_rel", c.mkf.tyre.force_rel, m.tyre.force_rel},
      {"[mkf] tyre_moment_nm", c.mkf.tyre.moment_nm, m.tyre.moment_nm},
      {"[mkf] tyre_util_max", c.mkf.tyre.util_max, m.tyre.util_max},
      {"[mkf] vy_prior_m_s", c.mkf.tyre.vy_prior_m_s, m.tyre.vy_prior_m_s},
      {"[mkf] grip_min", c.mkf.tyre.grip_min, m.tyre.grip_min},
      {"[mkf] grip_max", c.mkf.tyre.grip_max, m.tyre.grip_max},
      {"[mkf] grip_walk", c.mkf.tyre.grip_walk, m.tyre.grip_walk},
      {"[mkf] wheel_radius_tau_s", c.mkf.wheel_radius.tau_s, m.wheel_radius.tau_s},
      {"[mkf] wheel_radius_max_rel", c.mkf.wheel_radius.max_rel, m.wheel_radius.max_rel},
      {"[mkf] wheel_radius_min_speed_m_s", c.mkf.wheel_radius.min_speed_m_s, m.wheel_radius.min_speed_m_s},
      {"[mkf] wheel_radius_max_yaw_rate_rad_s", c.mkf.wheel_radius.max_yaw_rate_rad_s,
       m.wheel_radius.max_yaw_rate_rad_s},
      {"[mkf] wheel_radius_max_steer_rad", c.mkf.wheel_radius.max_steer_rad, m.wheel_radius.max_steer_rad},
      {"[mkf] wheel_radius_max_force_ratio", c.mkf.wheel_radius.max_force_ratio, m.wheel_radius.max_force_ratio},
      {"[mkf] wheel_radius_max_decel_m_s2", c.mkf.wheel_radius.max_decel_m_s2, m.wheel_radius.max_decel_m_s2},
      {"[mkf] wheel_radius_prior_rel", c.mkf.wheel_radius.prior_rel, m.wheel_radius.prior_rel},
      {"[mkf] wheel_radius_prior_s", c.mkf.wheel_radius.prior_s, m.wheel_radius.prior_s},
      {"[mkf] wheel_radius_common_rel", c.mkf.wheel_radius.common_rel, m.wheel_radius.common_rel},
      {"[mkf] steering_offset_tau_s", c.mkf.steering_offset.tau_s, m.steering_offset.tau_s},
      {"[mkf] steering_offset_min_speed_m_s", c.mkf.steering_offset.min_speed_m_s, m.steering_offset.min_speed_m_s},
      {"[mkf] steering_offset_max_ay_m_s2", c.mkf.steering_offset.max_ay_m_s2, m.steering_offset.max_ay_m_s2},
      {"[mkf] steering_offset_prior_s", c.mkf.steering_offset.prior_s, m.steering_offset.prior_s},
      {"[mkf] steering_offset_max_abs_rad", c.mkf.steering_offset.max_abs_rad, m.steering_offset.max_abs_rad},
      {"[mkf] steering_freeze_span_rad", c.mkf.steering_freeze_span_rad, m.steering_freeze_span_rad},
      {"[mkf] steering_freeze_max_ay_m_s2", c.mkf.steering_freeze_max_ay_m_s2, m.steering_freeze_max_ay_m_s2},
      {"[mkf] steering_freeze_min_repeats", static_cast<double>(c.mkf.steering_freeze_min_repeats),
       static_cast<double>(m.steering_freeze_min_repeats)},
  }};
  for (const Tuned& t : tuned) {
    EXPECT_EQ(t.shipped, t.library) << t.key;
  }
  for (const velest::nn::Output o : {velest::nn::Output::vx, velest::nn::Output::vy, velest::nn::Output::yaw_rate,
                                     velest::nn::Output::ax, velest::nn::Output::ay}) {
    const std::size_t i = velest::nn::index(o);
    const std::string out{velest::nn::name(o)};
    EXPECT_EQ(c.estimator.fused_variance_inflation[i], e.fused_variance_inflation[i])
        << "fused_variance_inflation_" << out;
    EXPECT_EQ(c.estimator.gru_max_std[i], e.gru_max_std[i]) << "gru_max_std_" << out;
    EXPECT_EQ(c.estimator.fused_filter_max_std[i], e.fused_filter_max_std[i]) << "fused_filter_max_std_" << out;
    EXPECT_EQ(c.estimator.fused_gate_max_std[i], e.fused_gate_max_std[i]) << "fused_gate_max_std_" << out;
    EXPECT_EQ(c.estimator.fused_outputs[i], e.fused_outputs[i]) << "fused_outputs " << out;
    EXPECT_EQ(c.estimator.fused_std_network[i], e.fused_std_network[i]) << "fused_std_network " << out;
  }
  EXPECT_EQ(c.mkf.imu_delay_compensation, m.imu_delay_compensation);
  EXPECT_EQ(c.estimator.gru_mirror_average, e.gru_mirror_average);
}

TEST(AppConfig, TheMirrorAverageCanBeTurnedOffAndABadValueIsNamed) {
  std::vector<std::string> errors;
  const velest::app::AppConfig c =
      velest::app::parse_app_config("[estimator]\ngru_mirror_average = false\n", "car.toml", errors);
  EXPECT_FALSE(c.estimator.gru_mirror_average);
  std::vector<std::string> bad;
  (void)velest::app::parse_app_config("[estimator]\ngru_mirror_average = \"yes\"\n", "car.toml", bad);
  EXPECT_THAT(bad, testing::Contains(HasSubstr("car.toml: [estimator].gru_mirror_average")));
}
