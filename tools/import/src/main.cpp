// velest-import: a team's logs -> velest's dataset format (tools/import/README.md).
//
//   velest-import csv --mapping team.toml --out DIR/NAME [--car car.toml] [--rate-hz 200] [--split train]
//                     drive.csv [more.csv ...]
//   velest-import export --mapping team.toml --log drive.log [--truth drive.truth.csv] --out drive.csv
//                     [--car car.toml] [--rate-hz 100 | --per-frame]
//
// `csv` writes DIR/NAME.log (candump, velest's DBC), DIR/NAME.truth.csv (the
// reference columns on the grid) and DIR/NAME.meta.toml; velest-features,
// velest_eval.py and `velest replay` then read the drive like a simulated one.
// `export` is the inverse (the worked example's stand-in for a team logger).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "importer.hpp"
#include "velest/app/car.hpp"
#include "velest/app/config_reader.hpp"

namespace {

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "velest-import: %s\n"
               "usage: velest-import csv --mapping <team.toml> --out <dir/name> [--car <car.toml>] [--rate-hz <Hz>]\n"
               "                         [--split <train|validation|test>] <drive.csv> [<more.csv> ...]\n"
               "       velest-import export --mapping <team.toml> --log <drive.log> [--truth <drive.truth.csv>]\n"
               "                         --out <drive.csv> [--car <car.toml>] [--rate-hz <Hz> | --per-frame]\n",
               why.c_str());
  std::exit(2);
}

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
    usage("a command is required (csv or export)");
  }
  const std::string cmd = argv[1];
  if (cmd != "csv" && cmd != "export") {
    usage("unknown command " + cmd);
  }
  std::string mapping, out, car_path = velest::app::default_car_file(), split, log, truth;
  double rate_hz = cmd == "csv" ? 200.0 : 100.0;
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
    } else if (a == "--split" && cmd == "csv") {
      split = value();
    } else if (a == "--log" && cmd == "export") {
      log = value();
    } else if (a == "--truth" && cmd == "export") {
      truth = value();
    } else if (a == "--per-frame" && cmd == "export") {
      per_frame = true;
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown argument " + a);
    } else if (cmd == "csv") {
      files.push_back(a);
    } else {
      usage("unexpected argument " + a);
    }
  }
  if (mapping.empty() || out.empty()) {
    usage("--mapping and --out are required");
  }
  if (!(rate_hz >= 1.0 && rate_hz <= 10000.0)) {
    usage("--rate-hz must be in [1, 10000]");
  }
  const velest::app::CarConfig car = load_car(car_path);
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
