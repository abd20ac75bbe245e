#include "importer.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "velest/app/app_config.hpp"
#include "velest/app/can_layouts.hpp"
#include "velest/app/estimator.hpp"
#include "velest/drivers/can_layout.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"

namespace velest::import {

using nn::Output;
using nn::Signal;

std::string_view name(RefSensor s) noexcept {
  switch (s) {
    case RefSensor::kOpticalVx:
      return "optical_vx";
    case RefSensor::kOpticalVy:
      return "optical_vy";
    case RefSensor::kGnssVx:
      return "gnss_vx";
    case RefSensor::kGnssVy:
      return "gnss_vy";
  }
  return "?";
}

namespace {

constexpr std::array<RefSensor, kRefSensorCount> kRefSensors{RefSensor::kOpticalVx, RefSensor::kOpticalVy,
                                                             RefSensor::kGnssVx, RefSensor::kGnssVy};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fixed(double v, int digits) {
  std::array<char, 64> b{};
  std::snprintf(b.data(), b.size(), "%.*f", digits, v);
  return b.data();
}
// Joins pieces (error messages; one allocation).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (const std::string_view p : parts) {
    out.append(p);
  }
  return out;
}
/// The largest |time| a drive's timestamps may have, in s (t0_unix_s, and the time column): unix time
/// up to the year 2096, so that t0 + t in ns fits 64 bits.
constexpr double kMaxTimeS = 4e9;

std::string num(double v) {
  std::array<char, 64> b{};
  std::snprintf(b.data(), b.size(), "%g", v);
  return b.data();
}

// ------------------------------------------------------------------------------------------ sensor groups
// One CAN frame of velest's DBC = one group of columns sampled together.
enum class Group : unsigned char { kImu1, kImu2, kInvFl, kInvFr, kInvRl, kInvRr, kSteering, kOptical, kGnss };
constexpr std::size_t kGroupCount = 9;
constexpr std::array<std::string_view, kGroupCount> kGroupNames{
    "IMU1", "IMU2", "INVERTER_FL", "INVERTER_FR", "INVERTER_RL", "INVERTER_RR", "STEERING", "OPTICAL", "GNSS"};
constexpr std::size_t kMaxFields = 3;

struct Slot {
  Group group;
  std::size_t field;  // in the frame's canonical signal order
};

Slot slot_of(Signal s) noexcept {
  switch (s) {
    case Signal::imu1_ax:
      return {Group::kImu1, 0};
    case Signal::imu1_ay:
      return {Group::kImu1, 1};
    case Signal::imu1_yaw_rate:
      return {Group::kImu1, 2};
    case Signal::imu2_ax:
      return {Group::kImu2, 0};
    case Signal::imu2_ay:
      return {Group::kImu2, 1};
    case Signal::imu2_yaw_rate:
      return {Group::kImu2, 2};
    case Signal::wheel_speed_fl:
      return {Group::kInvFl, 0};
    case Signal::wheel_speed_fr:
      return {Group::kInvFr, 0};
    case Signal::wheel_speed_rl:
      return {Group::kInvRl, 0};
    case Signal::wheel_speed_rr:
      return {Group::kInvRr, 0};
    case Signal::torque_fl:
      return {Group::kInvFl, 1};
    case Signal::torque_fr:
      return {Group::kInvFr, 1};
    case Signal::torque_rl:
      return {Group::kInvRl, 1};
    case Signal::torque_rr:
      return {Group::kInvRr, 1};
    case Signal::steering_angle:
      return {Group::kSteering, 0};
    case Signal::optical_vx:  // the mapping has them as [reference_sensors] only
      return {Group::kOptical, 0};
    case Signal::optical_vy:
      return {Group::kOptical, 1};
    case Signal::gnss_vx:
      return {Group::kGnss, 0};
    case Signal::gnss_vy:
      return {Group::kGnss, 1};
  }
  return {Group::kSteering, 0};
}

Slot slot_of(RefSensor s) noexcept {
  switch (s) {
    case RefSensor::kOpticalVx:
      return {Group::kOptical, 0};
    case RefSensor::kOpticalVy:
      return {Group::kOptical, 1};
    case RefSensor::kGnssVx:
      return {Group::kGnss, 0};
    case RefSensor::kGnssVy:
      return {Group::kGnss, 1};
  }
  return {Group::kOptical, 0};
}

bool is_wheel_speed(Signal s) noexcept {
  return std::find(nn::kWheelSpeedSignals.begin(), nn::kWheelSpeedSignals.end(), s) != nn::kWheelSpeedSignals.end();
}
bool is_torque(Signal s) noexcept {
  return std::find(nn::kWheelTorqueSignals.begin(), nn::kWheelTorqueSignals.end(), s) != nn::kWheelTorqueSignals.end();
}
std::size_t wheel_of(Signal s) noexcept { return static_cast<std::size_t>(slot_of(s).group) - 2; }

// Velest values of one group (wheel-side SI) -> the message on the bus.
drivers::Message make_message(Group g, const std::array<double, kMaxFields>& v, const app::CarConfig& car) {
  const auto f = [](double x) { return static_cast<float>(x); };
  switch (g) {
    case Group::kImu1:
      return drivers::Imu1{f(v[0]), f(v[1]), f(v[2])};
    case Group::kImu2:
      return drivers::Imu2{f(v[0]), f(v[1]), f(v[2])};
    case Group::kInvFl:
    case Group::kInvFr:
    case Group::kInvRl:
    case Group::kInvRr:
      return drivers::Inverter{static_cast<std::uint8_t>(static_cast<std::size_t>(g) - 2),
                               f(wheel_rad_s_to_motor_rpm(car, v[0])), f(wheel_nm_to_motor_nm(car, v[1]))};
    case Group::kSteering:
      return drivers::Steering{f(v[0])};
    case Group::kOptical:
      return drivers::OpticalVelocity{f(v[0]), f(v[1]), 0.0F};
    case Group::kGnss:
      return drivers::GnssVelocity{f(v[0]), f(v[1]), 0.0F, {}, 0};
  }
  return std::monostate{};
}

