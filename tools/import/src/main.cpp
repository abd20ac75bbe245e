// velest-import: a team's logs -> velest's dataset format (tools/import/README.md).
//
//   velest-import csv --mapping team.toml --out DIR/NAME [--car car.toml] [--rate-hz 200] [--split train]
//                     drive.csv [more.csv ...]
//   velest-import candump --config team-car.toml --out DIR/NAME [--rate-hz 200] [--split train]
//                     [--reference-mapping ref.toml --reference ref.csv ...] drive.log
//   velest-import export --mapping team.toml --log drive.log [--truth drive.truth.csv] --out drive.csv
//                     [--car car.toml] [--rate-hz 100 | --per-frame]
//
// `csv` writes DIR/NAME.log (candump, velest's DBC), DIR/NAME.truth.csv (the
// reference columns on the grid) and DIR/NAME.meta.toml; velest-features,
// velest_eval.py and `velest replay` then read the drive like a simulated one.
// `candump` re-encodes a log in the car's own DBC ([can].dbc + [can].mapping
// of the configuration, decoded exactly as velest decodes it) into velest's.
// `export` is the inverse (the worked example's stand-in for a team logger).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "importer.hpp"
#include "velest/app/car.hpp"
#include "velest/app/config_reader.hpp"

namespace {

constexpr const char* kUsage =
    "usage: velest-import csv --mapping <team.toml> --out <dir/name> [--car <car.toml>] [--rate-hz <Hz>]\n"
    "                         [--split <train|validation|test>] <drive.csv> [<more.csv> ...]\n"
    "       velest-import candump --config <team-car.toml> --out <dir/name> [--rate-hz <Hz>] [--split <s>]\n"
    "                         [--reference-mapping <ref.toml> --reference <ref.csv> ...] <drive.log>\n"
    "       velest-import export --mapping <team.toml> --log <drive.log> [--truth <drive.truth.csv>]\n"
    "                         --out <drive.csv> [--car <car.toml>] [--rate-hz <Hz> | --per-frame]\n"
    "       velest-import --help\n"
    "tools/import/README.md documents the mapping file, the commands and a worked example.\n";

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "velest-import: %s\n%s", why.c_str(), kUsage);
  std::exit(2);
}

bool is_help(const std::string& a) { return a == "--help" || a == "-h" || a == "help"; }

velest::app::CarConfig load_car(const std::string& path) {
  auto reader = velest::app::ConfigReader::from_file(path);
  velest::app::CarConfig car = velest::app::read_car(reader);
  if (!reader.ok()) {
    std::string all;
    for (const auto& e : reader.errors()) {
      all.append(all.empty() ? "" : "\n").append(e);
    }
    throw velest::import::ImportError(all);
  }
  return car;
}

int run(int argc, char** argv) {
  if (argc < 2) {
    usage("a command is required (csv, candump or export)");
  }
  const std::string cmd = argv[1];
  for (int i = 1; i < argc; ++i) {
    if (is_help(argv[i])) {
      std::fputs(kUsage, stdout);
      return 0;
    }
  }
  if (cmd != "csv" && cmd != "export" && cmd != "candump") {
    usage("unknown command " + cmd + " (csv, candump or export)");
  }
  std::string mapping, out, car_path = velest::app::default_car_file(), split, log, truth;
  double rate_hz = cmd == "export" ? 100.0 : 200.0;
  std::string ref_mapping;
  std::vector<std::string> ref_files;
  bool per_frame = false;
  std::vector<std::string> files;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage(a + " needs a value");
      }
      return argv[++i];
    };
    if (a == "--mapping") {
      mapping = value();
    } else if (a == "--out") {
      out = value();
    } else if (a == "--car" || a == "--config") {
      car_path = value();
    } else if (a == "--rate-hz") {
      rate_hz = std::atof(value().c_str());
    } else if (a == "--reference-mapping" && cmd == "candump") {
      ref_mapping = value();
    } else if (a == "--reference" && cmd == "candump") {
      ref_files.push_back(value());
    } else if (a == "--split" && cmd != "export") {
      split = value();
    } else if (a == "--log" && cmd == "export") {
      log = value();
    } else if (a == "--truth" && cmd == "export") {
      truth = value();
    } else if (a == "--per-frame" && cmd == "export") {
      per_frame = true;
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown argument " + a);
    } else if (cmd != "export") {
      files.push_back(a);
    } else {
      usage("unexpected argument " + a);
    }
  }
  if (out.empty() || (mapping.empty() && cmd != "candump")) {
    usage("--mapping and --out are required");
  }
  if (!(rate_hz >= 1.0 && rate_hz <= 10000.0)) {
    usage("--rate-hz must be in [1, 10000]");
  }
  const velest::app::CarConfig car = load_car(car_path);
  if (cmd == "candump") {
    if (files.size() != 1) {
      usage("candump imports one log");
    }
    if (ref_mapping.empty() != ref_files.empty()) {
      usage("--reference-mapping and --reference go together");
    }
    std::optional<velest::import::ImportedDrive> ref;
    if (!ref_files.empty()) {
      ref = velest::import::import_csv(velest::import::read_mapping(ref_mapping), car, ref_files, rate_hz);
    }
    const auto c = velest::import::import_candump(files.front(), car_path, rate_hz, ref ? &*ref : nullptr);
    velest::import::write_drive(c.drive, out, split, ref_mapping, car);
    std::fprintf(stderr,
                 "velest-import: %s.log: %zu frames re-encoded in velest's DBC (%llu decode errors, %llu frames not "
                 "velest inputs), %.3f s; %zu signals, %zu reference sensors, %zu reference columns\n",
                 out.c_str(), c.drive.frames.size(), static_cast<unsigned long long>(c.decode_errors),
                 static_cast<unsigned long long>(c.not_inputs),
                 static_cast<double>(c.drive.end_ns - c.drive.t0_ns) * 1e-9, c.drive.signals.size(),
                 c.drive.ref_sensors.size(), c.drive.reference.size());
    return 0;
  }
  const velest::import::Mapping m = velest::import::read_mapping(mapping);
  if (cmd == "export") {
    if (log.empty()) {
      usage("--log is required");
    }
    velest::import::export_csv(m, car, {log, truth, out, per_frame ? 0.0 : rate_hz});
    return 0;
  }
  if (files.empty()) {
    usage("no CSV file given");
  }
  const velest::import::ImportedDrive d = velest::import::import_csv(m, car, files, rate_hz);
  velest::import::write_drive(d, out, split, mapping, car);
  std::fprintf(stderr,
               "velest-import: %s.log: %zu frames from %zu CSV rows, %.3f s; %zu signals, %zu reference columns "
               "(grid %g Hz)\n",
               out.c_str(), d.frames.size(), d.csv_rows, static_cast<double>(d.end_ns - d.t0_ns) * 1e-9,
               d.signals.size(), d.reference.size(), rate_hz);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "velest-import: %s\n", e.what());
    return 1;
  }
}
