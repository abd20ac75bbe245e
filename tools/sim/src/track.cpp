#include "velest/sim/track.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "velest/sim/rng.hpp"

namespace velest::sim {
Track::Track(std::string name, const std::vector<TrackPoint>& points, bool closed)
    : name_(std::move(name)), closed_(closed) {
  std::vector<TrackPoint> pts = points;
  if (closed_ && pts.size() > 1) {
    const double dx = pts.front().x_m - pts.back().x_m;
    const double dy = pts.front().y_m - pts.back().y_m;
    if (std::hypot(dx, dy) < 1e-6) {
      pts.pop_back();
    }
    pts.push_back(pts.front());
  }
  if (pts.size() < 3) {
    throw std::invalid_argument("track '" + name_ + "': need at least 3 centreline points");
  }
  std::vector<double> cum(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) {
    cum[i] = cum[i - 1] + std::hypot(pts[i].x_m - pts[i - 1].x_m, pts[i].y_m - pts[i - 1].y_m);
  }
  length_m_ = cum.back();
  if (!(length_m_ > 5.0)) {
    throw std::invalid_argument("track '" + name_ + "': shorter than 5 m");
  }
  // Sampled every 0.25 m: a centreline point far away (a typo, 1e30 m) must not ask for 4e30 samples.
  if (!(length_m_ <= kMaxTrackLengthM)) {
    throw std::invalid_argument("track '" + name_ + "': " + std::to_string(length_m_) +
                                " m long, more than the 100 km a track may be (a centreline point far off?)");
  }
  const auto n = static_cast<std::size_t>(std::llround(length_m_ / 0.25));
  ds_m_ = length_m_ / static_cast<double>(n);
  const std::size_t samples = closed_ ? n : n + 1;
  x_.resize(samples);
  y_.resize(samples);
  w_left_.resize(samples);
  w_right_.resize(samples);
  std::size_t seg = 0;
  for (std::size_t i = 0; i < samples; ++i) {
    const double s = std::min(static_cast<double>(i) * ds_m_, length_m_);
    while (seg + 2 < pts.size() && cum[seg + 1] < s) {
      ++seg;
    }
    const double len = cum[seg + 1] - cum[seg];
    const double f = len > 0.0 ? std::clamp((s - cum[seg]) / len, 0.0, 1.0) : 0.0;
    const TrackPoint& a = pts[seg];
    const TrackPoint& b = pts[seg + 1];
    x_[i] = a.x_m + f * (b.x_m - a.x_m);
    y_[i] = a.y_m + f * (b.y_m - a.y_m);
    w_left_[i] = a.w_left_m + f * (b.w_left_m - a.w_left_m);
    w_right_[i] = a.w_right_m + f * (b.w_right_m - a.w_right_m);
  }
  // heading by central differences, curvature as the smoothed heading derivative
  heading_.resize(samples);
  curvature_.assign(samples, 0.0);
  auto at = [&](std::ptrdiff_t i) {
    const auto ns = static_cast<std::ptrdiff_t>(samples);
    if (closed_) {
      i = ((i % ns) + ns) % ns;
    } else {
      i = std::clamp<std::ptrdiff_t>(i, 0, ns - 1);
    }
    return static_cast<std::size_t>(i);
  };
  for (std::size_t i = 0; i < samples; ++i) {
    const auto si = static_cast<std::ptrdiff_t>(i);
    const std::size_t a = at(si - 1);
    const std::size_t b = at(si + 1);
    heading_[i] = std::atan2(y_[b] - y_[a], x_[b] - x_[a]);
  }
  std::vector<double> raw(samples, 0.0);
  for (std::size_t i = 0; i < samples; ++i) {
    const auto si = static_cast<std::ptrdiff_t>(i);
    const std::size_t a = at(si - 1);
    const std::size_t b = at(si + 1);
    const double span = static_cast<double>(b >= a ? b - a : b + samples - a) * ds_m_;
    raw[i] = span > 0.0 ? wrap_angle(heading_[b] - heading_[a]) / span : 0.0;
  }
  constexpr std::ptrdiff_t kHalf = 4;  // +-1 m moving average
  for (std::size_t i = 0; i < samples; ++i) {
    double sum = 0.0;
    for (std::ptrdiff_t k = -kHalf; k <= kHalf; ++k) {
      sum += raw[at(static_cast<std::ptrdiff_t>(i) + k)];
    }
    curvature_[i] = sum / static_cast<double>(2 * kHalf + 1);
  }
}

std::size_t Track::index_at(double s_m) const {
  const double n = static_cast<double>(size());
  double k = std::floor(s_m / ds_m_);
  if (closed_) {
    k = std::fmod(k, n);
    if (k < 0.0) {
      k += n;
    }
  } else {
    k = std::clamp(k, 0.0, n - 1.0);
  }
  return static_cast<std::size_t>(k);
}

double Track::max_abs_curvature() const {
  double m = 0.0;
  for (double c : curvature_) {
    m = std::max(m, std::abs(c));
  }
  return m;
}

void Track::write_csv(const std::string& path) const {
  std::ofstream f(path);
  if (!f) {
    throw std::runtime_error("cannot write " + path);
  }
  f << "# velest track '" << name_ << "'" << (closed_ ? " closed" : " open") << "\n";
  f << "x_m,y_m,w_left_m,w_right_m\n";
  char buf[128];
  for (std::size_t i = 0; i < size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.3f,%.3f\n", x_[i], y_[i], w_left_[i], w_right_[i]);
    f << buf;
  }
}

Track make_skidpad() {
  constexpr double kR = 9.125;
  constexpr double kW = 1.5;
  constexpr int kSteps = 720;  // per two laps
  std::vector<TrackPoint> p;
  p.reserve(30 + 2 * kSteps + 51);
  for (int i = 0; i < 30; ++i) {  // 15 m entry
    p.push_back({-15.0 + 0.5 * i, 0.0, kW, kW});
  }
  // right circle (clockwise), centre (0, -R), two laps from the crossing point
  for (int k = 0; k < kSteps; ++k) {
    const double th = kPi / 2.0 - 4.0 * kPi * k / kSteps;
    p.push_back({kR * std::cos(th), -kR + kR * std::sin(th), kW, kW});
  }
  // left circle (counter-clockwise), centre (0, +R)
  for (int k = 0; k < kSteps; ++k) {
    const double th = -kPi / 2.0 + 4.0 * kPi * k / kSteps;
    p.push_back({kR * std::cos(th), kR + kR * std::sin(th), kW, kW});
  }
  for (int i = 0; i <= 50; ++i) {  // 25 m exit
    p.push_back({0.5 * i, 0.0, kW, kW});
  }
  return Track("skidpad", p, false);
}

Track make_acceleration() {
  std::vector<TrackPoint> p;
  p.reserve(201);
  for (int i = 0; i <= 200; ++i) {
    p.push_back({1.0 * i, 0.0, 1.5, 1.5});
  }
  return Track("acceleration", p, false);
}

namespace {

struct Turtle {
  double x = 0.0, y = 0.0, h = 0.0;
  std::vector<TrackPoint> pts;
  double w = 1.5;
  void straight(double len) {
    const int n = std::max(1, static_cast<int>(len));
    for (int i = 0; i < n; ++i) {
      x += std::cos(h) * len / n;
      y += std::sin(h) * len / n;
      pts.push_back({x, y, w, w});
    }
  }
  void arc(double radius, double angle) {  // angle > 0: left
    const int n = std::max(2, static_cast<int>(std::abs(angle) * radius / 0.5));
    for (int i = 0; i < n; ++i) {
      const double dh = angle / n;
      const double chord = 2.0 * radius * std::sin(std::abs(dh) / 2.0);
      x += std::cos(h + dh / 2.0) * chord;
      y += std::sin(h + dh / 2.0) * chord;
      h += dh;
      pts.push_back({x, y, w, w});
    }
  }
};

// Cubic Hermite from (p0, heading h0) to (p1, heading h1), appended at ~0.5 m spacing.
void hermite(Turtle& t, double x1, double y1, double h1) {
  const double x0 = t.x;
  const double y0 = t.y;
  const double d = std::hypot(x1 - x0, y1 - y0);
  const double tx0 = std::cos(t.h) * d;
  const double ty0 = std::sin(t.h) * d;
  const double tx1 = std::cos(h1) * d;
  const double ty1 = std::sin(h1) * d;
  const int n = std::max(4, static_cast<int>(2.0 * d));
  for (int i = 1; i <= n; ++i) {
    const double u = static_cast<double>(i) / n;
    const double h00 = 2 * u * u * u - 3 * u * u + 1;
    const double h10 = u * u * u - 2 * u * u + u;
    const double h01 = -2 * u * u * u + 3 * u * u;
    const double h11 = u * u * u - u * u;
    t.pts.push_back(
        {h00 * x0 + h10 * tx0 + h01 * x1 + h11 * tx1, h00 * y0 + h10 * ty0 + h01 * y1 + h11 * ty1, t.w, t.w});
  }
  t.x = x1;
  t.y = y1;
  t.h = h1;
}

// True when two parts of the centreline more than 20 m apart along it come closer than `gap`.
bool self_intersects(const std::vector<TrackPoint>& p, double gap) {
  std::vector<double> cum(p.size(), 0.0);
  for (std::size_t i = 1; i < p.size(); ++i) {
    cum[i] = cum[i - 1] + std::hypot(p[i].x_m - p[i - 1].x_m, p[i].y_m - p[i - 1].y_m);
  }
  const double total = cum.back();
  for (std::size_t i = 0; i < p.size(); i += 2) {
    for (std::size_t j = i + 2; j < p.size(); j += 2) {
      const double along = std::min(cum[j] - cum[i], total - (cum[j] - cum[i]));
      if (along < 20.0) {
        continue;
      }
      if (std::hypot(p[i].x_m - p[j].x_m, p[i].y_m - p[j].y_m) < gap) {
        return true;
      }
    }
  }
  return false;
}

}  // namespace

Track make_autocross(std::uint64_t seed, double target_length_m) {
  target_length_m = std::clamp(target_length_m, 200.0, 1500.0);
  Rng rng(derive_seed(seed, 0xA0C));
  for (int attempt = 0; attempt < 3000; ++attempt) {
    Turtle t;
    t.w = rng.uniform(1.5, 2.0);  // >= 3 m wide [fsrules]
    t.pts.push_back({0.0, 0.0, t.w, t.w});
    t.straight(rng.uniform(20.0, 40.0));
    double length = 0.0;
    int hairpins = 0;
    int slaloms = 0;
    const double target_turn = 2.0 * kPi;
    while (length < 0.8 * target_length_m) {
      const double done = length / target_length_m;
      const double p_left = std::clamp(0.5 + (target_turn * done - t.h) / kPi, 0.1, 0.9);
      const double dir = rng.uniform() < p_left ? 1.0 : -1.0;
      const double u = rng.uniform();
      const std::size_t before = t.pts.size();
      if (u < 0.30) {
        t.straight(rng.uniform(10.0, 70.0));  // straights <= 80 m [fsrules]
      } else if (u < 0.75) {
        t.arc(rng.uniform(7.0, 25.0), dir * rng.uniform(0.6, 2.6));  // turns <= 50 m diameter
      } else if (u < 0.87 && hairpins < 2) {
        t.arc(rng.uniform(4.6, 6.0), dir * kPi);  // hairpin, >= 9 m outside diameter
        ++hairpins;
      } else if (slaloms < 1) {
        // slalom: cones 10-12 m apart, the path weaves +-1.2 m
        const double spacing = rng.uniform(10.0, 12.0);
        const double amp = 1.2;
        const double k = kPi / spacing;
        const double r = 1.0 / (amp * k * k);  // peak curvature of the weave
        const double ang = 2.0 * std::asin(std::min(1.0, spacing / (2.0 * r)));
        for (int i = 0; i < 4; ++i) {
          t.arc(r, (i % 2 == 0 ? 1.0 : -1.0) * ang * (i == 0 || i == 3 ? 0.5 : 1.0));
        }
        ++slaloms;
      } else {
        t.straight(rng.uniform(10.0, 40.0));
      }
      for (std::size_t i = before; i < t.pts.size(); ++i) {
        length += std::hypot(t.pts[i].x_m - t.pts[i - 1].x_m, t.pts[i].y_m - t.pts[i - 1].y_m);
      }
    }
    // close: turn towards the start and join it with a Hermite curve along the start heading
    const double close_h = 2.0 * kPi * std::round(t.h / (2.0 * kPi));
    if (std::abs(t.h - close_h) > 1.2 * kPi) {
      continue;
    }
    hermite(t, -10.0, 0.0, close_h);
    t.straight(9.0);
    t.pts.pop_back();
    if (self_intersects(t.pts, 7.0)) {
      continue;
    }
    Track tr("autocross-" + std::to_string(seed), t.pts, true);
    const double min_radius = 1.0 / std::max(1e-9, tr.max_abs_curvature());
    if (min_radius >= 4.4 && tr.length_m() < 1.5 * target_length_m) {
      return tr;
    }
  }
  throw std::runtime_error("make_autocross: no valid layout for seed " + std::to_string(seed));
}

std::string_view layout_element_name(LayoutElementKind k) {
  switch (k) {
    case LayoutElementKind::kStraight:
      return "straight";
    case LayoutElementKind::kTurn:
      return "turn";
    case LayoutElementKind::kHairpin:
      return "hairpin";
    case LayoutElementKind::kSlalom:
      return "slalom";
    case LayoutElementKind::kChicane:
      return "chicane";
    case LayoutElementKind::kDecreasingTurn:
      return "decreasing_turn";
    case LayoutElementKind::kEsses:
      return "esses";
    case LayoutElementKind::kClosing:
      return "closing";
  }
  return "?";
}

namespace {

double polyline_length(const std::vector<TrackPoint>& p, std::size_t from) {
  double len = 0.0;
  for (std::size_t i = std::max<std::size_t>(from, 1); i < p.size(); ++i) {
    len += std::hypot(p[i].x_m - p[i - 1].x_m, p[i].y_m - p[i - 1].y_m);
  }
  return len;
}

/// The longest run of the closed track's centreline with |curvature| below `flat` [m].
double longest_flat_run_m(const Track& t, double flat) {
  const std::size_t n = t.size();
  std::size_t start = 0;
  while (start < n && std::abs(t.curvature(start)) < flat) {
    ++start;
  }
  if (start == n) {
    return t.length_m();
  }
  double longest = 0.0;
  double run = 0.0;
  for (std::size_t k = 1; k <= n; ++k) {  // from a curved sample once round the loop
    if (std::abs(t.curvature((start + k) % n)) < flat) {
      run += t.ds_m();
      longest = std::max(longest, run);
    } else {
      run = 0.0;
    }
  }
  return longest;
}

/// Emits one element with the turtle; returns what the rules constrain of it.
LayoutElement fs_element(Turtle& t, Rng& rng, LayoutElementKind kind, double dir, double half_width) {
  const FsLayoutRules& rules = kFsLayoutRules;
  const std::size_t before = t.pts.size() - 1;
  LayoutElement e{kind, 0.0, 0.0, 0.0, 0.0};
  switch (kind) {
    case LayoutElementKind::kStraight:
      t.straight(rng.uniform(10.0, 0.75 * rules.max_straight_m));
      break;
    case LayoutElementKind::kTurn: {
      // competition layouts favour tight turns: radii skewed towards the small end
      const double u = rng.uniform();
      const double r = 6.0 + (0.5 * rules.max_turn_diameter_m - 6.0) * u * std::sqrt(u);
      t.arc(r, dir * rng.uniform(0.5, 2.4));
      e.min_radius_m = e.max_radius_m = r;
      break;
    }
    case LayoutElementKind::kHairpin: {
      const double outside = rng.uniform(0.5 * rules.min_hairpin_outside_diameter_m, 6.5);
      const double r = std::max(kFsMinCentrelineRadiusM, outside - half_width);
      t.arc(r, dir * kPi * rng.uniform(0.9, 1.05));
      e.min_radius_m = e.max_radius_m = r;
      break;
    }
    case LayoutElementKind::kSlalom: {
      const double spacing = rng.uniform(rules.min_slalom_spacing_m, rules.max_slalom_spacing_m);
      const double k = kPi / spacing;
      const double amp = std::min(1.2, 1.0 / ((kFsMinCentrelineRadiusM + 0.5) * k * k));
      const double r = 1.0 / (amp * k * k);  // peak curvature of the weave
      const double ang = 2.0 * std::asin(std::min(1.0, spacing / (2.0 * r)));
      const int cones = 4 + static_cast<int>(rng.below(3));
      for (int i = 0; i < cones; ++i) {
        t.arc(r, (i % 2 == 0 ? 1.0 : -1.0) * dir * ang * (i == 0 || i == cones - 1 ? 0.5 : 1.0));
      }
      e.min_radius_m = e.max_radius_m = r;
      e.cone_spacing_m = spacing;
      break;
    }
    case LayoutElementKind::kChicane: {
      const double r = rng.uniform(7.0, 14.0);
      const double a = rng.uniform(0.35, 0.7);
      t.arc(r, dir * a);
      t.arc(r, -2.0 * dir * a);
      t.arc(r, dir * a);
      e.min_radius_m = e.max_radius_m = r;
      break;
    }
    case LayoutElementKind::kDecreasingTurn: {
      const double r0 = rng.uniform(14.0, 0.5 * rules.max_turn_diameter_m);
      const double total = rng.uniform(1.6, 2.8);
      const std::array<double, 3> radii{r0, 0.7 * r0, std::max(kFsMinCentrelineRadiusM + 1.0, 0.45 * r0)};
      for (const double r : radii) {
        t.arc(r, dir * total / 3.0);
      }
      e.min_radius_m = radii[2];
      e.max_radius_m = r0;
      break;
    }
    case LayoutElementKind::kEsses: {
      const double r1 = rng.uniform(8.0, 16.0);
      const double r2 = rng.uniform(8.0, 16.0);
      t.arc(r1, dir * rng.uniform(0.8, 1.6));
      t.arc(r2, -dir * rng.uniform(0.8, 1.6));
      e.min_radius_m = std::min(r1, r2);
      e.max_radius_m = std::max(r1, r2);
      break;
    }
    case LayoutElementKind::kClosing:
      break;
  }
  e.length_m = polyline_length(t.pts, before + 1);
  return e;
}

/// Drives the turtle to within `within` of (tx, ty): a turn towards it, then a straight towards it, as
/// often as needed (a chicane where a straight would follow a straight). False when it does not get there.
bool fs_home(Turtle& t, Rng& rng, double tx, double ty, double within, double half_width,
             std::vector<LayoutElement>& els) {
  for (int hop = 0; hop < 8; ++hop) {
    const double dist = std::hypot(tx - t.x, ty - t.y);
    if (dist <= within) {
      return true;
    }
    const double dh = wrap_angle(std::atan2(ty - t.y, tx - t.x) - t.h);
    if (std::abs(dh) > 0.15) {
      const std::size_t before = t.pts.size() - 1;
      const double r = rng.uniform(6.0, 15.0);
      t.arc(r, dh);
      els.push_back({LayoutElementKind::kTurn, polyline_length(t.pts, before + 1), r, r, 0.0});
    } else if (els.back().kind == LayoutElementKind::kStraight) {
      els.push_back(fs_element(t, rng, LayoutElementKind::kChicane, rng.uniform() < 0.5 ? 1.0 : -1.0, half_width));
    }
    const double run = std::min(std::hypot(tx - t.x, ty - t.y) - 0.5 * within, 60.0);
    if (run > 5.0 && std::abs(wrap_angle(std::atan2(ty - t.y, tx - t.x) - t.h)) < 0.3) {
      const std::size_t before = t.pts.size() - 1;
      t.straight(run);
      els.push_back({LayoutElementKind::kStraight, polyline_length(t.pts, before + 1), 0.0, 0.0, 0.0});
    }
  }
  return std::hypot(tx - t.x, ty - t.y) <= within;
}

}  // namespace

FsLayout make_fs_rules_layout(std::uint64_t seed, double target_length_m) {
  target_length_m = std::clamp(target_length_m, 200.0, 1500.0);
  const FsLayoutRules& rules = kFsLayoutRules;
  Rng rng(derive_seed(seed, 0xF5F5));
  for (int attempt = 0; attempt < 3000; ++attempt) {
    Turtle t;
    const double half = rng.uniform(0.5 * rules.min_width_m, 2.0);  // 3-4 m wide
    t.w = half;
    t.pts.push_back({0.0, 0.0, half, half});
    std::vector<LayoutElement> els;
    t.straight(rng.uniform(10.0, 25.0));  // the start straight (the closing join continues it)
    els.push_back({LayoutElementKind::kStraight, polyline_length(t.pts, 1), 0.0, 0.0, 0.0});
    // every layout has each technical element once, at a random place
    std::array<LayoutElementKind, 5> must{LayoutElementKind::kHairpin, LayoutElementKind::kSlalom,
                                          LayoutElementKind::kChicane, LayoutElementKind::kDecreasingTurn,
                                          LayoutElementKind::kEsses};
    for (std::size_t i = must.size() - 1; i > 0; --i) {
      std::swap(must[i], must[static_cast<std::size_t>(rng.below(i + 1))]);
    }
    std::size_t next_must = 0;
    int hairpins = 0;
    int slaloms = 0;
    double length = els.back().length_m;
    while (length < 0.8 * target_length_m || next_must < must.size()) {
      const double done = length / target_length_m;
      const double p_left = std::clamp(0.5 + (2.0 * kPi * done - t.h) / kPi, 0.1, 0.9);
      const double dir = rng.uniform() < p_left ? 1.0 : -1.0;
      LayoutElementKind kind = LayoutElementKind::kTurn;
      if (next_must < must.size() && (rng.uniform() < 0.35 || length >= 0.8 * target_length_m)) {
        kind = must[next_must++];
      } else {
        const double u = rng.uniform();
        if (u < 0.28) {
          kind = LayoutElementKind::kStraight;
        } else if (u < 0.62) {
          kind = LayoutElementKind::kTurn;
        } else if (u < 0.74) {
          kind = hairpins < 3 ? LayoutElementKind::kHairpin : LayoutElementKind::kTurn;
        } else if (u < 0.84) {
          kind = LayoutElementKind::kChicane;
        } else if (u < 0.93) {
          kind = LayoutElementKind::kEsses;
        } else {
          kind = slaloms < 2 ? LayoutElementKind::kSlalom : LayoutElementKind::kDecreasingTurn;
        }
      }
      if (kind == LayoutElementKind::kStraight && els.back().kind == LayoutElementKind::kStraight) {
        kind = LayoutElementKind::kTurn;  // two straights in a row would be one longer than drawn
      }
      hairpins += kind == LayoutElementKind::kHairpin ? 1 : 0;
      slaloms += kind == LayoutElementKind::kSlalom ? 1 : 0;
      els.push_back(fs_element(t, rng, kind, dir, half));
      length += els.back().length_m;
    }
    // home in on the start with turns and straights (no long sweeper back to it): first to a point
    // 70 m behind the start line, then to one 35 m behind it, then a smooth join along the start heading
    if (!fs_home(t, rng, -70.0, 0.0, 20.0, half, els) || !fs_home(t, rng, -35.0, 0.0, 8.0, half, els)) {
      continue;
    }
    const double close_h = 2.0 * kPi * std::round(t.h / (2.0 * kPi));
    const std::size_t before = t.pts.size() - 1;
    hermite(t, -10.0, 0.0, close_h);
    t.straight(9.0);
    t.pts.pop_back();
    els.push_back({LayoutElementKind::kClosing, polyline_length(t.pts, before + 1), 0.0, 0.0, 0.0});
    if (self_intersects(t.pts, 7.0)) {
      continue;
    }
    Track tr("fs-rules-" + std::to_string(seed), t.pts, true);
    const double min_radius = 1.0 / std::max(1e-9, tr.max_abs_curvature());
    if (min_radius < kFsMinCentrelineRadiusM || tr.length_m() > 1.5 * target_length_m ||
        longest_flat_run_m(tr, 1.0 / 150.0) > rules.max_straight_m) {
      continue;
    }
    return {tr, els, 2.0 * half};
  }
  throw std::runtime_error("make_fs_rules_layout: no valid layout for seed " + std::to_string(seed));
}

Track make_fs_rules(std::uint64_t seed, double target_length_m) {
  return make_fs_rules_layout(seed, target_length_m).track;
}

Track load_track_csv(const std::string& path, int closed) {
  std::ifstream f(path);
  if (!f) {
    throw std::runtime_error("track csv: cannot open " + path);
  }
  std::vector<TrackPoint> pts;
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (line.empty() || line[0] == '#') {
      continue;
    }
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    bool numeric = true;
    while (std::getline(ss, cell, ',')) {
      char* end = nullptr;
      const double d = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || !std::isfinite(d)) {
        numeric = false;
        break;
      }
      v.push_back(d);
    }
    if (!numeric) {
      if (pts.empty() && line_no <= 50) {
        continue;  // header line
      }
      std::string msg = path;
      msg += ":" + std::to_string(line_no) + ": not a number in '";
      msg += line;
      msg += "'";
      throw std::runtime_error(msg);
    }
    if (v.size() != 2 && v.size() != 4) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 2 or 4 columns");
    }
    const double wl = v.size() == 4 ? v[2] : 1.5;
    const double wr = v.size() == 4 ? v[3] : 1.5;
    if (wl <= 0.0 || wr <= 0.0) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": widths must be positive");
    }
    pts.push_back({v[0], v[1], wl, wr});
  }
  if (pts.size() < 3) {
    throw std::runtime_error(path + ": need at least 3 centreline points");
  }
  bool is_closed = false;
  if (closed >= 0) {
    is_closed = closed != 0;
  } else {
    is_closed = std::hypot(pts.front().x_m - pts.back().x_m, pts.front().y_m - pts.back().y_m) < 1.0;
  }
  std::string name = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
  return Track(name, pts, is_closed);
}

}  // namespace velest::sim
