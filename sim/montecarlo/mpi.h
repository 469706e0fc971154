#pragma once
// The MPI layer of Monte Carlo campaigns (the only code that sees mpi.h).
// Built against OpenMPI when CMake finds MPI; without it every process is
// rank 0 of 1. MPI starts only when the process was launched by mpirun (the
// launcher's environment variables are set), so a plain `trnsim mc` never
// needs an MPI runtime.

namespace trnsim {

struct MpiWorld {
  int rank = 0;
  int size = 1;
  bool active = false;  ///< MPI_Init was called
};

/// Whether this build has MPI.
bool MpiBuilt();
/// The number of processes mpirun started (its environment), 1 without it.
int MpiLauncherSize();
/// Initializes MPI when launched by mpirun (else rank 0 of 1).
MpiWorld MpiStart(int* argc, char*** argv);
/// Waits for every rank (no-op without MPI).
void MpiBarrier(const MpiWorld& world);
/// The sum of `value` over the ranks (the value itself without MPI).
long MpiSum(const MpiWorld& world, long value);
/// Finalizes MPI when it was started.
void MpiStop(MpiWorld* world);
/// Aborts every rank with `code` (exits the process without MPI).
[[noreturn]] void MpiAbortAll(const MpiWorld& world, int code);

}  // namespace trnsim
