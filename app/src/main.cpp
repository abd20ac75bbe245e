// velest: the ECU application.
//
//   velest run    --can can0 [--config car.toml] [options]   on the car (SocketCAN)
//   velest replay drive.log [--config car.toml] [--out estimates.csv] [--frames out.log] [--realtime]
//   velest --version
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "replay.hpp"
#include "run.hpp"
#include "velest/app/version.hpp"

namespace {

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage:\n"
               "  velest run --can <iface> [--config <car.toml>] [common options]\n"
               "      the 200 Hz estimator on a SocketCAN interface: reads the sensor frames, sends\n"
               "      the estimate (200 Hz) and diagnostics (10 Hz) frames on the same interface\n"
               "  velest replay <drive.log | -> [--out <estimates.csv>] [--frames <out.log>] [--realtime]\n"
               "      [--iface <name>] [--t0 <unix seconds of the first grid instant>] [--cycles-at <instants.txt>]\n"
               "      [common options]\n"
               "      the same pipeline fed from a candump -L log (\"-\": stdin); deterministic unless --realtime\n"
               "  velest --version\n"
               "common options:\n"
               "  --config <car.toml>   configuration (default: the reference car, app/config/fs-car.toml)\n"
               "  --weights <file.vnn>  network weights (overrides [gru].weights; \"\" for none)\n"
               "  --output %s   which estimate is sent (default fused; overrides [estimator].output)\n"
               "  --precision float|fixed  the network's arithmetic (overrides [gru].precision)\n"
               "  --rt-priority <1..99> SCHED_FIFO/RR priority of the loop (overrides [realtime].priority)\n"
               "  --histfile <path>     run, replay --realtime: the loop's wake-up latency on exit, 1 us bins,\n"
               "                        in cyclictest's --histfile format (tools/bench/loop-latency-vs-cyclictest.sh)\n"
               "  --quiet               no start-up and summary lines\n",
               velest::app::policy_names("|").c_str());
}

// Parses the options common to both commands; returns false on an unknown one.
bool common_option(const std::string& a, int& i, int argc, char** argv, velest::app::StartupOptions& s, bool& quiet,
                   bool& bad) {
  const auto value = [&]() -> std::optional<std::string> {
    if (i + 1 >= argc) {
      std::fprintf(stderr, "velest: %s needs a value\n", a.c_str());
      bad = true;
      return std::nullopt;
    }
    return std::string{argv[++i]};
  };
  if (a == "--config") {
    if (auto v = value()) {
      s.config_path = *v;
    }
  } else if (a == "--weights") {
    if (auto v = value()) {
      s.weights = *v;
    }
  } else if (a == "--output") {
    if (auto v = value()) {
      s.policy = velest::app::parse_policy(*v);
      if (!s.policy) {
        std::fprintf(stderr, "velest: --output %s: expected one of %s\n", v->c_str(),
                     velest::app::policy_names(", ").c_str());
        bad = true;
      }
    }
  } else if (a == "--precision") {
    if (auto v = value()) {
      if (*v == "float" || *v == "fixed") {
        s.precision = *v == "float" ? velest::app::GruPrecision::kFloat : velest::app::GruPrecision::kFixed;
      } else {
        std::fprintf(stderr, "velest: --precision %s: expected float or fixed\n", v->c_str());
        bad = true;
      }
    }
  } else if (a == "--rt-priority") {
    if (auto v = value()) {
      char* end = nullptr;
      const long prio = std::strtol(v->c_str(), &end, 10);
      if (end == nullptr || *end != '\0' || prio < 1 || prio > 99) {
        std::fprintf(stderr, "velest: --rt-priority %s: expected 1..99\n", v->c_str());
        bad = true;
      } else {
        s.rt_priority = static_cast<int>(prio);
      }
    }
  } else if (a == "--quiet") {
    quiet = true;
  } else {
    return false;
  }
  return true;
}

int replay(int argc, char** argv) {
  velest::app::ReplayOptions o;
  bool bad = false;
  for (int i = 2; i < argc && !bad; ++i) {
    const std::string a = argv[i];
    if (common_option(a, i, argc, argv, o.startup, o.quiet, bad)) {
      continue;
    }
    if ((a == "--out" || a == "--frames" || a == "--iface" || a == "--histfile" || a == "--cycles-at") &&
        i + 1 < argc) {
      (a == "--out"        ? o.out
       : a == "--frames"   ? o.frames
       : a == "--iface"    ? o.iface
       : a == "--histfile" ? o.histfile
                           : o.cycles_at) = argv[++i];
    } else if (a == "--t0" && i + 1 < argc) {
      char* end = nullptr;
      const double t0 = std::strtod(argv[++i], &end);
      if (end == nullptr || *end != '\0' || !(t0 >= 0.0)) {
        std::fprintf(stderr, "velest replay: --t0 %s: expected seconds since the epoch\n", argv[i]);
        bad = true;
      }
      o.t0_ns = static_cast<std::int64_t>(std::llround(t0 * 1e6)) * 1000;
    } else if (a == "--realtime") {
      o.realtime = true;
    } else if (!a.empty() && (a[0] != '-' || a == "-") && o.log.empty()) {  // "-": stdin
      o.log = a;
    } else {
      std::fprintf(stderr, "velest replay: unexpected argument '%s'\n", a.c_str());
      bad = true;
    }
  }
  if (!bad && !o.cycles_at.empty() && o.realtime) {
    std::fprintf(stderr, "velest replay: --cycles-at is for replays on simulated time (no --realtime)\n");
    bad = true;
  }
  if (!bad && !o.histfile.empty() && !o.realtime) {
    std::fprintf(stderr, "velest replay: --histfile needs --realtime (wake-up latency of a paced loop)\n");
    bad = true;
  }
  if (!bad && o.log.empty()) {
    std::fprintf(stderr, "velest replay: which log? (velest replay <drive.log>)\n");
    bad = true;
  }
  if (bad) {
    usage(stderr);
    return 2;
  }
  return velest::app::replay_command(o);
}

int run(int argc, char** argv) {
  velest::app::RunOptions o;
  bool bad = false;
  for (int i = 2; i < argc && !bad; ++i) {
    const std::string a = argv[i];
    if (common_option(a, i, argc, argv, o.startup, o.quiet, bad)) {
      continue;
    }
    if (a == "--can" && i + 1 < argc) {
      o.can = argv[++i];
    } else if (a == "--histfile" && i + 1 < argc) {
      o.histfile = argv[++i];
    } else if (a == "--cycles" && i + 1 < argc) {
      o.max_cycles = std::strtoull(argv[++i], nullptr, 10);
    } else {
      std::fprintf(stderr, "velest run: unexpected argument '%s'\n", a.c_str());
      bad = true;
    }
  }
  if (bad) {
    usage(stderr);
    return 2;
  }
  return velest::app::run_command(o);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "--version") {
    std::printf("velest %s\n", velest::app::kVersion);
    return 0;
  }
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    usage(stdout);
    return 0;
  }
  if (cmd == "replay") {
    return replay(argc, argv);
  }
  if (cmd == "run") {
    return run(argc, argv);
  }
  std::fprintf(stderr, "velest: unknown command '%s'\n", cmd.c_str());
  usage(stderr);
  return 2;
}