struct Frame {
  drivers::MessageKind kind;
  std::uint8_t instance;
};
constexpr std::array<Frame, kGroupCount> kGroupFrames{{{drivers::MessageKind::kImu1, 0},
                                                       {drivers::MessageKind::kImu2, 0},
                                                       {drivers::MessageKind::kInverter, 0},
                                                       {drivers::MessageKind::kInverter, 1},
                                                       {drivers::MessageKind::kInverter, 2},
                                                       {drivers::MessageKind::kInverter, 3},
                                                       {drivers::MessageKind::kSteering, 0},
                                                       {drivers::MessageKind::kOpticalVelocity, 0},
                                                       {drivers::MessageKind::kGnssVelocity, 0}}};

// Does `layout` carry the signal in `slot`?
bool carries(const drivers::CanLayout& layout, Slot slot) {
  const Frame fr = kGroupFrames[static_cast<std::size_t>(slot.group)];
  const int row = layout.index_of(fr.kind, fr.instance);
  return row >= 0 && layout.messages[static_cast<std::size_t>(row)].signals[slot.field].present;
}

// The first field of `msg` (of those `fields` marks) that velest's DBC cannot carry, and why.
struct RangeProblem {
  std::size_t field;
  std::string why;
};
std::optional<RangeProblem> dbc_range_problem(const drivers::Message& msg,
                                              const std::array<bool, drivers::kMaxSignals>& fields) {
  drivers::SignalValues bus{};
  drivers::MessageKind kind{};
  std::uint8_t instance = 0;
  drivers::values_of(msg, bus, kind, instance);
  const drivers::CanLayout& layout = drivers::default_layout();
  const int row = layout.index_of(kind, instance);
  if (row < 0) {
    return std::nullopt;
  }
  const drivers::MessageLayout& ml = layout.messages[static_cast<std::size_t>(row)];
  for (std::size_t k = 0; k < drivers::kMaxSignals; ++k) {
    if (!fields[k] || !ml.signals[k].present) {
      continue;
    }
    const drivers::SignalLayout& sl = ml.signals[k];
    const double lo = sl.physical(sl.raw_min) - 0.5 * std::fabs(sl.factor);
    const double hi = sl.physical(sl.raw_max) + 0.5 * std::fabs(sl.factor);
    if (!(bus[k] >= lo && bus[k] <= hi)) {
      std::array<char, 200> b{};
      const std::string signal{drivers::signal_names(kind)[k]};
      std::snprintf(b.data(), b.size(), "%g (bus units) is outside the range of %s.%s in drivers/velest.dbc [%g, %g]",
                    bus[k], std::string{drivers::name_view(ml.name)}.c_str(),
                    signal.empty() ? ("signal " + std::to_string(k)).c_str() : signal.c_str(), sl.physical(sl.raw_min),
                    sl.physical(sl.raw_max));
      return RangeProblem{k, b.data()};
    }
  }
  return std::nullopt;
}

// ------------------------------------------------------------------------------------------ mapping
[[noreturn]] void fail_at(const std::string& origin, std::size_t line, const std::string& what) {
  throw ImportError(origin + ":" + std::to_string(line) + ": " + what);
}

std::size_t line_of(const toml::node& n) { return n.source().begin.line; }

std::string need_string(const toml::node& n, const std::string& origin, const std::string& key) {
  const auto v = n.value<std::string>();
  if (!v) {
    fail_at(origin, line_of(n), key + " must be a string");
  }
  return *v;
}

double need_number(const toml::node& n, const std::string& origin, const std::string& key) {
  const auto v = n.value<double>();
  if (!v || !std::isfinite(*v)) {
    fail_at(origin, line_of(n), key + " must be a finite number");
  }
  return *v;
}

ColumnMap parse_column(const std::string& table, const std::string& key, const toml::node& node,
                       const std::string& origin) {
  const std::string where = "[" + table + "]." + key;
  const auto* t = node.as_table();
  if (t == nullptr) {
    fail_at(origin, line_of(node), where + " must be a table: { column = \"...\", unit = \"...\" }");
  }
  ColumnMap c;
  c.key = key;
  c.line = line_of(node);
  bool have_column = false;
  bool have_unit = false;
  for (const auto& [k, v] : *t) {
    const std::string kk{k.str()};
    if (kk == "column") {
      c.column = need_string(v, origin, where + ".column");
      have_column = !c.column.empty();
    } else if (kk == "unit") {
      const std::string u = need_string(v, origin, where + ".unit");
      const auto unit = find_unit(u);
      if (!unit) {
        fail_at(origin, line_of(v), cat({where, ": unknown unit \"", u, "\" (known: ", unit_names(), ")"}));
      }
      c.unit = *unit;
      have_unit = true;
    } else if (kk == "scale") {
      c.scale = need_number(v, origin, where + ".scale");
      if (c.scale == 0.0) {
        fail_at(origin, line_of(v), where + ".scale must not be 0");
      }
    } else if (kk == "at") {
      const std::string at = need_string(v, origin, where + ".at");
      if (at != "wheel" && at != "motor") {
        fail_at(origin, line_of(v), cat({where, ".at must be \"wheel\" or \"motor\", not \"", at, "\""}));
      }
      c.at_motor = at == "motor";
    } else if (kk == "steering_ratio") {
      c.steering_ratio = need_number(v, origin, where + ".steering_ratio");
      if (!(c.steering_ratio >= 1.0 && c.steering_ratio <= 100.0)) {
        fail_at(origin, line_of(v),
                where + ".steering_ratio: steering-wheel degrees per road-wheel degree, 1 to 100 (a car: 10 to 20)");
      }
    } else {
      fail_at(origin, line_of(v), cat({where, ": unknown key \"", kk, "\" (column, unit, scale, at, steering_ratio)"}));
    }
  }
  if (!have_column) {
    fail_at(origin, c.line, where + ": column = \"<CSV header name>\" is missing");
  }
  if (!have_unit) {
    fail_at(origin, c.line, where + ": unit = \"...\" is missing (known: " + unit_names() + ")");
  }
  return c;
}

