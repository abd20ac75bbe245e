#pragma once
/// @file
/// Tracks: a centreline with a width to each side, resampled to uniform arc
/// length. Generated (skidpad, acceleration, procedural autocross/trackdrive) or
/// loaded from a CSV of centreline points and widths.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace velest::sim {

inline constexpr double kPi = 3.141592653589793;

/// An angle brought into [-pi, pi] (by whole turns: the same arithmetic
/// everywhere, so drives stay byte-identical).
[[nodiscard]] inline double wrap_angle(double a) noexcept {
  while (a > kPi) {
    a -= 2.0 * kPi;
  }
  while (a < -kPi) {
    a += 2.0 * kPi;
  }
  return a;
}

struct TrackPoint {
  double x_m, y_m;
  double w_left_m, w_right_m;  ///< distance to the left/right track edge (cones)
};

/// The longest track a Track samples (every 0.25 m): 100 km.
inline constexpr double kMaxTrackLengthM = 100'000.0;

class Track {
 public:
  /// Builds a track from a polyline; `closed` joins the last point to the first.
  /// Throws std::invalid_argument for fewer than 3 points or a degenerate polyline.
  Track(std::string name, const std::vector<TrackPoint>& points, bool closed);

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] bool closed() const { return closed_; }
  [[nodiscard]] double length_m() const { return length_m_; }
  [[nodiscard]] std::size_t size() const { return x_.size(); }
  [[nodiscard]] double ds_m() const { return ds_m_; }

  // Samples i in [0, size()), at arc length s = i * ds.
  [[nodiscard]] double x(std::size_t i) const { return x_[i]; }
  [[nodiscard]] double y(std::size_t i) const { return y_[i]; }
  [[nodiscard]] double heading(std::size_t i) const { return heading_[i]; }
  [[nodiscard]] double curvature(std::size_t i) const { return curvature_[i]; }
  [[nodiscard]] double w_left(std::size_t i) const { return w_left_[i]; }
  [[nodiscard]] double w_right(std::size_t i) const { return w_right_[i]; }
  /// Index at arc length s (wrapped on closed tracks, clamped on open ones).
  [[nodiscard]] std::size_t index_at(double s_m) const;
  [[nodiscard]] double max_abs_curvature() const;

  /// Writes the resampled centreline as CSV (x_m,y_m,w_left_m,w_right_m), readable by load_track_csv.
  void write_csv(const std::string& path) const;

 private:
  std::string name_;
  bool closed_;
  double ds_m_ = 0.25;
  double length_m_ = 0.0;
  std::vector<double> x_, y_, heading_, curvature_, w_left_, w_right_;
};

/// Formula Student skidpad: entry, two laps of the right circle, two of the left, exit
/// (centreline radius 9.125 m, lane 3 m).
Track make_skidpad();
/// Formula Student acceleration: standing start, 75 m, then a run-out for braking.
Track make_acceleration();
/// A closed, cone-bounded Formula Student style track: straights, sweepers, hairpins
/// (radius >= 4.5 m), a slalom; length roughly `target_length_m` (200..1500 m).
Track make_autocross(std::uint64_t seed, double target_length_m = 450.0);
/// The Formula Student rules' limits for autocross and trackdrive layouts [fsrules D7/D8], which
/// make_fs_rules_layout keeps (test_sim_track checks every one on generated layouts).
struct FsLayoutRules {
  double max_straight_m = 80.0;                 ///< straights: no longer than 80 m
  double max_turn_diameter_m = 50.0;            ///< constant turns: up to 50 m diameter (centreline)
  double min_hairpin_outside_diameter_m = 9.0;  ///< hairpins: at least 9 m outside diameter
  double min_slalom_spacing_m = 7.5;            ///< slalom cones in a straight line, 7.5-12 m apart
  double max_slalom_spacing_m = 12.0;
  double min_width_m = 3.0;  ///< track width
};
inline constexpr FsLayoutRules kFsLayoutRules{};
/// The smallest centreline radius velest-sim's car drives (23 deg of steering at the road wheels,
/// 1.53 m wheelbase: 3.6 m at the rear axle) with a margin [m]; tighter than the rules' hairpin.
inline constexpr double kFsMinCentrelineRadiusM = 4.0;

enum class LayoutElementKind : std::uint8_t {
  kStraight,
  kTurn,            ///< a constant-radius turn
  kHairpin,         ///< about 180 deg at the tightest radius
  kSlalom,          ///< cones in a straight line, the path weaves through them
  kChicane,         ///< a quick left-right (or right-left) with no net change of heading
  kDecreasingTurn,  ///< one turn in three arcs, each tighter than the last
  kEsses,           ///< two turns in opposite directions, back to back
  kClosing,         ///< the join back to the start (a smooth curve and a straight)
};
std::string_view layout_element_name(LayoutElementKind k);

/// One element of a generated layout, with what the rules constrain of it.
struct LayoutElement {
  LayoutElementKind kind;
  double length_m;        ///< along the centreline
  double min_radius_m;    ///< the tightest centreline radius (0 for a straight)
  double max_radius_m;    ///< the widest constant radius of its arcs (0 for a straight)
  double cone_spacing_m;  ///< slalom: the cones' spacing (else 0)
};

struct FsLayout {
  Track track;
  std::vector<LayoutElement> elements;
  double width_m;  ///< the track's width (both edges)
};

/// A closed layout by the Formula Student rules (kFsLayoutRules), in proportions like those of
/// competition trackdrives: short straights, many tight constant turns, two or three hairpins, a
/// slalom, chicanes, esses and a decreasing-radius turn in every layout (the technical low-speed
/// sections); width 3-4 m; length roughly `target_length_m` (200..1500 m). Deterministic in the seed.
FsLayout make_fs_rules_layout(std::uint64_t seed, double target_length_m = 450.0);
/// make_fs_rules_layout's track.
Track make_fs_rules(std::uint64_t seed, double target_length_m = 450.0);

/// Loads a CSV of centreline points: columns x_m,y_m[,w_left_m,w_right_m] (default
/// widths 1.5 m), '#' comments and an optional header line. Closed when the first
/// and last points are within 1 m or `closed` is forced. Throws std::runtime_error
/// with the line number on bad input, std::invalid_argument for a track shorter
/// than 5 m or longer than kMaxTrackLengthM.
Track load_track_csv(const std::string& path, int closed = -1);

}  // namespace velest::sim
