// export_csv: a velest drive -> the CSV a mapping describes (the stand-in for
// a team's logger in the worked example and the round-trip test).
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "grid_csv.hpp"
#include "importer.hpp"
#include "velest/app/frontend.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/estimation/zoh.hpp"

namespace velest::import {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::array<const char*, nn::kOutputCount> kSuffixed{"vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ax_m_s2",
                                                              "ay_m_s2"};

// Which sensor a decoded message is: the same grouping as the importer's.
enum class Source : unsigned char { kImu1, kImu2, kWheel, kSteering, kOptical, kGnss, kOther };

struct Origin {
  Source source{Source::kOther};
  std::size_t wheel{0};
};

Origin origin_of(const drivers::Message& msg) {
  if (std::holds_alternative<drivers::Imu1>(msg)) {
    return {Source::kImu1, 0};
  }
  if (std::holds_alternative<drivers::Imu2>(msg)) {
    return {Source::kImu2, 0};
  }
  if (const auto* inv = std::get_if<drivers::Inverter>(&msg)) {
    return {Source::kWheel, inv->instance};
  }
  if (std::holds_alternative<drivers::Steering>(msg)) {
    return {Source::kSteering, 0};
  }
  if (std::holds_alternative<drivers::OpticalVelocity>(msg)) {
    return {Source::kOptical, 0};
  }
  if (std::holds_alternative<drivers::GnssVelocity>(msg)) {
    return {Source::kGnss, 0};
  }
  return {};
}

Origin origin_of(const ColumnMap& c) {
  using nn::Signal;
  if (c.target == Target::kRefSensor) {
    return {c.sensor == RefSensor::kOpticalVx || c.sensor == RefSensor::kOpticalVy ? Source::kOptical : Source::kGnss,
            0};
  }
  switch (c.signal) {
    case Signal::imu1_ax:
    case Signal::imu1_ay:
    case Signal::imu1_yaw_rate:
      return {Source::kImu1, 0};
    case Signal::imu2_ax:
    case Signal::imu2_ay:
    case Signal::imu2_yaw_rate:
      return {Source::kImu2, 0};
    case Signal::torque_fl:
    case Signal::wheel_speed_fl:
      return {Source::kWheel, 0};
    case Signal::torque_fr:
    case Signal::wheel_speed_fr:
      return {Source::kWheel, 1};
    case Signal::torque_rl:
    case Signal::wheel_speed_rl:
      return {Source::kWheel, 2};
    case Signal::torque_rr:
    case Signal::wheel_speed_rr:
      return {Source::kWheel, 3};
    case Signal::steering_angle:
      return {Source::kSteering, 0};
    case Signal::optical_vx:  // the mapping has them as [reference_sensors] only
    case Signal::optical_vy:
      return {Source::kOptical, 0};
    case Signal::gnss_vx:
    case Signal::gnss_vy:
      return {Source::kGnss, 0};
  }
  return {};
}

// The velest value of a mapped sensor column in a held frame (NaN: never reported).
double held_value(const ColumnMap& c, const estimation::ZohFrame& f, const nn::SignalFrame& signals) {
  if (c.target == Target::kSignal) {
    return static_cast<double>(signals[nn::index(c.signal)]);
  }
  const bool optical = c.sensor == RefSensor::kOpticalVx || c.sensor == RefSensor::kOpticalVy;
  const auto& h = f.velocity[optical ? 0 : 1];
  if (!h.valid()) {
    return kNaN;
  }
  return (c.sensor == RefSensor::kOpticalVx || c.sensor == RefSensor::kGnssVx) ? h.value.vx_m_s : h.value.vy_m_s;
}

// Zero-order hold of one truth column at relative time t_s.
struct TruthHold {
  const tools::GridCsv* csv{nullptr};
  std::size_t t_col{0};
  std::size_t next{0};
  std::optional<std::size_t> row_at(double t_s) {
    const auto& t = csv->columns[t_col];
    while (next < t.size() && t[next] <= t_s + 1e-9) {
      ++next;
    }
    if (next == 0) {
      return std::nullopt;
    }
    return next - 1;
  }
};

int time_digits(const Unit& u) {
  const double d = std::log10(1e6 * u.to_si);
  return d < 0.0 ? 0 : static_cast<int>(std::lround(d));
}

}  // namespace

