// Layouts by the Formula Student rules (make_fs_rules_layout, velest-sim track --layout fs-rules):
// every bound of kFsLayoutRules checked on the generated track itself, every technical element
// present, and the car drives it at low speed through tight corners.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>

#include "velest/sim/drive.hpp"
#include "velest/sim/track.hpp"

namespace velest::sim {
namespace {

constexpr int kSeeds = 30;

/// The longest run of the centreline that is straight (|curvature| < 1/150 m), found here
/// independently of the generator.
double longest_straight(const Track& t) {
  double best = 0.0;
  double run = 0.0;
  for (int lap = 0; lap < 2; ++lap) {  // twice round: a run across the start line counts whole
    for (std::size_t i = 0; i < t.size(); ++i) {
      run = std::abs(t.curvature(i)) < 1.0 / 150.0 ? run + t.ds_m() : 0.0;
      best = std::max(best, run);
    }
  }
  return best;
}

TEST(FsRulesTrack, EveryRuleBoundHoldsOnTheTrack) {
  const FsLayoutRules& rules = kFsLayoutRules;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const FsLayout lay = make_fs_rules_layout(static_cast<std::uint64_t>(seed), 450.0);
    const Track& t = lay.track;
    ASSERT_TRUE(t.closed());
    const std::size_t n = t.size();
    EXPECT_LT(std::hypot(t.x(n - 1) - t.x(0), t.y(n - 1) - t.y(0)), 1.0) << seed;
    EXPECT_GT(t.length_m(), 300.0) << seed;
    EXPECT_LT(t.length_m(), 1.5 * 450.0) << seed;
    EXPECT_LE(longest_straight(t), rules.max_straight_m) << seed;
    double min_outside = 1e9;
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_GE(t.w_left(i) + t.w_right(i), rules.min_width_m - 1e-9) << seed;
      const double k = t.curvature(i);
      if (std::abs(k) > 1e-6) {  // the outside edge: right of a left turn
        min_outside = std::min(min_outside, 1.0 / std::abs(k) + (k > 0 ? t.w_right(i) : t.w_left(i)));
      }
      // no crossing: parts more than 20 m apart along the track stay a track width plus 2 m apart
      if (i % 8 == 0) {
        for (std::size_t j = i + 8; j < n; j += 8) {
          const double along =
              std::min(t.ds_m() * static_cast<double>(j - i), t.length_m() - t.ds_m() * static_cast<double>(j - i));
          if (along > 20.0) {
            ASSERT_GT(std::hypot(t.x(i) - t.x(j), t.y(i) - t.y(j)), lay.width_m + 2.0) << seed << " at " << i;
          }
        }
      }
    }
    EXPECT_GE(2.0 * min_outside, rules.min_hairpin_outside_diameter_m) << seed;
    EXPECT_GE(1.0 / t.max_abs_curvature(), kFsMinCentrelineRadiusM) << seed;
  }
}

TEST(FsRulesTrack, ElementsKeepTheRulesAndEveryTechnicalOneIsThere) {
  const FsLayoutRules& rules = kFsLayoutRules;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const FsLayout lay = make_fs_rules_layout(static_cast<std::uint64_t>(seed), 450.0);
    std::set<LayoutElementKind> kinds;
    double sum = 0.0;
    for (const LayoutElement& e : lay.elements) {
      kinds.insert(e.kind);
      sum += e.length_m;
      const std::string what = std::to_string(seed) + " " + std::string(layout_element_name(e.kind));
      if (e.kind == LayoutElementKind::kStraight) {
        EXPECT_LE(e.length_m, rules.max_straight_m) << what;
      } else if (e.kind != LayoutElementKind::kClosing) {
        EXPECT_LE(2.0 * e.max_radius_m, rules.max_turn_diameter_m) << what;  // turns up to 50 m diameter
        EXPECT_GE(e.min_radius_m, kFsMinCentrelineRadiusM) << what;
        EXPECT_GE(2.0 * (e.min_radius_m + 0.5 * lay.width_m), rules.min_hairpin_outside_diameter_m) << what;
      }
      if (e.kind == LayoutElementKind::kSlalom) {
        EXPECT_GE(e.cone_spacing_m, rules.min_slalom_spacing_m) << what;
        EXPECT_LE(e.cone_spacing_m, rules.max_slalom_spacing_m) << what;
      }
      if (e.kind == LayoutElementKind::kDecreasingTurn) {
        EXPECT_LT(e.min_radius_m, 0.6 * e.max_radius_m) << what;
      }
    }
    for (const LayoutElementKind k :
         {LayoutElementKind::kHairpin, LayoutElementKind::kSlalom, LayoutElementKind::kChicane,
          LayoutElementKind::kDecreasingTurn, LayoutElementKind::kEsses, LayoutElementKind::kTurn,
          LayoutElementKind::kStraight}) {
      EXPECT_TRUE(kinds.contains(k)) << seed << " has no " << layout_element_name(k);
    }
    EXPECT_NEAR(sum, lay.track.length_m(), 0.02 * sum) << seed;  // the elements make the lap
    EXPECT_GE(lay.width_m, rules.min_width_m);
    EXPECT_LE(lay.width_m, 4.0);
  }
}

