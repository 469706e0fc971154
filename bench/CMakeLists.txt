# benchmarks: each area adds its own
