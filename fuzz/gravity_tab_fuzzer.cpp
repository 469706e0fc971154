// PDS SHADR .tab text -> coefficients -> a truncated spherical-harmonic model, evaluated once.
#include <Eigen/Core>

#include <algorithm>

#include "env/gravity_field.h"
#include "env/gravity_sh.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::QuietLogs();
  fuzz::ExpectOnlyTypedErrors([&] {
    const SphericalHarmonicCoefficients k = ParseShadrText(fuzz::AsText(data, size), "fuzz.tab");
    TRNSIM_DEMAND(k.C.size() == SphericalHarmonicCoefficients::Index(k.degree + 1, 0));
    const SphericalHarmonicGravity model(k, std::min(k.degree, 20));
    // Huge coefficients may overflow to inf; the evaluation must not fail otherwise.
    (void)model.CalcAcceleration(Eigen::Vector3d(1.8e6, 2.0e5, -3.0e5));
  });
  return 0;
}
