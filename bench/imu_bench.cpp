// Cost of one IMU sample (sensors/imu.h) with the default LN-200-class error
// budget: 12 normal draws, two 3x3 error-matrix products and the increments;
// and with quantisation of the increments on.

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "core/rng.h"
#include "core/sim_time.h"
#include "sensors/imu.h"

namespace trnsim {
namespace {

void BM_ImuSample(benchmark::State& state) {
  ImuConfig config;
  if (state.range(0) != 0) {
    config.accel_dv_lsb_mps = 1e-4;
    config.gyro_dtheta_lsb_rad = 1e-7;
  }
  Imu imu(config, RngStreams(1, 0).Stream("imu"));
  const Eigen::Vector3d f_B(0.1, -0.2, 1.62), w_IB_B(1e-3, 2e-3, -5e-4);
  SimTime t;
  for (auto _ : state) {
    t += imu.period();
    benchmark::DoNotOptimize(imu.CalcMeasurement(t, f_B, w_IB_B));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ImuSample)->Arg(0)->Arg(1)->ArgName("quantised");

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();
