#include "env/gravity.h"

#include <fmt/format.h>

#include "core/errors.h"
#include "core/output.h"
#include "env/gravity_field.h"
#include "env/gravity_sh.h"
#include "env/moon.h"

namespace trnsim {

std::unique_ptr<GravityModel> MakeGravityModel(const std::string& spec, int degree) {
  if (spec == "point-mass") return std::make_unique<PointMassGravity>(MoonConstants::kGM_m3ps2);
  if (spec == "builtin") {
    const SphericalHarmonicCoefficients& k = BuiltinLp165pCoefficients();
    if (degree > k.degree) {
      throw ConfigError("", 0, "gravity.degree",
                        fmt::format("degree {} requested but the builtin field holds degrees "
                                    "up to {}; give an LP165P file for more",
                                    degree, k.degree));
    }
    return std::make_unique<SphericalHarmonicGravity>(k, degree);
  }
  if (spec.empty()) throw ConfigError("", 0, "gravity.model", "empty gravity model name");
  const std::filesystem::path path(spec);
  if (!PathExists(path)) {
    throw DataError(path, "gravity model is neither 'point-mass', 'builtin' nor an existing file");
  }
  const SphericalHarmonicCoefficients k = ReadGravityCoefficients(path);
  if (degree > k.degree) {
    throw DataError(path, fmt::format("degree {} requested but the file holds degrees up to {}",
                                      degree, k.degree));
  }
  return std::make_unique<SphericalHarmonicGravity>(k, degree);
}

}  // namespace trnsim
