#include "sim/faults.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <type_traits>
#include <variant>

#include "core/output.h"
#include "env/moon.h"

namespace trnsim {
namespace {

bool Covers(const std::optional<FaultInterval>& f, double t, const std::string& sensor) {
  return f && t >= f->from_s && t <= f->to_s && (f->sensor.empty() || f->sensor == sensor);
}

FaultInterval ReadInterval(const ConfigNode& n) {
  FaultInterval f;
  n.ReadRequired("from_s", &f.from_s);
  n.ReadRequired("to_s", &f.to_s);
  n.Read("sensor", &f.sensor);
  if (!(f.to_s >= f.from_s)) n.Fail("to_s", "must not be before from_s");
  return f;
}

std::string Vec(const Eigen::Vector3d& v) {
  return fmt::format("[{}, {}, {}]", FormatDouble(v.x()), FormatDouble(v.y()), FormatDouble(v.z()));
}

std::string SensorKey(const FaultInterval& f) {
  return f.sensor.empty() ? "" : ", sensor: " + f.sensor;
}

}  // namespace

FaultConfig LoadFaultConfig(const ConfigNode& faults) {
  FaultConfig c;
  if (faults.Has("altimeter_dropout")) {
    const ConfigNode n = faults.Child("altimeter_dropout");
    c.altimeter_dropout = ReadInterval(n);
    n.Finish();
  }
  if (faults.Has("trn_outliers")) {
    const ConfigNode n = faults.Child("trn_outliers");
    c.trn_outliers = ReadInterval(n);
    n.Read("offset_m", &c.trn_offset_enu_m);
    n.Finish();
  }
  if (faults.Has("velocimeter_bias_jump")) {
    const ConfigNode n = faults.Child("velocimeter_bias_jump");
    FaultInterval f;
    n.ReadRequired("at_s", &f.from_s);
    f.to_s = std::numeric_limits<double>::infinity();
    n.Read("sensor", &f.sensor);
    n.ReadRequired("bias_mps", &c.velocimeter_bias_enu_mps);
    n.Finish();
    c.velocimeter_bias_jump = f;
  }
  faults.Finish();
  return c;
}

std::string FormatFaultConfig(const FaultConfig& c) {
  if (c.empty()) return "";
  std::string items;
  auto add = [&](const std::string& s) { items += (items.empty() ? "" : ", ") + s; };
  if (c.altimeter_dropout) {
    const FaultInterval& f = *c.altimeter_dropout;
    add(fmt::format("altimeter_dropout: {{from_s: {}, to_s: {}{}}}", FormatDouble(f.from_s),
                    FormatDouble(f.to_s), SensorKey(f)));
  }
  if (c.trn_outliers) {
    const FaultInterval& f = *c.trn_outliers;
    add(fmt::format("trn_outliers: {{from_s: {}, to_s: {}, offset_m: {}{}}}",
                    FormatDouble(f.from_s), FormatDouble(f.to_s), Vec(c.trn_offset_enu_m),
                    SensorKey(f)));
  }
  if (c.velocimeter_bias_jump) {
    const FaultInterval& f = *c.velocimeter_bias_jump;
    add(fmt::format("velocimeter_bias_jump: {{at_s: {}, bias_mps: {}{}}}", FormatDouble(f.from_s),
                    Vec(c.velocimeter_bias_enu_mps), SensorKey(f)));
  }
  return "faults: {" + items + "}\n";
}

bool ApplyFaults(const FaultConfig& faults, double t, Measurement* m) {
  if (!std::isfinite(t)) return false;
  return std::visit(
      [&](auto& x) -> bool {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, AltimeterMeasurement>) {
          if (!Covers(faults.altimeter_dropout, t, x.sensor)) return false;
          x.valid = false;
          x.range_m = std::numeric_limits<double>::quiet_NaN();
          return true;
        } else if constexpr (std::is_same_v<T, TrnFixMeasurement>) {
          if (!x.valid || !Covers(faults.trn_outliers, t, x.sensor)) return false;
          const Ellipsoid& E = Ellipsoid::Moon();
          const Geodetic g = E.CalcGeodetic(x.p_MS_M);
          x.p_MS_M += E.CalcRotationEnu(g.lat_rad, g.lon_rad) * faults.trn_offset_enu_m;
          return true;
        } else if constexpr (std::is_same_v<T, VelocimeterMeasurement>) {
          if (!x.valid || !Covers(faults.velocimeter_bias_jump, t, x.sensor)) return false;
          x.v_enu_mps += faults.velocimeter_bias_enu_mps;
          return true;
        } else {
          return false;
        }
      },
      *m);
}

}  // namespace trnsim