void check_dimension(const ColumnMap& c, std::string_view velest_unit, bool speed_ok, const std::string& table,
                     const std::string& origin) {
  const auto want = dimension_of_velest_unit(velest_unit);
  const Dimension got = c.unit.dimension;
  if (want && (got == *want || (speed_ok && got == Dimension::kSpeed))) {
    return;
  }
  fail_at(origin, c.line,
          "[" + table + "]." + c.key + ": unit \"" + std::string{c.unit.name} + "\" of column \"" + c.column +
              "\" is a" + (got == Dimension::kAcceleration || got == Dimension::kAngularRate ? "n " : " ") +
              std::string{name(got)} + ", but " + c.key + " is " +
              (want ? std::string{name(*want)} : std::string{"?"}) + " (" + std::string{velest_unit} + ")" +
              (speed_ok ? " or a speed at the wheel's rolling radius" : ""));
}

}  // namespace

Mapping parse_mapping(std::string_view text, const std::string& origin) {
  if (const auto problem = app::toml_text_problem(text)) {
    throw ImportError(origin + ":" + *problem);
  }
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    fail_at(origin, e.source().begin.line, std::string{e.description()});
  }
  Mapping m;
  m.origin = origin;
  bool have_rate = false;
  for (const auto& [k, v] : root) {
    const std::string table{k.str()};
    if (table != "csv" && table != "signals" && table != "reference_sensors" && table != "reference") {
      fail_at(origin, line_of(v), "unknown table [" + table + "] (csv, signals, reference_sensors, reference)");
    }
    const auto* t = v.as_table();
    if (t == nullptr) {
      fail_at(origin, line_of(v), table + " must be a table");
    }
    for (const auto& [kk, vv] : *t) {
      const std::string key{kk.str()};
      if (table == "csv") {
        const std::string where = "[csv]." + key;
        if (key == "delimiter") {
          const std::string d = need_string(vv, origin, where);
          if (d.size() != 1) {
            fail_at(origin, line_of(vv), where + " must be one character (\",\", \";\", \"\\t\")");
          }
          m.delimiter = d[0];
        } else if (key == "time_column") {
          // One name, or a list: each file uses the first of them its header has.
          if (const auto* arr = vv.as_array()) {
            for (const auto& e : *arr) {
              m.time_columns.push_back(need_string(e, origin, where));
            }
            if (m.time_columns.empty()) {
              fail_at(origin, line_of(vv), where + " is an empty list");
            }
          } else {
            m.time_columns.push_back(need_string(vv, origin, where));
          }
          m.time_column = m.time_columns.front();
        } else if (key == "time_unit") {
          const std::string u = need_string(vv, origin, where);
          const auto unit = find_unit(u);
          if (!unit || unit->dimension != Dimension::kTime) {
            fail_at(origin, line_of(vv), cat({where, ": \"", u, "\" is not a time unit (s, ms, us, ns, min)"}));
          }
          m.time_unit = *unit;
        } else if (key == "rate_hz") {
          m.rate_hz = need_number(vv, origin, where);
          have_rate = true;
          if (!(m.rate_hz > 0.0 && m.rate_hz <= 100000.0)) {
            fail_at(origin, line_of(vv), where + " must be in (0, 100000]");
          }
        } else if (key == "t0_unix_s") {
          m.t0_unix_s = need_number(vv, origin, where);
          if (!(std::fabs(m.t0_unix_s) <= kMaxTimeS)) {
            fail_at(origin, line_of(vv), where + " must be within +-" + num(kMaxTimeS));
          }
        } else if (key == "max_gap_s") {
          m.max_gap_s = need_number(vv, origin, where);
          if (!(m.max_gap_s > 0.0)) {
            fail_at(origin, line_of(vv), where + " must be > 0");
          }
        } else if (key == "empty_cells") {
          const std::string e = need_string(vv, origin, where);
          if (e != "error" && e != "no_sample") {
            fail_at(origin, line_of(vv), cat({where, " must be \"error\" or \"no_sample\", not \"", e, "\""}));
          }
          m.empty_is_no_sample = e == "no_sample";
        } else {
          fail_at(origin, line_of(vv),
                  "unknown key " + where +
                      " (delimiter, time_column, time_unit, rate_hz, t0_unix_s, max_gap_s, empty_cells)");
        }
        continue;
      }
      ColumnMap c = parse_column(table, key, vv, origin);
      if (table == "signals") {
        const auto s = nn::signal_from_name(key);
        if (!s) {
          fail_at(origin, c.line,
                  "[signals]." + key + ": velest has no signal of that name (see nn/include/velest/nn/features.hpp)");
        }
        if (nn::is_velocity_sensor(*s)) {
          fail_at(origin, c.line,
                  "[signals]." + key +
                      ": a velocity sensor is mapped under [reference_sensors] (a network takes it as an input from "
                      "there too)");
        }
        c.target = Target::kSignal;
        c.signal = *s;
        check_dimension(c, nn::unit(*s), is_wheel_speed(*s), table, origin);
        if (c.at_motor && !is_wheel_speed(*s) && !is_torque(*s)) {
          fail_at(origin, c.line, "[signals]." + key + ": at = \"motor\" is only for wheel speeds and torques");
        }
      } else if (table == "reference_sensors") {
        const auto it =
            std::find_if(kRefSensors.begin(), kRefSensors.end(), [&](RefSensor r) { return name(r) == key; });
        if (it == kRefSensors.end()) {
          fail_at(origin, c.line,
                  "[reference_sensors]." + key + ": not one of optical_vx, optical_vy, gnss_vx, gnss_vy");
        }
        c.target = Target::kRefSensor;
        c.sensor = *it;
        check_dimension(c, "m/s", false, table, origin);
      } else {
        const auto o = nn::output_from_name(key);
        if (!o) {
          fail_at(origin, c.line, "[reference]." + key + ": not one of vx, vy, yaw_rate, ax, ay");
        }
        c.target = Target::kReference;
        c.output = *o;
        check_dimension(c, nn::unit(*o), false, table, origin);
      }
      if (c.steering_ratio > 0.0 && !(c.target == Target::kSignal && c.signal == nn::Signal::steering_angle)) {
        fail_at(origin, c.line,
                cat({"[", table, "].", key, ": steering_ratio is only for steering_angle (a steering-wheel angle)"}));
      }
      if (c.at_motor && c.unit.dimension == Dimension::kSpeed) {
        fail_at(origin, c.line,
                cat({"[", table, "].", key, ": a speed (", c.unit.name,
                     ") cannot be at the motor; give the motor speed as an angular rate (rpm)"}));
      }
      // One column may feed several signals (an IMU at the CG as IMU1 and IMU2, a
      // yaw rate as a signal and the reference), each with its own unit and scale.
      m.columns.push_back(std::move(c));
    }
  }
  // toml++ iterates keys in name order; keep the file's order (the exported CSV's column order).
  std::stable_sort(m.columns.begin(), m.columns.end(),
                   [](const ColumnMap& a, const ColumnMap& b) { return a.line < b.line; });
  if (m.time_column.empty() == !have_rate) {
    fail_at(origin, 1, "[csv] needs exactly one of time_column = \"...\" (with time_unit) and rate_hz = ...");
  }
  if (m.columns.empty()) {
    fail_at(origin, 1, "no column is mapped: [signals], [reference_sensors] or [reference] are empty");
  }
  return m;
}

