// velest-sim: the vehicle simulator's command line.
//   velest-sim drive   --out <prefix> [options]   one drive: <prefix>.truth.csv, .log, .meta.toml
//   velest-sim dataset --out <dir> [--seed N] [--randomise] [--fs-rules-layouts]   the standard dataset (manifest.csv)
//   velest-sim benchmark --out <dir>              the held-out benchmark (benchmark.hpp)
//   velest-sim reserved [heldout|benchmark]       the reserved held-out seeds (reserved_seeds.hpp)
//   velest-sim track   --out <file.csv> [--seed N] [--length M]   a generated autocross layout
//   velest-sim calibrate                          the calibration figures
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "velest/sim/benchmark.hpp"
#include "velest/sim/calibration.hpp"
#include "velest/sim/dataset.hpp"
#include "velest/sim/drive.hpp"
#include "velest/sim/reserved_seeds.hpp"
#include "velest/sim/track.hpp"

namespace {

using namespace velest::sim;

void usage() {
  std::fputs(
      "usage:\n"
      "  velest-sim drive --out <prefix> [--track skidpad|acceleration|autocross|fs-rules|<file.csv>]\n"
      "                   [--layout procedural|fs-rules]   (autocross: the procedural or the FS-rules generator)\n"
      "                   [--track-seed N] [--length M] [--surface flat|gravel|bumpy|wet] [--temp C]\n"
      "                   [--duration S] [--aggression A] [--seed N] [--t0 UNIX_S] [--fault SPEC]...\n"
      "                   [--vary N]   (a randomised car and sensors drawn from N; --temp, --aggression override)\n"
      "                   [--heldout]  (one of velest's own held-out drives, tools/eval/heldout.sh: without it a\n"
      "                                seed of `reserved` is refused; with it the files say reserved = true)\n"
      "      SPEC: kind:stream@start[-end][:probability], kind = freeze|dropout|frame_loss|checksum_burst,\n"
      "            stream = imu1|imu2|inverter_fl|inverter_fr|inverter_rl|inverter_rr|steering|optical|gnss|all\n"
      "            e.g. freeze:imu2@149  dropout:inverter_rl@20-21.5  frame_loss:all@0-end:0.002\n"
      "  velest-sim dataset --out <dir> [--seed N] [--randomise] [--fs-rules-layouts]\n"
      "                   (seeds of `reserved` are refused)\n"
      "  velest-sim benchmark --out <dir>\n"
      "  velest-sim reserved [heldout|benchmark]\n"
      "  velest-sim track --out <file.csv> [--seed N] [--length M] [--layout procedural|fs-rules]\n"
      "  velest-sim calibrate\n",
      stderr);
}

[[noreturn]] void fail(const std::string& msg) {
  std::fprintf(stderr, "velest-sim: %s\n", msg.c_str());
  std::exit(2);
}

double number(const std::string& opt, const std::string& v) {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !std::isfinite(d)) {
    fail("option " + opt + ": not a number: '" + v + "'");
  }
  return d;
}

std::uint64_t integer(const std::string& opt, const std::string& v) {
  char* end = nullptr;
  const unsigned long long n = std::strtoull(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0') {
    fail("option " + opt + ": not an integer: '" + v + "'");
  }
  return n;
}

/// --layout procedural|fs-rules: true for the Formula Student rules generator.
bool layout_is_fs_rules(const std::string& v) {
  if (v != "procedural" && v != "fs-rules") {
    fail("unknown layout '" + v + "' (procedural, fs-rules)");
  }
  return v == "fs-rules";
}

Fault parse_fault(const std::string& spec) {
  Fault f;
  const auto colon = spec.find(':');
  const auto at = spec.find('@');
  if (colon == std::string::npos || at == std::string::npos || at < colon) {
    fail("fault '" + spec + "': expected kind:stream@start[-end][:p]");
  }
  const std::string kind = spec.substr(0, colon);
  const std::string stream = spec.substr(colon + 1, at - colon - 1);
  std::string rest = spec.substr(at + 1);
  if (kind == "freeze") {
    f.kind = FaultKind::kFreeze;
  } else if (kind == "dropout") {
    f.kind = FaultKind::kDropout;
  } else if (kind == "frame_loss") {
    f.kind = FaultKind::kFrameLoss;
  } else if (kind == "checksum_burst") {
    f.kind = FaultKind::kChecksumBurst;
  } else {
    fail("fault '" + spec + "': unknown kind '" + kind + "'");
  }
  f.stream = -2;
  if (stream == "all") {
    f.stream = -1;
  }
  for (std::size_t i = 0; i < kStreams; ++i) {
    if (kStreamNames[i] == stream) {
      f.stream = static_cast<int>(i);
    }
  }
  if (f.stream == -2) {
    fail("fault '" + spec + "': unknown stream '" + stream + "'");
  }
  const auto pc = rest.find(':');
  if (pc != std::string::npos) {
    f.probability = number("--fault", rest.substr(pc + 1));
    rest = rest.substr(0, pc);
  }
  const auto dash = rest.find('-');
  f.t_start_s = number("--fault", rest.substr(0, dash));
  if (dash != std::string::npos) {
    const std::string end = rest.substr(dash + 1);
    f.t_end_s = end == "end" ? 1e9 : number("--fault", end);
  }
  if (f.t_end_s <= f.t_start_s || f.probability < 0.0 || f.probability > 1.0) {
    fail("fault '" + spec + "': empty window or probability outside [0, 1]");
  }
  return f;
}

