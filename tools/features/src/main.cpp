// velest-features: a drive's candump log -> the network's feature file.
//
// The log goes through exactly the app's input path: the drivers' candump
// reader and decoder, the app's SensorFrontend (bus units -> wheel-side SI)
// and the estimation ZeroOrderHold, ticked on the loop's grid, and the app's
// network_inputs() beside the MKF (a frozen IMU's inputs from the other IMU,
// as [estimator] gru_substitute_frozen_imu says; one silent inverter's wheel
// speed and torque from its axle partner, as gru_substitute_missing_wheel
// says). Training therefore sees
// what `velest` will feed the network on the car.
//
//   velest-features --log drive.log --out drive.vfeat [--truth drive.truth.csv]
//                   [--target drive.target.csv] [--config car.toml] [--rate-hz 200]
//
// --rate-hz: the network's rate, 200 Hz (the loop's) or a divisor of it (a row
// every 200 / rate loop cycles, the cycles the app steps such a network on).
// --config (alias --car) is velest's configuration file: the [vehicle] table
// and the CAN database ([can].dbc, [can].mapping) are read exactly as velest reads them.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "grid_csv.hpp"
#include "velest/app/app_config.hpp"
#include "velest/app/can_layouts.hpp"
#include "velest/app/estimator.hpp"
#include "velest/app/frontend.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/nn/feature_file.hpp"

namespace {

using velest::estimation::TimeNs;
namespace nn = velest::nn;

struct Options {
  std::string log, out, truth, target, car;
  double rate_hz = 200.0;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "velest-features: %s\n"
               "usage: velest-features --log <drive.log> --out <drive.vfeat> [--truth <drive.truth.csv>]\n"
               "                       [--target <targets.csv>] [--config <car.toml>] [--rate-hz <Hz>]\n",
               why);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  o.car = velest::app::default_car_file();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage((a + " needs a value").c_str());
      }
      return argv[++i];
    };
    if (a == "--log") {
      o.log = value();
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--truth") {
      o.truth = value();
    } else if (a == "--target") {
      o.target = value();
    } else if (a == "--config" || a == "--car") {
      o.car = value();
    } else if (a == "--rate-hz") {
      o.rate_hz = std::atof(value().c_str());
    } else {
      usage(("unknown argument " + a).c_str());
    }
  }
  if (o.log.empty() || o.out.empty()) {
    usage("--log and --out are required");
  }
  if (!(o.rate_hz >= 1.0 && o.rate_hz <= 10000.0)) {
    usage("--rate-hz must be in [1, 10000]");
  }
  return o;
}

// Column of `csv` holding output `o`: its SI-suffixed name (the simulator's
// truth) or its bare name.
std::optional<std::size_t> output_column(const velest::tools::GridCsv& csv, nn::Output o) {
  static constexpr std::array<const char*, nn::kOutputCount> kSuffixed{"vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ax_m_s2",
                                                                       "ay_m_s2"};
  if (auto c = csv.column(kSuffixed[nn::index(o)])) {
    return c;
  }
  return csv.column(std::string{nn::name(o)});
}

// Values of `csv` on the grid t0 + k/rate (zero-order hold of its own t_s column).
struct GridColumns {
  std::vector<nn::Output> outputs;
  std::vector<std::size_t> cols;
  const velest::tools::GridCsv* csv = nullptr;
  std::size_t t_col = 0;
  std::size_t next = 0;

  void row_at(double t_s, std::vector<float>& out) {
    const auto& t = csv->columns[t_col];
    while (next + 1 < t.size() && t[next + 1] <= t_s + 1e-9) {
      ++next;
    }
    const bool have = !t.empty() && t[next] <= t_s + 1e-9;
    for (const std::size_t c : cols) {
      out.push_back(have ? static_cast<float>(csv->columns[c][next]) : std::numeric_limits<float>::quiet_NaN());
    }
  }
};

GridColumns select(const velest::tools::GridCsv& csv) {
  GridColumns g;
  g.csv = &csv;
  const auto t = csv.column("t_s");
  if (!t) {
    throw std::runtime_error(csv.path + ": no t_s column");
  }
  g.t_col = *t;
  for (const auto& info : nn::kOutputs) {
    if (const auto c = output_column(csv, info.output)) {
      g.outputs.push_back(info.output);
      g.cols.push_back(*c);
    }
  }
  if (g.outputs.empty()) {
    throw std::runtime_error(csv.path + ": none of the outputs (vx, vy, yaw_rate, ax, ay) is a column");
  }
  return g;
}

