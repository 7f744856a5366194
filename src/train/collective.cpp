#include "train/collective.hpp"

#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor::train {

#ifdef CHOR_HAVE_MPI
std::unique_ptr<Collective> join_mpi_job();  // mpi_collective.cpp
#endif

void Collective::abort(const std::string& message, int code) {
  fmt::print(stderr, "chor: {}: {}\n", where(), message);
  std::exit(code);
}

PeerFailed::PeerFailed(int rank)
    : std::runtime_error(fmt::format("stopped: rank {} failed", rank)), failed_rank(rank) {}

bool launched_by_launcher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

int launcher_job_size() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* n = std::getenv(v)) return std::atoi(n);
  return 0;
}

bool built_with_mpi() {
#ifdef CHOR_HAVE_MPI
  return true;
#else
  return false;
#endif
}

std::unique_ptr<Collective> join_job() {
  if (!launched_by_launcher()) return std::make_unique<Collective>();
#ifdef CHOR_HAVE_MPI
  return join_mpi_job();
#else
  throw ParameterError(
      "this chor was started by mpirun but built without MPI: rebuild with -DCHOR_MPI=ON "
      "(scripts/setup.sh does, with Debian's libopenmpi-dev)");
#endif
}

Collective& single_process() {
  static Collective one;
  return one;
}

std::uint64_t broadcast_count(Collective& comm, std::uint64_t n) {
  comm.broadcast(&n, sizeof n);
  return n;
}

void broadcast_string(Collective& comm, std::string& s) {
  s.resize(broadcast_count(comm, s.size()));
  comm.broadcast(s.data(), s.size());
}

void broadcast_floats(Collective& comm, std::vector<float>& v) {
  v.resize(broadcast_count(comm, v.size()));
  comm.broadcast(v.data(), v.size() * sizeof(float));
}

}  // namespace chor::train