TEST(FsRulesTrack, DeterministicAndMoreTechnicalThanTheProceduralLayouts) {
  const Track a = make_fs_rules(7, 450.0);
  const Track b = make_fs_rules(7, 450.0);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.x(a.size() / 2), b.x(b.size() / 2));
  EXPECT_NE(make_fs_rules(8, 450.0).length_m(), a.length_m());
  // the share of the lap in tight corners (centreline radius below 12 m)
  double fs = 0.0;
  double proc = 0.0;
  for (int seed = 1; seed <= 10; ++seed) {
    for (const bool rules : {true, false}) {
      const Track t = rules ? make_fs_rules(static_cast<std::uint64_t>(seed), 450.0)
                            : make_autocross(static_cast<std::uint64_t>(seed), 450.0);
      std::size_t tight = 0;
      for (std::size_t i = 0; i < t.size(); ++i) {
        tight += std::abs(t.curvature(i)) > 1.0 / 12.0 ? 1U : 0U;
      }
      (rules ? fs : proc) += static_cast<double>(tight) / static_cast<double>(t.size()) / 10.0;
    }
  }
  std::printf("share of the lap at a radius below 12 m: fs-rules %.3f, procedural %.3f\n", fs, proc);
  EXPECT_GT(fs, 1.5 * proc);
}

/// The share of a drive's cornering rows (|vy| > 0.2 m/s) at low speed (5-14 m/s), where the
/// networks are weakest (issue 15); and the drive's largest distance off the centreline.
std::pair<double, double> slow_cornering(TrackKind kind, std::uint64_t seed) {
  DriveSpec d;
  d.track = kind;
  d.track_seed = seed;
  d.track_length_m = 400.0;
  d.duration_s = 60.0;
  d.aggression = 1.1;
  const DriveResult r = run_drive(d);
  std::size_t corner = 0;
  std::size_t slow_corner = 0;
  for (const TruthRow& w : r.truth) {
    if (std::abs(w.vy) > 0.2) {
      ++corner;
      slow_corner += w.vx > 5.0 && w.vx < 14.0 ? 1U : 0U;
    }
  }
  return {corner > 0 ? static_cast<double>(slow_corner) / static_cast<double>(corner) : 0.0, r.max_lateral_error_m};
}

TEST(FsRulesTrack, TheCarDrivesItSlowlyThroughTightCorners) {
  double fs = 0.0;
  double proc = 0.0;
  for (const std::uint64_t seed : {3U, 4U}) {
    const auto [share, off] = slow_cornering(TrackKind::kFsRules, seed);
    EXPECT_LT(off, 1.5) << seed;  // inside a 3 m wide track
    fs += 0.5 * share;
    proc += 0.5 * slow_cornering(TrackKind::kAutocross, seed).first;
  }
  std::printf("cornering rows at 5-14 m/s: fs-rules %.1f%%, procedural %.1f%%\n", 100.0 * fs, 100.0 * proc);
  EXPECT_GT(fs, 1.5 * proc);
}

}  // namespace
}  // namespace velest::sim
