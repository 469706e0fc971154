// MakeNavFilter (nav/nav_filter.h), apart from the configuration code so
// that a reader of scenarios links neither estimator (the fuzz targets).
#include <memory>
#include <utility>

#include "nav/ekf.h"
#include "nav/nav_filter.h"
#include "nav/reacquire.h"
#include "nav/smoother.h"

namespace trnsim {

std::unique_ptr<NavFilter> MakeNavFilter(const NavFilterConfig& config,
                                         const GravityModel& onboard_gravity,
                                         const TerrainSource& onboard_map) {
  std::unique_ptr<NavFilter> f;
  if (config.estimator == NavEstimator::kSmoother) {
    f = std::make_unique<Smoother>(config, onboard_gravity, onboard_map);
  } else {
    f = std::make_unique<Ekf>(config, onboard_gravity, onboard_map);
  }
  if (config.trn_reset_after <= 0) return f;
  return std::make_unique<TrnResetFilter>(std::move(f), config.trn_reset_after,
                                          config.gate_probability);
}

}  // namespace trnsim