Mapping read_mapping(const std::string& path) {
  std::ifstream in{path, std::ios::binary};
  if (!in) {
    throw ImportError(path + ": cannot open the mapping file");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_mapping(ss.str(), path);
}

// ------------------------------------------------------------------------------------------ conversions
double wheel_rad_s_to_motor_rpm(const app::CarConfig& car, double omega_rad_s) noexcept {
  return omega_rad_s * car.gear_ratio / find_unit("rpm")->to_si;
}

double wheel_nm_to_motor_nm(const app::CarConfig& car, double torque_nm) noexcept { return torque_nm / car.gear_ratio; }

double to_velest(const ColumnMap& c, const app::CarConfig& car, double cell) noexcept {
  double v = cell * c.unit.to_si * c.scale;
  if (c.target == Target::kSignal && is_wheel_speed(c.signal) && c.unit.dimension == Dimension::kSpeed) {
    v /= car.geometry.wheel_radius_m[wheel_of(c.signal)];
  }
  if (c.at_motor) {
    v = is_torque(c.signal) ? v * car.gear_ratio : v / car.gear_ratio;
  }
  if (c.steering_ratio > 0.0) {
    v /= c.steering_ratio;  // steering wheel -> front road wheels
  }
  return v;
}

double from_velest(const ColumnMap& c, const app::CarConfig& car, double si) noexcept {
  double v = si;
  if (c.steering_ratio > 0.0) {
    v *= c.steering_ratio;
  }
  if (c.at_motor) {
    v = is_torque(c.signal) ? v / car.gear_ratio : v * car.gear_ratio;
  }
  if (c.target == Target::kSignal && is_wheel_speed(c.signal) && c.unit.dimension == Dimension::kSpeed) {
    v *= car.geometry.wheel_radius_m[wheel_of(c.signal)];
  }
  return v / (c.unit.to_si * c.scale);
}

// ------------------------------------------------------------------------------------------ CSV
namespace {

std::string trim(std::string_view s) {
  std::size_t a = 0;
  std::size_t b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) {
    ++a;
  }
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) {
    --b;
  }
  if (b - a >= 2 && s[a] == '"' && s[b - 1] == '"') {
    ++a;
    --b;
  }
  return std::string{s.substr(a, b - a)};
}

std::vector<std::string> split(const std::string& line, char delim) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t p = line.find(delim, start);
    out.push_back(trim(std::string_view{line}.substr(start, p == std::string::npos ? std::string::npos : p - start)));
    if (p == std::string::npos) {
      return out;
    }
    start = p + 1;
  }
}

enum class Cell : unsigned char { kValue, kEmpty, kBad };

Cell parse_cell(const std::string& s, double& out) {
  if (s.empty()) {
    return Cell::kEmpty;
  }
  std::string lower;
  for (const char ch : s) {
    lower += static_cast<char>(ch >= 'A' && ch <= 'Z' ? ch - 'A' + 'a' : ch);
  }
  if (lower == "nan" || lower == "na" || lower == "null") {
    return Cell::kEmpty;
  }
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno != 0 || !std::isfinite(out)) {
    return Cell::kBad;
  }
  return Cell::kValue;
}

