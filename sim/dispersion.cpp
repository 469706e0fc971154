#include "sim/dispersion.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "core/rng.h"

namespace trnsim {

const char* DispersionKindToString(DispersionKind k) {
  switch (k) {
    case DispersionKind::kNormal:
      return "normal";
    case DispersionKind::kUniform:
      return "uniform";
    case DispersionKind::kFixed:
      return "fixed";
  }
  return "?";
}

std::vector<Dispersion> LoadDispersions(const ConfigNode& root) {
  std::vector<Dispersion> out;
  if (!root.Has("dispersions")) {
    root.MarkUsed("dispersions");
    return out;
  }
  const ConfigNode block = root.Child("dispersions");
  for (const std::string& key : block.Keys()) {
    Dispersion d;
    d.key = key;
    if (key.empty() || key.front() == '.' || key.back() == '.' ||
        key.find("..") != std::string::npos) {
      block.Fail(key, "expected a dotted scenario key such as vehicle.mass_kg");
    }
    if (key == "seed" || key == "run_index" || key.rfind("dispersions", 0) == 0) {
      block.Fail(key, "this key cannot be dispersed");
    }
    if (!block.HasMap(key)) {
      block.Fail(key, "expected {normal: {mean, sigma}}, {uniform: {min, max}} or {fixed: VALUE}");
    }
    const ConfigNode spec = block.Child(key);
    const std::string last =
        key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
    d.integer =
        last == "seed" || (last.size() > 5 && last.compare(last.size() - 5, 5, "_seed") == 0);
    spec.Read("integer", &d.integer);
    const int kinds = static_cast<int>(spec.Has("normal")) + static_cast<int>(spec.Has("uniform")) +
                      static_cast<int>(spec.Has("fixed"));
    if (kinds != 1) {
      block.Fail(key,
                 "expected exactly one of normal: {mean, sigma}, uniform: {min, max} or fixed");
    }
    if (spec.Has("normal")) {
      d.kind = DispersionKind::kNormal;
      const ConfigNode n = spec.Child("normal");
      n.ReadRequired("mean", &d.a);
      n.ReadRequired("sigma", &d.b);
      if (d.b < 0.0) n.Fail("sigma", fmt::format("sigma must be >= 0, got {}", d.b));
      n.Finish();
    } else if (spec.Has("uniform")) {
      d.kind = DispersionKind::kUniform;
      const ConfigNode u = spec.Child("uniform");
      u.ReadRequired("min", &d.a);
      u.ReadRequired("max", &d.b);
      if (d.a > d.b) u.Fail("max", fmt::format("min ({}) > max ({})", d.a, d.b));
      if (d.integer && (d.a != std::floor(d.a) || d.b != std::floor(d.b))) {
        u.Fail("min", "an integer parameter needs whole min and max");
      }
      u.Finish();
    } else {
      d.kind = DispersionKind::kFixed;
      spec.Read("fixed", &d.fixed_text);
      double v = 0.0;
      try {
        size_t used = 0;
        v = std::stod(d.fixed_text, &used);
        d.fixed_numeric = used == d.fixed_text.size() && std::isfinite(v);
      } catch (const std::exception&) {
        d.fixed_numeric = false;
      }
      d.a = d.fixed_numeric ? v : std::numeric_limits<double>::quiet_NaN();
    }
    spec.Finish();
    out.push_back(d);
  }
  block.Finish();
  return out;
}

double DrawDispersion(const Dispersion& d, uint64_t seed, uint64_t run_index) {
  switch (d.kind) {
    case DispersionKind::kNormal: {
      Rng rng = RngStreams(seed, run_index).Stream("dispersions/" + d.key);
      const double x = rng.Normal(d.a, d.b);
      return d.integer ? std::round(x) : x;
    }
    case DispersionKind::kUniform: {
      Rng rng = RngStreams(seed, run_index).Stream("dispersions/" + d.key);
      if (d.integer) {
        return d.a + static_cast<double>(rng.UniformIndex(static_cast<uint64_t>(d.b - d.a) + 1));
      }
      return rng.Uniform(d.a, d.b);
    }
    case DispersionKind::kFixed:
      return d.a;
  }
  return d.a;
}

ConfigNode ApplyDispersions(const ConfigNode& root, const std::vector<Dispersion>& dispersions,
                            uint64_t run_index, std::vector<DrawnValue>* drawn) {
  uint64_t seed = 1;
  root.Read("seed", &seed);
  ConfigNode tree = root.DeepCopy();
  tree.SetScalar("run_index", std::to_string(run_index), "run_index");
  for (const Dispersion& d : dispersions) {
    const std::string error_key = "dispersions." + d.key;
    DrawnValue v;
    v.key = d.key;
    if (d.kind == DispersionKind::kFixed && !d.fixed_numeric) {
      v.text = d.fixed_text;
      v.value = std::numeric_limits<double>::quiet_NaN();
    } else {
      v.value = DrawDispersion(d, seed, run_index);
      v.text = d.integer ? fmt::format("{:.0f}", v.value) : fmt::format("{:.17g}", v.value);
    }
    tree.SetScalar(d.key, v.text, error_key);
    if (drawn) drawn->push_back(v);
  }
  return tree;
}

}  // namespace trnsim
