// The held-out benchmark's plan and the reserved seeds: every benchmark drive's seeds are reserved,
// the dataset generator refuses reserved seeds, the groups are the issue's.
#include "velest/sim/benchmark.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

#include "test_paths.hpp"
#include "velest/sim/reserved_seeds.hpp"

namespace velest::sim {
namespace {

TEST(Benchmark, PlanIsFixedGroupedAndOnReservedSeeds) {
  const auto plan = benchmark_plan();
  const auto again = benchmark_plan();
  ASSERT_EQ(plan.size(), again.size());
  std::map<std::string, int> per_group;
  std::set<std::uint64_t> seeds;
  std::set<std::string> names;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const DriveSpec& d = plan[i].spec;
    EXPECT_EQ(d.name, again[i].spec.name);
    EXPECT_EQ(d.seed, again[i].spec.seed);
    EXPECT_EQ(d.split, kBenchmarkSplit);
    EXPECT_TRUE(kBenchmarkDriveSeeds.contains(d.seed)) << d.name;
    EXPECT_TRUE(kBenchmarkTrackSeeds.contains(d.track_seed)) << d.name;
    EXPECT_TRUE(seeds.insert(d.seed).second) << d.name;
    EXPECT_TRUE(names.insert(d.name).second) << d.name;
    ++per_group[plan[i].group];
    if (d.variation) {
      EXPECT_TRUE(kBenchmarkDriveSeeds.contains(d.variation->seed)) << d.name;
      EXPECT_TRUE(variation_in_ranges(*d.variation)) << d.name;
      EXPECT_EQ(d.variation->ambient_C, d.ambient_C);
    }
    const std::string& g = plan[i].group;
    if (g == "hot") {
      EXPECT_GE(d.ambient_C, 55.0);
    } else if (g == "high_aggression") {
      EXPECT_GE(d.aggression, 1.25);
    } else if (g == "wet_limit") {
      EXPECT_EQ(d.surface, SurfaceKind::kWet);
      EXPECT_GE(d.aggression, 1.15);
    } else if (g == "faults") {
      EXPECT_GE(d.faults.size(), 2U);  // the bus's rare frame loss and the group's faults
    } else if (g == "nominal") {
      EXPECT_FALSE(d.variation.has_value());
    }
  }
  ASSERT_EQ(per_group.size(), kBenchmarkGroups.size());
  for (const std::string_view g : kBenchmarkGroups) {
    EXPECT_EQ(per_group[std::string(g)], 3) << g;
  }
}

TEST(Benchmark, HeldOutAndBenchmarkSeedsAreReserved) {
  for (std::uint64_t s = kHeldOutDriveSeeds.first; s <= kHeldOutDriveSeeds.last; ++s) {
    EXPECT_TRUE(is_reserved_seed(s));
  }
  for (std::uint64_t s = kHeldOutTrackSeeds.first; s <= kHeldOutTrackSeeds.last; ++s) {
    EXPECT_TRUE(is_reserved_seed(s));
  }
  EXPECT_FALSE(is_reserved_seed(1));
  EXPECT_FALSE(is_reserved_seed(9099));
  EXPECT_FALSE(is_reserved_seed(9300));
}

TEST(Benchmark, TheDatasetGeneratorRefusesReservedSeeds) {
  const auto dir = velest::test::temp_path("reserved_test");
  try {
    (void)generate_dataset(dir, 9150, write_drive_files, false);
    FAIL() << "a reserved dataset seed was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dataset seed 9150 is reserved"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir));  // refused before anything is written
  // a plan whose derived drive, track or variation seed is reserved
  std::vector<PlannedDrive> plan = standard_plan(3, {.randomise = true});
  EXPECT_NO_THROW(check_not_reserved(3, plan));
  plan[2].spec.track_seed = 9205;  // train_autox_flat (a fixed track's seed is not used)
  EXPECT_THROW(check_not_reserved(3, plan), std::invalid_argument);
  plan = standard_plan(3, {.randomise = true});
  plan[2].spec.variation->seed = 9140;
  EXPECT_THROW(check_not_reserved(3, plan), std::invalid_argument);
  plan = standard_plan(3);
  plan[0].spec.seed = 9101;
  EXPECT_THROW(check_not_reserved(3, plan), std::invalid_argument);
}

TEST(Benchmark, RandomisedDatasetIsOptIn) {
  for (const PlannedDrive& p : standard_plan(1)) {
    EXPECT_FALSE(p.spec.variation.has_value()) << p.spec.name;
  }
  const auto a = standard_plan(1, {.randomise = true});
  const auto b = standard_plan(1, {.randomise = true});
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(a[i].spec.variation.has_value());
    EXPECT_EQ(a[i].spec.variation->mass_scale, b[i].spec.variation->mass_scale);
    EXPECT_EQ(a[i].spec.aggression, a[i].spec.variation->aggression);
    EXPECT_TRUE(variation_in_ranges(*a[i].spec.variation));
  }
}

}  // namespace
}  // namespace velest::sim
