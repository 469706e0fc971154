#pragma once
// How many threads a process of trnsim may use for its own parallel loops
// (terrain sampling, Embree scene builds, the ray-cast camera's tiles).
//
// The environment variable TRNSIM_THREADS, when set to a positive integer,
// fixes the count; otherwise it is the number of CPUs this process may run on
// (its affinity mask, so that a process bound to one core by mpirun or
// taskset uses one). A Monte Carlo pool sets TRNSIM_THREADS=1 for its runs:
// the campaign is parallel across runs, and a run that also spread over every
// core would only contend with its neighbours.

namespace trnsim {

/// The thread count described above; always >= 1.
int CalcAvailableThreads();

}  // namespace trnsim