void export_csv(const Mapping& m, const app::CarConfig& car, const ExportOptions& o) {
  if (o.rate_hz <= 0.0 && m.time_column.empty()) {
    throw ImportError(m.origin + ": one row per frame needs [csv].time_column");
  }
  if (o.rate_hz <= 0.0 && !m.empty_is_no_sample) {
    throw ImportError(m.origin + ": one row per frame leaves cells empty: set [csv].empty_cells = \"no_sample\"");
  }
  std::optional<tools::GridCsv> truth;
  std::vector<std::optional<std::size_t>> truth_col(m.columns.size());
  TruthHold hold;
  std::optional<double> truth_t0;
  if (!o.truth.empty()) {
    truth = tools::read_grid_csv(o.truth);
    const auto t = truth->column("t_s");
    if (!t) {
      throw ImportError(o.truth + ": no t_s column");
    }
    hold = TruthHold{&*truth, *t, 0};
    truth_t0 = truth->comment_number("t0_unix_s");
    for (std::size_t i = 0; i < m.columns.size(); ++i) {
      if (m.columns[i].target == Target::kReference) {
        truth_col[i] = truth->column(kSuffixed[nn::index(m.columns[i].output)]);
      }
    }
  }
  drivers::CandumpReader log;
  if (!log.open(o.log.c_str())) {
    throw ImportError(o.log + ": cannot open");
  }
  create_parent_directory(o.out);
  std::FILE* out = std::fopen(o.out.c_str(), "w");
  if (out == nullptr) {
    throw ImportError(o.out + ": cannot create");
  }
  const char delim = m.delimiter;
  bool first = true;
  const auto sep = [&] {
    if (!first) {
      std::fputc(delim, out);
    }
    first = false;
  };
  if (!m.time_column.empty()) {
    sep();
    std::fprintf(out, "%s", m.time_column.c_str());
  }
  // A column that feeds several signals is written once, from the first of them.
  std::vector<bool> written(m.columns.size(), true);
  for (std::size_t i = 0; i < m.columns.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      written[i] = written[i] && m.columns[j].column != m.columns[i].column;
    }
  }
  for (std::size_t i = 0; i < m.columns.size(); ++i) {
    if (written[i]) {
      sep();
      std::fprintf(out, "%s", m.columns[i].column.c_str());
    }
  }
  std::fputc('\n', out);

  drivers::Decoder decoder;
  app::SensorFrontend frontend{car};
  estimation::ZeroOrderHold zoh;
  nn::SignalFrame signals{};
  const auto t0_ns = static_cast<std::int64_t>(std::llround(m.t0_unix_s * 1e6)) * 1000;
  const int digits = time_digits(m.time_unit);
  std::size_t rows = 0;
  // Fixed rate: rows start once every mapped sensor has reported (a logger's first complete row).
  bool started = false;
  const auto write_row = [&](std::int64_t t_ns, const estimation::ZohFrame& f, const Origin* only) {
    if (only == nullptr && !started) {
      app::fill_signals(f, signals);
      for (const ColumnMap& c : m.columns) {
        if (c.target != Target::kReference && !std::isfinite(held_value(c, f, signals))) {
          return;
        }
      }
      started = true;
    }
    first = true;
    if (!m.time_column.empty()) {
      sep();
      std::fprintf(out, "%.*f", digits, static_cast<double>(t_ns - t0_ns) * 1e-9 / m.time_unit.to_si);
    }
    app::fill_signals(f, signals);
    std::optional<std::size_t> truth_row;
    if (truth) {
      // From integer nanoseconds: a unix time in double seconds is only good to ~0.2 us.
      const auto truth_t0_ns = static_cast<std::int64_t>(std::llround(truth_t0.value_or(0.0) * 1e6)) * 1000;
      const double rel = static_cast<double>(t_ns - truth_t0_ns) * 1e-9;
      truth_row = hold.row_at(rel);
    }
    for (std::size_t i = 0; i < m.columns.size(); ++i) {
      const ColumnMap& c = m.columns[i];
      if (!written[i]) {
        continue;
      }
      sep();
      double si = kNaN;
      if (c.target == Target::kReference) {
        if (truth_row && truth_col[i]) {
          si = truth->columns[*truth_col[i]][*truth_row];
        }
      } else {
        const Origin oc = origin_of(c);
        if (only == nullptr || (oc.source == only->source && oc.wheel == only->wheel)) {
          si = held_value(c, f, signals);
        }
      }
      if (std::isfinite(si)) {
        std::fprintf(out, "%.12g", from_velest(c, car, si));
      }
    }
    std::fputc('\n', out);
    ++rows;
  };

  drivers::CandumpRecord rec{};
  bool have = log.next(rec);
  if (o.rate_hz <= 0.0) {
    // One row per sensor frame, at its receive time.
    for (; have; have = log.next(rec)) {
      const auto r = decoder.decode(rec.frame);
      if (!r.ok() || frontend.push(r.message, rec.timestamp_ns, zoh) == app::InputKind::kNotAnInput) {
        continue;
      }
      const Origin org = origin_of(r.message);
      bool mapped = false;
      for (const ColumnMap& c : m.columns) {
        const Origin oc = origin_of(c);
        mapped = mapped || (c.target != Target::kReference && oc.source == org.source && oc.wheel == org.wheel);
      }
      if (mapped) {
        write_row(rec.timestamp_ns, zoh.tick(rec.timestamp_ns), &org);
      }
    }
  } else {
    // A logger sampling the latest value of every channel at a fixed rate.
    const auto period = static_cast<std::int64_t>(std::llround(1e9 / o.rate_hz));
    std::int64_t t = have ? rec.timestamp_ns : 0;
    if (truth_t0) {
      t = static_cast<std::int64_t>(std::llround(*truth_t0 * 1e6)) * 1000;
    }
    while (have) {
      for (; have && rec.timestamp_ns <= t; have = log.next(rec)) {
        const auto r = decoder.decode(rec.frame);
        if (r.ok()) {
          (void)frontend.push(r.message, rec.timestamp_ns, zoh);
        }
      }
      write_row(t, zoh.tick(t), nullptr);
      t += period;
    }
  }
  if (std::fclose(out) != 0) {
    throw ImportError(o.out + ": write error");
  }
  std::fprintf(stderr, "velest-import export: %s: %zu rows from %s (%zu frames, %llu decode errors)\n", o.out.c_str(),
               rows, o.log.c_str(), log.records(), static_cast<unsigned long long>(decoder.total_errors()));
}

}  // namespace velest::import