struct GroupState {
  std::array<int, kMaxFields> col{-1, -1, -1};  // CSV column of each field, -1 unmapped
  std::array<const ColumnMap*, kMaxFields> map{};
  std::string file;  // the file that has this group's columns
  std::int64_t last_t_ns{std::numeric_limits<std::int64_t>::min()};
  std::size_t last_line{0};
  bool used{false};
};

struct RefSeries {
  const ColumnMap* map{nullptr};
  std::vector<std::int64_t> t_ns;
  std::vector<double> v;
};

std::string group_columns(const GroupState& g) {
  std::string s;
  for (const ColumnMap* c : g.map) {
    if (c != nullptr) {
      s.append(s.empty() ? "" : ", ").append("\"" + c->column + "\"");
    }
  }
  return s;
}

}  // namespace

ImportedDrive import_csv(const Mapping& m, const app::CarConfig& car, const std::vector<std::string>& files,
                         double rate_hz) {
  if (files.empty()) {
    throw ImportError("velest-import: no CSV file given");
  }
  ImportedDrive d;
  d.files = files;
  d.rate_hz = rate_hz;
  // Read every file's header first: which file has which column.
  struct File {
    std::string path;
    std::vector<std::string> lines;
    std::size_t header_line{0};  // 1-based
    std::vector<std::string> header;
    int time_col{-1};
  };
  std::vector<File> fs;
  for (const std::string& path : files) {
    File f;
    f.path = path;
    std::ifstream in{path, std::ios::binary};
    if (!in) {
      throw ImportError(path + ": cannot open");
    }
    for (std::string line; std::getline(in, line);) {
      f.lines.push_back(line);
    }
    if (!f.lines.empty() && f.lines.front().rfind("\xEF\xBB\xBF", 0) == 0) {
      f.lines.front().erase(0, 3);  // a UTF-8 byte order mark (spreadsheet exports)
    }
    for (std::size_t i = 0; i < f.lines.size(); ++i) {
      const std::string t = trim(f.lines[i]);
      if (!t.empty() && t[0] != '#') {
        f.header_line = i + 1;
        f.header = split(f.lines[i], m.delimiter);
        break;
      }
    }
    if (f.header_line == 0) {
      throw ImportError(path + ": no header row");
    }
    for (std::size_t a = 0; a < f.header.size(); ++a) {
      for (std::size_t b = a + 1; b < f.header.size(); ++b) {
        if (!f.header[a].empty() && f.header[a] == f.header[b]) {
          throw ImportError(path + ":" + std::to_string(f.header_line) + ": column \"" + f.header[a] +
                            "\" appears twice in the header");
        }
      }
    }
    if (!m.time_column.empty()) {
      std::string names;
      for (const std::string& tc : m.time_columns) {
        const auto it = std::find(f.header.begin(), f.header.end(), tc);
        if (it != f.header.end()) {
          f.time_col = static_cast<int>(it - f.header.begin());
          break;
        }
        names.append(names.empty() ? "\"" : " or \"").append(tc).append("\"");
      }
      if (f.time_col < 0) {
        throw ImportError(cat({path, ":", std::to_string(f.header_line), ": no time column ", names, " (", m.origin,
                               " [csv].time_column)"}));
      }
    }
    fs.push_back(std::move(f));
  }
  // Where is each mapped column?
  std::array<GroupState, kGroupCount> groups{};
  std::vector<std::vector<std::size_t>> file_groups(fs.size());
  std::vector<std::vector<std::pair<std::size_t, int>>> file_refs(fs.size());  // (ref index, column)
  std::vector<RefSeries> refs;
  for (const ColumnMap& c : m.columns) {
    int file = -1;
    int col = -1;
    for (std::size_t i = 0; i < fs.size(); ++i) {
      const auto it = std::find(fs[i].header.begin(), fs[i].header.end(), c.column);
      if (it == fs[i].header.end()) {
        continue;
      }
      if (file >= 0) {
        fail_at(m.origin, c.line,
                "column \"" + c.column + "\" (" + c.key + ") is in both " + fs[static_cast<std::size_t>(file)].path +
                    " and " + fs[i].path);
      }
      file = static_cast<int>(i);
      col = static_cast<int>(it - fs[i].header.begin());
    }
    if (file < 0) {
      std::string names;
      for (const File& f : fs) {
        names.append(names.empty() ? "" : ", ").append(f.path);
      }
      fail_at(m.origin, c.line, "column \"" + c.column + "\" (" + c.key + ") is missing from the header of " + names);
    }
    const auto fi = static_cast<std::size_t>(file);
    if (c.target == Target::kReference) {
      file_refs[fi].emplace_back(refs.size(), col);
      refs.push_back(RefSeries{&c, {}, {}});
      continue;
    }
    const Slot s = c.target == Target::kSignal ? slot_of(c.signal) : slot_of(c.sensor);
    GroupState& g = groups[static_cast<std::size_t>(s.group)];
    if (g.used && g.file != fs[fi].path) {
      fail_at(m.origin, c.line,
              "column \"" + c.column + "\" (" + c.key + ") is in " + fs[fi].path + " but the other columns of " +
                  std::string{kGroupNames[static_cast<std::size_t>(s.group)]} + " are in " + g.file +
                  ": one sensor's columns must be in one file");
    }
    if (!g.used) {
      file_groups[fi].push_back(static_cast<std::size_t>(s.group));
    }
    g.used = true;
    g.file = fs[fi].path;
    g.col[s.field] = col;
    g.map[s.field] = &c;
  }
  for (const ColumnMap& c : m.columns) {
    if (c.target == Target::kSignal) {
      d.signals.push_back(c.signal);
    } else if (c.target == Target::kRefSensor) {
      d.ref_sensors.push_back(c.sensor);
    } else {
      d.reference.push_back(c.output);
    }
  }
  std::sort(d.signals.begin(), d.signals.end());
  std::sort(d.ref_sensors.begin(), d.ref_sensors.end());

  // Rows.
  const double gap_ns = m.max_gap_s * 1e9;
  const auto t0_us = static_cast<std::int64_t>(std::llround(m.t0_unix_s * 1e6));
  drivers::Encoder encoder;
  d.t0_ns = std::numeric_limits<std::int64_t>::max();
  d.end_ns = std::numeric_limits<std::int64_t>::min();
  for (std::size_t fi = 0; fi < fs.size(); ++fi) {
    const File& f = fs[fi];
    std::int64_t prev_t = std::numeric_limits<std::int64_t>::min();
    std::size_t prev_line = 0;
    std::size_t row = 0;
    for (std::size_t li = f.header_line; li < f.lines.size(); ++li) {
      const std::size_t line = li + 1;
      const std::string t = trim(f.lines[li]);
      if (t.empty() || t[0] == '#') {
        continue;
      }
      const std::string where = f.path + ":" + std::to_string(line) + ": ";
      const auto cells = split(f.lines[li], m.delimiter);
      if (cells.size() != f.header.size()) {
        throw ImportError(where + std::to_string(cells.size()) + " fields, the header (line " +
                          std::to_string(f.header_line) + ") has " + std::to_string(f.header.size()));
      }
      std::int64_t t_us = 0;
      if (f.time_col >= 0) {
        double tv = 0.0;
        const std::string& cell = cells[static_cast<std::size_t>(f.time_col)];
        const Cell k = parse_cell(cell, tv);
        if (k != Cell::kValue) {
          throw ImportError(where + "time column \"" + f.header[static_cast<std::size_t>(f.time_col)] + "\": " +
                            (k == Cell::kEmpty ? std::string{"empty cell"} : "\"" + cell + "\" is not a number"));
        }
        const double t_s = tv * m.time_unit.to_si;
        if (!(std::fabs(t_s) <= kMaxTimeS)) {
          std::string msg = where;
          msg += "time column \"";
          msg += f.header[static_cast<std::size_t>(f.time_col)];
          msg += "\": ";
          msg += cell;
          msg += " is " + num(t_s) + " s, outside +-" + num(kMaxTimeS) + " s";
          throw ImportError(msg);
        }
        t_us = t0_us + static_cast<std::int64_t>(std::llround(t_s * 1e6));
      } else {
        t_us = t0_us + static_cast<std::int64_t>(std::llround(static_cast<double>(row) / m.rate_hz * 1e6));
      }
      const std::int64_t t_ns = t_us * 1000;
      if (prev_line != 0 && t_ns <= prev_t) {
        throw ImportError(where + "time " + fixed(static_cast<double>(t_ns - t0_us * 1000) * 1e-9, 6) +
                          " s is not after the previous row's " +
                          fixed(static_cast<double>(prev_t - t0_us * 1000) * 1e-9, 6) + " s (line " +
                          std::to_string(prev_line) + "): time must increase");
      }
      if (prev_line != 0 && static_cast<double>(t_ns - prev_t) > gap_ns) {
        throw ImportError(where + "gap of " + fixed(static_cast<double>(t_ns - prev_t) * 1e-9, 3) + " s after line " +
                          std::to_string(prev_line) + " (limit [csv].max_gap_s = " + num(m.max_gap_s) + " s in " +
                          m.origin + ")");
      }
      prev_t = t_ns;
      prev_line = line;
      ++row;
      ++d.csv_rows;
      const auto value_of = [&](int col, const ColumnMap& c, double& v) -> Cell {
        const std::string& cell = cells[static_cast<std::size_t>(col)];
        const Cell k = parse_cell(cell, v);
        if (k == Cell::kBad) {
          throw ImportError(
              cat({where, "column \"", c.column, "\" (", c.key, "): \"", cell, "\" is not a finite number"}));
        }
        if (k == Cell::kEmpty && !m.empty_is_no_sample) {
          throw ImportError(where + "column \"" + c.column + "\" (" + c.key +
                            "): missing value (empty cells are errors; [csv].empty_cells = \"no_sample\" in " +
                            m.origin + " reads them as 'the sensor did not report')");
        }
        return k;
      };
      bool any_sample = false;
      for (const std::size_t gi : file_groups[fi]) {
        GroupState& g = groups[gi];
        std::array<double, kMaxFields> v{};
        std::size_t have = 0;
        std::size_t mapped = 0;
        const ColumnMap* empty = nullptr;
        for (std::size_t k = 0; k < kMaxFields; ++k) {
          if (g.col[k] < 0) {
            continue;
          }
          ++mapped;
          double cell = 0.0;
          if (value_of(g.col[k], *g.map[k], cell) == Cell::kValue) {
            v[k] = to_velest(*g.map[k], car, cell);
            ++have;
          } else {
            empty = g.map[k];
          }
        }
        if (have == 0) {
          continue;  // the sensor did not report in this row (empty_cells = "no_sample")
        }
        if (have != mapped) {
          throw ImportError(where + std::string{kGroupNames[gi]} + ": column \"" + empty->column + "\" (" + empty->key +
                            ") is empty while the sensor's other columns (" + group_columns(g) + ") have values");
        }
        if (g.last_line != 0 && static_cast<double>(t_ns - g.last_t_ns) > gap_ns) {
          throw ImportError(where + std::string{kGroupNames[gi]} + " (" + group_columns(g) + "): no sample for " +
                            fixed(static_cast<double>(t_ns - g.last_t_ns) * 1e-9, 3) + " s since line " +
                            std::to_string(g.last_line) + " (limit [csv].max_gap_s = " + num(m.max_gap_s) + " s in " +
                            m.origin + ")");
        }
        g.last_t_ns = t_ns;
        g.last_line = line;
        // Encode with velest's DBC; a value the DBC cannot carry is an error, not a clamp.
        const drivers::Message msg = make_message(static_cast<Group>(gi), v, car);
        std::array<bool, drivers::kMaxSignals> fields{};
        for (std::size_t k = 0; k < kMaxFields; ++k) {
          fields[k] = g.col[k] >= 0;
        }
        if (const auto bad = dbc_range_problem(msg, fields)) {
          const ColumnMap& c = *g.map[bad->field];
          throw ImportError(cat({where, "column \"", c.column, "\" (", c.key, ") = ", num(v[bad->field]),
                                 " in velest units: ", bad->why}));
        }
        d.frames.push_back(TimedFrame{t_ns, encoder.encode(msg)});
        any_sample = true;
      }
      for (const auto& [ri, col] : file_refs[fi]) {
        double cell = 0.0;
        if (value_of(col, *refs[ri].map, cell) == Cell::kValue) {
          refs[ri].t_ns.push_back(t_ns);
          refs[ri].v.push_back(to_velest(*refs[ri].map, car, cell));
          any_sample = true;
        }
      }
      if (any_sample) {
        d.t0_ns = std::min(d.t0_ns, t_ns);
        d.end_ns = std::max(d.end_ns, t_ns);
      }
    }
  }
  if (d.t0_ns > d.end_ns) {
    throw ImportError(files.front() + ": no data rows");
  }
  std::stable_sort(d.frames.begin(), d.frames.end(),
                   [](const TimedFrame& a, const TimedFrame& b) { return a.t_ns < b.t_ns; });
  for (RefSeries& r : refs) {
    d.reference_t_ns.push_back(std::move(r.t_ns));
    d.reference_v.push_back(std::move(r.v));
  }
  grid_reference(d);
  return d;
}

