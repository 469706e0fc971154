// trnsim gravity: potential and acceleration of a gravity model.
//
//   trnsim gravity --model FILE|builtin|point-mass [--degree N]
//                  (--lat D --lon D --alt M | --points IN.csv) [--out OUT.csv]
//
// One point (geodetic latitude/longitude in degrees, altitude in metres above
// the ellipsoid of env/moon.h): one JSON line on stdout. A points file (CSV
// with a header and columns name,x_m,y_m,z_m,N in any order; Moon-fixed metres,
// N = degree and order to use for that row): CSV name,x_m,y_m,z_m,N,U,ax,ay,az
// at full precision (%.17g) to --out (written atomically) or stdout.

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "apps/commands.h"
#include "apps/csv_readers.h"
#include "core/errors.h"
#include "core/frames.h"
#include "core/output.h"
#include "env/gravity.h"
#include "env/gravity_sh.h"
#include "env/moon.h"

namespace trnsim::apps {
namespace {

struct GravityArgs {
  std::string model = "builtin";
  int degree = -1;
  std::optional<double> lat_deg;
  std::optional<double> lon_deg;
  std::optional<double> alt_m;
  std::string points;
  std::string out;
};

struct Result {
  double U = 0.0;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
};

std::string CsvHeader() { return "name,x_m,y_m,z_m,N,U,ax,ay,az\n"; }

std::string CsvRow(const std::string& name, const Eigen::Vector3d& p, int N, const Result& r) {
  return fmt::format("{},{},{},{},{},{},{},{},{}\n", name, FormatDouble(p.x()), FormatDouble(p.y()),
                     FormatDouble(p.z()), N, FormatDouble(r.U), FormatDouble(r.a.x()),
                     FormatDouble(r.a.y()), FormatDouble(r.a.z()));
}

Result Evaluate(const GravityModel& model, const Eigen::Vector3d& p, int N) {
  Result r;
  const auto* sh = dynamic_cast<const SphericalHarmonicGravity*>(&model);
  if (sh != nullptr && N < sh->degree()) {
    sh->CalcPotentialAndAcceleration(p, N, &r.U, &r.a);  // truncated on the fly
  } else {
    model.CalcPotentialAndAcceleration(p, &r.U, &r.a);
  }
  return r;
}

void Run(const GravityArgs& args) {
  const bool single = args.lat_deg || args.lon_deg || args.alt_m;
  if (single && !args.points.empty()) throw UsageError("give either --lat/--lon/--alt or --points");
  if (!single && args.points.empty()) throw UsageError("give --lat/--lon/--alt or --points IN.csv");
  if (single && !(args.lat_deg && args.lon_deg && args.alt_m)) {
    throw UsageError("--lat, --lon and --alt go together");
  }
  const std::unique_ptr<GravityModel> model = MakeGravityModel(args.model, args.degree);

  if (single) {
    if (*args.lat_deg < -90.0 || *args.lat_deg > 90.0) {
      throw UsageError(fmt::format("--lat {} outside [-90, 90]", *args.lat_deg));
    }
    const Geodetic g{*args.lat_deg * kDegToRad, *args.lon_deg * kDegToRad, *args.alt_m};
    const Eigen::Vector3d p = Ellipsoid::Moon().CalcCartesian(g);
    if (p.norm() < 1.0) throw UsageError("the point is at the Moon's centre");
    const Result r = Evaluate(*model, p, model->degree());
    const nlohmann::ordered_json j = {{"x_m", p.x()},         {"y_m", p.y()}, {"z_m", p.z()},
                                      {"N", model->degree()}, {"U", r.U},     {"ax", r.a.x()},
                                      {"ay", r.a.y()},        {"az", r.a.z()}};
    if (!args.out.empty()) {
      WriteFileAtomically(args.out, CsvHeader() + CsvRow("point", p, model->degree(), r));
    }
    std::printf("%s\n", j.dump().c_str());
    return;
  }

  const std::filesystem::path in_path(args.points);
  const std::vector<GravityPointRow> rows = ParseGravityPointsCsv(ReadTextFile(in_path), in_path);
  std::string csv = CsvHeader();
  for (const GravityPointRow& row : rows) {
    if (row.N > model->degree()) {
      throw DataError(in_path, fmt::format("line {}: N = {} exceeds the degree {} of {}", row.line,
                                           row.N, model->degree(), model->description()));
    }
    csv += CsvRow(row.name, row.p_MQ_M, row.N, Evaluate(*model, row.p_MQ_M, row.N));
  }
  if (args.out.empty()) {
    std::fputs(csv.c_str(), stdout);
  } else {
    WriteFileAtomically(args.out, csv);
  }
}

}  // namespace

void AddGravityCommand(CliCommand& app) {
  CliCommand* cmd = app.add_subcommand(
      "gravity",
      "Gravity potential U and acceleration a = grad U in the Moon-fixed frame M at a point or a "
      "CSV of points");
  auto args = std::make_shared<GravityArgs>();
  cmd->add_option("--model", args->model,
                  "point-mass, builtin (LP165P 8x8, embedded) or a .cof / SHADR .tab/.sha file")
      ->capture_default_str();
  cmd->add_option("--degree", args->degree,
                  "Degree and order to use (-1: all of the model's; at most the file's degree)")
      ->capture_default_str();
  cmd->add_option("--lat", args->lat_deg, "Geodetic latitude [deg]");
  cmd->add_option("--lon", args->lon_deg, "East longitude [deg]");
  cmd->add_option("--alt", args->alt_m, "Altitude above the reference ellipsoid [m]");
  cmd->add_option("--points", args->points,
                  "CSV with a header and columns name,x_m,y_m,z_m,N (Moon-fixed metres; N = "
                  "degree and order for that row)");
  cmd->add_option("--out", args->out,
                  "Write CSV name,x_m,y_m,z_m,N,U,ax,ay,az here (atomically) instead of stdout");
  cmd->footer(
      "Example: trnsim gravity --model ../shared/data/moon/LP165P.cof --degree 165 --lat 26.1 "
      "--lon 3.6 --alt 15000");
  cmd->callback([args] { Run(*args); });
}

}  // namespace trnsim::apps
