#pragma once
/// @file
/// Tracks: a centreline with a width to each side, resampled to uniform arc
/// length. Generated (skidpad, acceleration, procedural autocross/trackdrive) or
/// loaded from a CSV of centreline points and widths.

#include <cstdint>
#include <string>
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
/// Loads a CSV of centreline points: columns x_m,y_m[,w_left_m,w_right_m] (default
/// widths 1.5 m), '#' comments and an optional header line. Closed when the first
/// and last points are within 1 m or `closed` is forced. Throws std::runtime_error
/// with the line number on bad input, std::invalid_argument for a track shorter
/// than 5 m or longer than kMaxTrackLengthM.
Track load_track_csv(const std::string& path, int closed = -1);

}  // namespace velest::sim
