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

#include <functional>

namespace trnsim {

/// The thread count described above; always >= 1.
int CalcAvailableThreads();

/// Calls body(i) once for every i in [0, n), on min(threads, n) threads (the
/// calling thread among them), which take the indices from a shared counter;
/// returns when every call has returned. For loops whose items (rows, tiles)
/// each write their own output, so the result does not depend on `threads`.
void ParallelFor(int n, int threads, const std::function<void(int)>& body);

}  // namespace trnsim