int cmd_drive(const std::vector<std::string>& a) {
  DriveSpec d;
  std::string out;
  bool vary = false;
  bool fs_layout = false;
  bool temp_given = false;
  bool aggression_given = false;
  std::uint64_t vary_seed = 0;
  bool heldout = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string& o = a[i];
    if (o == "--heldout") {
      heldout = true;
      continue;
    }
    if (i + 1 >= a.size()) {
      fail("option " + o + " needs a value");
    }
    const std::string& v = a[++i];
    if (o == "--out") {
      out = v;
    } else if (o == "--track") {
      if (v == "skidpad") {
        d.track = TrackKind::kSkidpad;
      } else if (v == "acceleration") {
        d.track = TrackKind::kAcceleration;
      } else if (v == "autocross" || v == "trackdrive") {
        d.track = fs_layout ? TrackKind::kFsRules : TrackKind::kAutocross;
      } else if (v == "fs-rules") {
        d.track = TrackKind::kFsRules;
      } else {
        d.track = TrackKind::kCsv;
        d.track_csv = v;
      }
    } else if (o == "--layout") {
      fs_layout = layout_is_fs_rules(v);
      if (d.track == TrackKind::kAutocross || d.track == TrackKind::kFsRules) {
        d.track = fs_layout ? TrackKind::kFsRules : TrackKind::kAutocross;
      }
    } else if (o == "--track-seed") {
      d.track_seed = integer(o, v);
    } else if (o == "--length") {
      d.track_length_m = number(o, v);
    } else if (o == "--surface") {
      const auto s = parse_surface(v);
      if (!s) {
        fail("unknown surface '" + v + "' (flat, gravel, bumpy, wet)");
      }
      d.surface = *s;
    } else if (o == "--temp") {
      d.ambient_C = number(o, v);
      temp_given = true;
    } else if (o == "--duration") {
      d.duration_s = number(o, v);
    } else if (o == "--aggression") {
      d.aggression = number(o, v);
      aggression_given = true;
    } else if (o == "--vary") {
      vary = true;
      vary_seed = integer(o, v);
    } else if (o == "--seed") {
      d.seed = integer(o, v);
    } else if (o == "--t0") {
      d.t0_unix_s = number(o, v);
    } else if (o == "--fault") {
      d.faults.push_back(parse_fault(v));
    } else {
      fail("unknown option " + o);
    }
  }
  if (out.empty()) {
    fail("drive: --out <prefix> is required");
  }
  if (d.duration_s <= 0.0 || d.duration_s > 3600.0 || d.aggression < 0.5 || d.aggression > 1.5) {
    fail("drive: duration must be in (0, 3600] s and aggression in [0.5, 1.5]");
  }
  if (vary) {
    CarVariation var = sample_variation(vary_seed);
    if (temp_given) {
      var.ambient_C = d.ambient_C;
      var.tyre_temp_C = std::max(var.tyre_temp_C, var.ambient_C);
    }
    if (aggression_given) {
      var.aggression = d.aggression;
    }
    d = with_variation(d, var);
  }
  const std::filesystem::path p(out);
  d.name = p.filename().string();
  if (const auto why = reserved_seed_in(d); why && !heldout) {
    fail("drive: " + *why +
         " (velest's own held-out drives, tools/eval/heldout.sh, pass --heldout; the benchmark's are made by "
         "velest-sim benchmark)");
  }
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : ".";
  std::filesystem::create_directories(dir);
  const DriveResult r = run_drive(d);
  const std::size_t frames = write_drive_files(r, dir);
  std::printf("%s: %.2f s, %zu frames, peak |ay| %.2f g, peak rear sideslip %.1f deg, max off-line %.2f m\n",
              out.c_str(), r.duration_s, frames, r.peak_ay_m_s2 / kGravity_m_s2,
              r.peak_beta_rear_rad * 57.29577951308232, r.max_lateral_error_m);
  return 0;
}