void grid_reference(ImportedDrive& d) {
  // The reference on the grid t0 + k / rate (zero-order hold, NaN before the first sample).
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / d.rate_hz));
  const auto rows = static_cast<std::size_t>((d.end_ns - d.t0_ns) / period_ns) + 1;
  d.reference_grid.clear();
  for (std::size_t i = 0; i < d.reference.size(); ++i) {
    const auto& ts = d.reference_t_ns[i];
    const auto& vs = d.reference_v[i];
    std::vector<double> col(rows, kNaN);
    std::size_t next = 0;
    for (std::size_t k = 0; k < rows; ++k) {
      const std::int64_t t = d.t0_ns + static_cast<std::int64_t>(k) * period_ns;
      while (next < ts.size() && ts[next] <= t) {
        ++next;
      }
      if (next > 0) {
        col[k] = vs[next - 1];
      }
    }
    d.reference_grid.push_back(std::move(col));
  }
}

// ------------------------------------------------------------------------------------------ candump, the car's DBC
CandumpImport import_candump(const std::string& log, const std::string& config_path, double rate_hz,
                             const ImportedDrive* reference) {
  std::vector<std::string> errors;
  const app::AppConfig config = app::load_app_config(config_path, errors);
  app::CanLayouts layouts;
  if (errors.empty()) {
    errors = app::load_can_layouts(config.can, config.path, layouts);
  }
  if (!errors.empty()) {
    std::string all;
    for (const auto& e : errors) {
      all.append(all.empty() ? "" : "\n").append(e);
    }
    throw ImportError(all);
  }
  CandumpImport out;
  ImportedDrive& d = out.drive;
  d.files = {log};
  d.rate_hz = rate_hz;
  const nn::SignalSet carried = app::signals_of(layouts.input);  // what velest itself would build
  for (const auto& info : nn::kSignals) {
    if (carried.contains(info.signal) && !nn::is_velocity_sensor(info.signal)) {  // those: ref_sensors
      d.signals.push_back(info.signal);
    }
  }
  for (const RefSensor r : kRefSensors) {
    if (carries(layouts.input, slot_of(r))) {
      d.ref_sensors.push_back(r);
    }
  }
  drivers::CandumpReader reader;
  if (!reader.open(log.c_str())) {
    throw ImportError(log + ": cannot open");
  }
  if (const app::LogLayoutCheck c = app::check_log_layout(log, layouts.input); c.mismatch()) {
    throw ImportError(app::log_layout_error(log, c, layouts));  // another layout's log (a velest-can-1.0 one)
  }
  reader.report_to(stderr, log.c_str());
  drivers::Decoder decoder{layouts.input};
  drivers::Encoder encoder;
  d.t0_ns = std::numeric_limits<std::int64_t>::max();
  d.end_ns = std::numeric_limits<std::int64_t>::min();
  drivers::CandumpRecord rec{};
  while (reader.next(rec)) {
    const drivers::DecodeResult r = decoder.decode(rec.frame);
    if (!r.ok()) {
      continue;  // counted by the decoder, dropped as velest drops it
    }
    const drivers::Message& msg = r.message;
    const bool input =
        std::holds_alternative<drivers::Imu1>(msg) || std::holds_alternative<drivers::Imu2>(msg) ||
        std::holds_alternative<drivers::Inverter>(msg) || std::holds_alternative<drivers::Steering>(msg) ||
        std::holds_alternative<drivers::OpticalVelocity>(msg) || std::holds_alternative<drivers::GnssVelocity>(msg);
    if (!input) {
      ++out.not_inputs;
      continue;
    }
    std::array<bool, drivers::kMaxSignals> fields{};
    const drivers::MessageLayout& ml =
        layouts.input.messages[static_cast<std::size_t>(static_cast<unsigned char>(r.message_index))];
    for (std::size_t k = 0; k < drivers::kMaxSignals; ++k) {
      fields[k] = ml.signals[k].present;
    }
    if (const auto bad = dbc_range_problem(msg, fields)) {
      throw ImportError(cat({log, ":", std::to_string(reader.line_number()), ": ",
                             std::string{drivers::name_view(ml.name)}, ": ", bad->why}));
    }
    d.frames.push_back(TimedFrame{rec.timestamp_ns, encoder.encode(msg)});
    d.t0_ns = std::min(d.t0_ns, rec.timestamp_ns / 1000 * 1000);
    d.end_ns = std::max(d.end_ns, rec.timestamp_ns);
  }
  out.decode_errors = decoder.total_errors();
  if (d.frames.empty()) {
    throw ImportError(log + ": no sensor frame decodes with " + layouts.source);
  }
  std::stable_sort(d.frames.begin(), d.frames.end(),
                   [](const TimedFrame& a, const TimedFrame& b) { return a.t_ns < b.t_ns; });
  if (reference != nullptr) {
    d.reference = reference->reference;
    d.reference_t_ns = reference->reference_t_ns;
    d.reference_v = reference->reference_v;
    d.files.insert(d.files.end(), reference->files.begin(), reference->files.end());
  }
  grid_reference(d);
  return out;
}

