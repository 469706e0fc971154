#pragma once
// Worlds the benchmarks share.

#include "core/frames.h"
#include "env/world_detail.h"

namespace trnsim {

/// data/terrain/world_nominal.yaml's detail layer (10 cm finest posts).
inline WorldDetailConfig NominalDetail() {
  WorldDetailConfig c;
  c.site_lon_rad = 23.5 * kDegToRad;
  c.center_east_m = -250000.0;
  c.size_east_m = 520000.0;
  c.size_north_m = 40000.0;
  c.finest_m = 0.1;
  c.seed = 20261216;
  c.craters.d_max_m = 120.0;
  c.rocks.k = 0.02;
  c.rocks.d_max_m = 2.0;
  c.roughness.rms_m = 0.15;
  c.roughness.reference_scale_m = 60.0;
  return c;
}

}  // namespace trnsim
