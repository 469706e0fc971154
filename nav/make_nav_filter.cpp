// MakeNavFilter (nav/nav_filter.h), apart from the configuration code so
// that a reader of scenarios links neither estimator (the fuzz targets).
#include "nav/ekf.h"
#include "nav/nav_filter.h"
#include "nav/smoother.h"

namespace trnsim {

std::unique_ptr<NavFilter> MakeNavFilter(const NavFilterConfig& config,
                                         const GravityModel& onboard_gravity,
                                         const TerrainSource& onboard_map) {
  if (config.estimator == NavEstimator::kSmoother) {
    return std::make_unique<Smoother>(config, onboard_gravity, onboard_map);
  }
  return std::make_unique<Ekf>(config, onboard_gravity, onboard_map);
}

}  // namespace trnsim