int run(const Options& o) {
  // The car and its CAN database ([can].dbc, [can].mapping) exactly as `velest` reads them.
  std::vector<std::string> errors;
  const velest::app::AppConfig config = velest::app::load_app_config(o.car, errors);
  velest::app::CanLayouts layouts;
  if (errors.empty()) {
    errors = velest::app::load_can_layouts(config.can, config.path, layouts);
  }
  for (const auto& e : errors) {
    std::fprintf(stderr, "velest-features: %s\n", e.c_str());
  }
  if (!errors.empty()) {
    return 1;
  }
  const velest::app::CarConfig& car = config.car;

  std::optional<velest::tools::GridCsv> truth, target;
  std::optional<GridColumns> truth_cols, target_cols;
  if (!o.truth.empty()) {
    truth = velest::tools::read_grid_csv(o.truth);
    truth_cols = select(*truth);
  }
  if (!o.target.empty()) {
    target = velest::tools::read_grid_csv(o.target);
    target_cols = select(*target);
  }

  velest::drivers::CandumpReader log;
  if (!log.open(o.log.c_str())) {
    std::fprintf(stderr, "velest-features: %s: cannot open\n", o.log.c_str());
    return 1;
  }
  if (const auto c = velest::app::check_log_layout(o.log, layouts.input); c.mismatch()) {
    std::fprintf(stderr, "velest-features: %s\n", velest::app::log_layout_error(o.log, c, layouts).c_str());
    return 1;  // another layout's log (a velest-can-1.0 one) would give wrong features
  }
  log.report_to(stderr, o.log.c_str());
  velest::app::FrameInput input{layouts.input, car};
  velest::estimation::ZeroOrderHold zoh;
  // The app's MKF beside the ZOH, at the loop's rate: its freeze detection
  // decides, as in the app, when a frozen IMU's inputs come from the other one.
  velest::estimation::MixedKalmanFilter mkf{config.mkf, car.geometry};
  constexpr double kLoopRateHz = 1e9 / static_cast<double>(velest::estimation::kGridPeriodNs);
  const std::uint32_t every =
      velest::app::gru_decimation(static_cast<float>(o.rate_hz), static_cast<float>(kLoopRateHz));
  if (every == 0) {
    std::fprintf(stderr,
                 "velest-features: --rate-hz %g: the app's %g Hz loop runs only networks whose rate divides it\n",
                 o.rate_hz, kLoopRateHz);
    return 2;
  }

  velest::drivers::CandumpCursor cursor{log};
  if (!cursor.has_next()) {
    std::fprintf(stderr, "velest-features: %s: no CAN frames\n", o.log.c_str());
    return 1;
  }
  // Grid: the truth file's t0 (the simulator's timestamp base), else the first frame.
  const TimeNs period_ns = velest::estimation::kGridPeriodNs;
  TimeNs t0 = cursor.next_timestamp_ns();
  if (truth) {
    if (const auto t0s = truth->comment_number("t0_unix_s")) {
      t0 = static_cast<TimeNs>(std::llround(*t0s * 1e6)) * 1000;
    }
  }
  // Every input signal the frontend builds; the file records all of them.
  std::vector<nn::Signal> inputs(nn::kAllSignals.begin(), nn::kAllSignals.end());
  nn::FeatureTable table;
  table.sample_rate_hz = o.rate_hz;
  table.t0_s = static_cast<double>(t0) * 1e-9;
  table.columns = nn::standard_columns(inputs, target_cols ? target_cols->outputs : std::vector<nn::Output>{},
                                       truth_cols ? truth_cols->outputs : std::vector<nn::Output>{});
  table.meta = "source=" + o.log + "\ncar=" + car.name + "\n";
  if (truth) {
    for (const auto& [k, v] : truth->comments) {
      // reserved: velest-sim's word that the drive is a held-out or benchmark one (tools/train refuses it)
      if (k == "drive" || k == "seed" || k == "reserved" || k == "surface" || k == "ambient_C" || k == "track") {
        table.meta.append(k).append("=").append(v).append("\n");
      }
    }
  }

  std::vector<float> row;
  nn::SignalFrame signals{};
  std::size_t rows_wanted = std::numeric_limits<std::size_t>::max();
  if (truth && truth->rows() > 0) {
    // The grid covers the truth file's time span at this rate (the truth may be at another rate).
    const double t_last = truth->columns[truth_cols->t_col].back();
    rows_wanted = static_cast<std::size_t>(std::floor(t_last * o.rate_hz + 1e-6)) + 1;
  }
  TimeNs last_ns = t0;
  std::size_t substituted = 0;
  std::size_t wheel_substituted = 0;
  for (std::size_t k = 0; k < rows_wanted; ++k) {
    // Loop cycles up to and including this row's (a row every `every` cycles).
    TimeNs t = 0;
    velest::app::InputSubstitution sub;
    const auto row_cycle = static_cast<std::int64_t>(k * every);
    for (std::int64_t cycle = std::max<std::int64_t>(0, row_cycle - every + 1); cycle <= row_cycle; ++cycle) {
      t = t0 + cycle * period_ns;
      cursor.feed_until(t, [&](const velest::drivers::CandumpRecord& r) noexcept {
        (void)input.push(r.frame, r.timestamp_ns, zoh);
        last_ns = r.timestamp_ns;
      });
      const velest::estimation::ZohFrame& f = zoh.tick(t);
      mkf.step(f);
      if (cycle == row_cycle) {
        sub = velest::app::network_inputs(f, mkf, config.estimator, signals);
      }
    }
    if (!truth && !cursor.has_next() && last_ns < t) {
      break;  // without a truth file: the grid ends at the last frame
    }
    substituted += sub.imu ? 1U : 0U;
    wheel_substituted += sub.wheel >= 0 ? 1U : 0U;
    row.clear();
    for (const nn::Signal s : inputs) {
      row.push_back(signals[nn::index(s)]);
    }
    const double t_rel = static_cast<double>(t - t0) * 1e-9;
    if (target_cols) {
      target_cols->row_at(t_rel, row);
    }
    if (truth_cols) {
      truth_cols->row_at(t_rel, row);
    }
    table.append_row(row);
  }
  if (const auto err = nn::write_feature_file(o.out, table)) {
    std::fprintf(stderr, "velest-features: %s\n", err->message.c_str());
    return 1;
  }
  std::fprintf(stderr,
               "velest-features: %s: %zu rows x %zu columns at %.0f Hz; %zu frames decoded, %llu decode errors,"
               " %zu malformed lines; %zu rows with a frozen IMU's inputs from the other IMU, %zu with a silent"
               " wheel's from its axle partner\n",
               o.out.c_str(), table.rows(), table.columns.size(), o.rate_hz, log.records(),
               static_cast<unsigned long long>(input.decoder().total_errors()), log.malformed(), substituted,
               wheel_substituted);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "velest-features: %s\n", e.what());
    return 1;
  }
}