int cmd_dataset(const std::vector<std::string>& a) {
  std::string out;
  std::uint64_t seed = 1;
  PlanOptions options;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] == "--randomise") {
      options.randomise = true;
      continue;
    }
    if (a[i] == "--fs-rules-layouts") {
      options.fs_rules_layouts = true;
      continue;
    }
    if (i + 1 >= a.size()) {
      fail("option " + a[i] + " needs a value");
    }
    if (a[i] == "--out") {
      out = a[++i];
    } else if (a[i] == "--seed") {
      seed = integer(a[i], a[i + 1]);
      ++i;
    } else {
      fail("unknown option " + a[i]);
    }
  }
  if (out.empty()) {
    fail("dataset: --out <dir> [--seed N] [--randomise] [--fs-rules-layouts]");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto rows = generate_dataset(out, seed, write_drive_files, true, options);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double total = 0.0;
  for (const auto& r : rows) {
    total += r.duration_s;
  }
  std::printf("%zu drives, %.3f s of driving in %.2f s (%.0fx real time); manifest: %s/manifest.csv\n", rows.size(),
              total, wall, total / wall, out.c_str());
  return 0;
}

int cmd_benchmark(const std::vector<std::string>& a) {
  if (a.size() != 2 || a[0] != "--out") {
    fail("benchmark: --out <dir>");
  }
  const auto rows = generate_benchmark(a[1], write_drive_files);
  double total = 0.0;
  for (const auto& r : rows) {
    total += r.duration_s;
  }
  std::printf("benchmark: %zu drives in %zu groups, %.1f s of driving; manifest: %s/manifest.csv\n", rows.size(),
              kBenchmarkGroups.size(), total, a[1].c_str());
  return 0;
}

/// The reserved seeds: all of them, or the first drive and track seed of a set and its size
/// (what tools/eval/heldout.sh reads).
int cmd_reserved(const std::vector<std::string>& a) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  if (a.empty()) {
    std::printf(
        "reserved %llu-%llu\nheldout drive seeds %llu-%llu, track seeds %llu-%llu\n"
        "benchmark drive seeds %llu-%llu, track seeds %llu-%llu\n",
        u(kReservedSeeds.first), u(kReservedSeeds.last), u(kHeldOutDriveSeeds.first), u(kHeldOutDriveSeeds.last),
        u(kHeldOutTrackSeeds.first), u(kHeldOutTrackSeeds.last), u(kBenchmarkDriveSeeds.first),
        u(kBenchmarkDriveSeeds.last), u(kBenchmarkTrackSeeds.first), u(kBenchmarkTrackSeeds.last));
    return 0;
  }
  if (a.size() == 1 && (a[0] == "heldout" || a[0] == "benchmark")) {
    const bool h = a[0] == "heldout";
    const SeedRange drive = h ? kHeldOutDriveSeeds : kBenchmarkDriveSeeds;
    const SeedRange track = h ? kHeldOutTrackSeeds : kBenchmarkTrackSeeds;
    std::printf("%llu %llu %llu\n", u(drive.first), u(track.first), u(std::min(drive.size(), track.size())));
    return 0;
  }
  fail("reserved: [heldout|benchmark]");
}

int cmd_track(const std::vector<std::string>& a) {
  std::string out;
  std::uint64_t seed = 1;
  double length = 450.0;
  bool fs_layout = false;
  for (std::size_t i = 0; i + 1 < a.size(); i += 2) {
    if (a[i] == "--out") {
      out = a[i + 1];
    } else if (a[i] == "--seed") {
      seed = integer(a[i], a[i + 1]);
    } else if (a[i] == "--length") {
      length = number(a[i], a[i + 1]);
    } else if (a[i] == "--layout") {
      fs_layout = layout_is_fs_rules(a[i + 1]);
    } else {
      fail("unknown option " + a[i]);
    }
  }
  if (out.empty()) {
    fail("track: --out <file.csv> is required");
  }
  const Track t = fs_layout ? make_fs_rules(seed, length) : make_autocross(seed, length);
  t.write_csv(out);
  std::printf("%s: %s, %.1f m, min radius %.1f m\n", out.c_str(), t.name().c_str(), t.length_m(),
              1.0 / t.max_abs_curvature());
  return 0;
}

int cmd_calibrate() {
  const CalibrationFigures c = measure_calibration();
  std::printf("0-100 km/h            %.3f s   (paper: 2.1 s)\n", c.time_0_100_s);
  std::printf("peak launch slip      %.3f     (paper: ~0.20)\n", c.peak_launch_slip);
  std::printf("peak lateral accel.   %.2f g    (paper: 1.7 g)\n", c.peak_lateral_g);
  std::printf("peak rear sideslip    %.1f deg  (paper: ~10 deg, aggressive cornering)\n", c.peak_rear_sideslip_deg);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage();
    return 2;
  }
  const std::string cmd = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (cmd == "drive") {
      return cmd_drive(args);
    }
    if (cmd == "dataset") {
      return cmd_dataset(args);
    }
    if (cmd == "benchmark") {
      return cmd_benchmark(args);
    }
    if (cmd == "reserved") {
      return cmd_reserved(args);
    }
    if (cmd == "track") {
      return cmd_track(args);
    }
    if (cmd == "calibrate") {
      return cmd_calibrate();
    }
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      usage();
      return 0;
    }
  } catch (const std::exception& e) {
    fail(e.what());
  }
  usage();
  return 2;
}
