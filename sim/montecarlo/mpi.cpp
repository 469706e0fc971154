#include "sim/montecarlo/mpi.h"

#include <cstdlib>
#include <initializer_list>

#ifdef TRNSIM_HAVE_MPI
// The C API only (no deprecated C++ bindings, which need libmpi_cxx).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace trnsim {

namespace {
bool LaunchedByMpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}
}  // namespace

int MpiLauncherSize() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
    if (const char* s = std::getenv(v); s != nullptr && std::atoi(s) > 0) return std::atoi(s);
  }
  return 1;
}

#ifdef TRNSIM_HAVE_MPI
bool MpiBuilt() { return true; }

MpiWorld MpiStart(int* argc, char*** argv) {
  MpiWorld w;
  if (!LaunchedByMpirun()) return w;
  MPI_Init(argc, argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &w.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &w.size);
  w.active = true;
  return w;
}

void MpiBarrier(const MpiWorld& world) {
  if (world.active) MPI_Barrier(MPI_COMM_WORLD);
}

long MpiSum(const MpiWorld& world, long value) {
  if (!world.active) return value;
  long sum = 0;
  MPI_Allreduce(&value, &sum, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  return sum;
}

void MpiStop(MpiWorld* world) {
  if (world->active) MPI_Finalize();
  world->active = false;
}

void MpiAbortAll(const MpiWorld& world, int code) {
  if (world.active) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}
#else
bool MpiBuilt() { return false; }
MpiWorld MpiStart(int*, char***) {
  (void)&LaunchedByMpirun;
  return {};
}
void MpiBarrier(const MpiWorld&) {}
long MpiSum(const MpiWorld&, long value) { return value; }
void MpiStop(MpiWorld* world) { world->active = false; }
void MpiAbortAll(const MpiWorld&, int code) { std::exit(code); }
#endif

}  // namespace trnsim
