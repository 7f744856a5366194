// The ranks of a data-parallel training job and what they say to each other.
//
// A process started on its own is rank 0 of 1: every operation is a no-op
// or a copy, and MPI is never initialized. A process started by mpirun (or
// another PMI launcher) in a build with CHOR_MPI joins MPI_COMM_WORLD
// (mpi_collective.cpp). The trainer sees only this interface.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace chor::train {

class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const { return 0; }
  virtual int size() const { return 1; }
  // "rank 1 of 4 on node2", for messages.
  virtual std::string where() const { return "rank 0 of 1"; }

  // Sums n floats in place over every rank without waiting: the sums are in
  // place once wait() returns. progress() lets started sums move on (MPI
  // moves them only inside its calls); call it between pieces of work.
  virtual void start_sum(float* /*data*/, std::size_t /*n*/) {}
  virtual void progress() {}
  virtual void wait() {}
  // Sums in place over every rank, blocking.
  virtual void sum(double* /*data*/, std::size_t /*n*/) {}
  // Rank 0's bytes to every rank.
  virtual void broadcast(void* /*data*/, std::size_t /*bytes*/) {}
  // Every rank's `mine`, concatenated in rank order, on rank 0 (others get nothing).
  virtual std::vector<float> gather(const std::vector<float>& mine) { return mine; }
  // The lowest rank whose `failed` is true, or -1 when none is (every rank must call it).
  virtual int lowest_failing(bool failed) { return failed ? 0 : -1; }
  // Returns when every rank has called it.
  virtual void barrier() {}
  // Set when on_every_rank has stopped every rank together (one failed, all
  // know): they may then wait for each other to report before exiting.
  bool failure_agreed = false;
  // Prints "chor: <where>: <message>" and ends every rank of the job.
  [[noreturn]] virtual void abort(const std::string& message, int code);
  // A line rank 0 prints if the launcher stops it (another rank died): where
  // the last good checkpoint is. Safe to call often; single process: ignored.
  virtual void set_stop_note(const std::string& /*note*/) {}
};

// The job this process belongs to: MPI's when started by a launcher (and
// built with CHOR_MPI; without it that is a ParameterError), else one process.
std::unique_ptr<Collective> join_job();
// Whether a launcher started this process (OpenMPI's, PMIx's or PMI's variables).
bool launched_by_launcher();
// The job's size as the launcher's variables say (OpenMPI's or PMI's), 0 when they do not.
int launcher_job_size();
bool built_with_mpi();
// The one-process job (for callers that never scale out).
Collective& single_process();

// Raised on the ranks that did not fail when another rank did (lowest_failing):
// that rank reports the error; the others stop quietly.
class PeerFailed : public std::runtime_error {
 public:
  explicit PeerFailed(int rank);
  int failed_rank;
};

// A failure of the communication itself (a rank unreachable, MPI errors).
class CommunicationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Runs `work` on every rank; if it throws on any, the lowest such rank
// rethrows its error and the others throw PeerFailed, so that an error every
// rank meets (a bad flag) is reported once and one only some meet (a file
// missing on one node) by the rank that met it.
template <typename Work>
void on_every_rank(Collective& comm, Work&& work) {
  std::exception_ptr error;
  try {
    work();
  } catch (...) {
    error = std::current_exception();
  }
  const int failing = comm.lowest_failing(error != nullptr);
  if (failing >= 0) comm.failure_agreed = true;
  if (failing == comm.rank()) std::rethrow_exception(error);
  if (failing >= 0) throw PeerFailed(failing);
}

// Throws `error()` on the ranks whose fingerprint (`mine()`, fnv1a of what they
// hold, computed only in
// a job of several ranks) differs from rank 0's (PeerFailed on the others).
template <typename Fingerprint, typename Error>
void require_rank0s(Collective& comm, Fingerprint&& fingerprint_of_mine, Error&& error) {
  if (comm.size() == 1) return;
  const std::uint64_t mine = fingerprint_of_mine();
  std::uint64_t zeros = mine;
  comm.broadcast(&zeros, sizeof zeros);
  on_every_rank(comm, [&] {
    if (mine != zeros) throw error();
  });
}

// Rank 0's value to every rank.
void broadcast_string(Collective& comm, std::string& s);
void broadcast_floats(Collective& comm, std::vector<float>& v);
std::uint64_t broadcast_count(Collective& comm, std::uint64_t n);

}  // namespace chor::train