// ------------------------------------------------------------------------------------------ writing
void create_parent_directory(const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) {
    return;
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw ImportError(dir.string() + ": cannot create the output folder (" + ec.message() + ")");
  }
}

void write_drive(const ImportedDrive& d, const std::string& out_base, const std::string& split,
                 const std::string& mapping_path, const app::CarConfig& car) {
  create_parent_directory(out_base);
  const std::string drive_name =
      out_base.substr(out_base.find_last_of('/') == std::string::npos ? 0 : out_base.find_last_of('/') + 1);
  drivers::CandumpWriter log;
  const std::string log_path = out_base + ".log";
  if (!log.open(log_path.c_str())) {
    throw ImportError(log_path + ": cannot create");
  }
  for (const TimedFrame& f : d.frames) {
    log.write(f.t_ns, "can0", f.frame);
  }
  if (!log.close()) {
    throw ImportError(log_path + ": write error");
  }
  const double t0_s = static_cast<double>(d.t0_ns) * 1e-9;
  const std::string truth_path = out_base + ".truth.csv";
  std::FILE* t = std::fopen(truth_path.c_str(), "w");
  if (t == nullptr) {
    throw ImportError(truth_path + ": cannot create");
  }
  static constexpr std::array<const char*, nn::kOutputCount> kSuffixed{"vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ax_m_s2",
                                                                       "ay_m_s2"};
  std::string sources;
  for (const std::string& f : d.files) {
    sources.append(sources.empty() ? "" : " ").append(f);
  }
  std::fprintf(t,
               "# velest-import reference v1: the reference columns of an imported drive (not ground truth)\n"
               "# drive: %s\n# source: %s\n# mapping: %s\n# car: %s\n# t0_unix_s: %.6f\n# rate_hz: %g\n",
               drive_name.c_str(), sources.c_str(), mapping_path.c_str(), car.name.c_str(), t0_s, d.rate_hz);
  std::fprintf(t, "t_s");
  for (const Output o : d.reference) {
    std::fprintf(t, ",%s", kSuffixed[nn::index(o)]);
  }
  std::fprintf(t, "\n");
  const std::size_t rows = d.reference_grid.empty()
                               ? static_cast<std::size_t>((d.end_ns - d.t0_ns) / std::llround(1e9 / d.rate_hz)) + 1
                               : d.reference_grid.front().size();
  for (std::size_t k = 0; k < rows; ++k) {
    std::fprintf(t, "%.6f", static_cast<double>(k) / d.rate_hz);
    for (const auto& col : d.reference_grid) {
      if (std::isfinite(col[k])) {
        std::fprintf(t, ",%.9g", col[k]);
      } else {
        std::fprintf(t, ",");
      }
    }
    std::fprintf(t, "\n");
  }
  if (std::fclose(t) != 0) {
    throw ImportError(truth_path + ": write error");
  }
  const std::string meta_path = out_base + ".meta.toml";
  std::FILE* mf = std::fopen(meta_path.c_str(), "w");
  if (mf == nullptr) {
    throw ImportError(meta_path + ": cannot create");
  }
  const auto list = [](const auto& items) {
    std::string s;
    for (const auto& i : items) {
      s.append(s.empty() ? "\"" : ", \"").append(name(i)).append("\"");
    }
    return "[" + s + "]";
  };
  std::fprintf(mf,
               "# velest-import: an imported drive (tools/import/README.md)\n"
               "name = \"%s\"\nsplit = \"%s\"\nsource = \"%s\"\nmapping = \"%s\"\ncar = \"%s\"\n"
               "t0_unix_s = %.6f\nduration_s = %.6f\nrate_hz = %g\ncsv_rows = %zu\nframes = %zu\n"
               "signals = %s\nreference_sensors = %s\nreference = %s\n",
               drive_name.c_str(), split.c_str(), sources.c_str(), mapping_path.c_str(), car.name.c_str(), t0_s,
               static_cast<double>(d.end_ns - d.t0_ns) * 1e-9, d.rate_hz, d.csv_rows, d.frames.size(),
               list(d.signals).c_str(), list(d.ref_sensors).c_str(), list(d.reference).c_str());
  if (std::fclose(mf) != 0) {
    throw ImportError(meta_path + ": write error");
  }
}

}  // namespace velest::import
