// Collective over MPI_COMM_WORLD (built with CHOR_MPI; used only when a
// launcher started the process). Only the main thread calls MPI
// (MPI_THREAD_FUNNELED): the OpenMP threads of the numeric core never do.
#include <mpi.h>
#include <omp.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "train/collective.hpp"

namespace chor::train {

namespace {

// What rank 0 prints when the launcher stops it (SIGTERM): async-signal-safe,
// two buffers so that a note being replaced is never read half-written.
char stop_notes[2][1024];
std::atomic<int> stop_note = -1;
std::atomic<std::size_t> stop_note_length[2];

extern "C" void on_stop_signal(int sig) {
  const int k = stop_note.load();
  if (k >= 0) {
    const ssize_t written = write(STDERR_FILENO, stop_notes[k], stop_note_length[k].load());
    (void)written;
  }
  signal(sig, SIG_DFL);
  raise(sig);
}

// OpenMP threads for a rank: OMP_NUM_THREADS if set; else this node's cores
// shared among its ranks, and no more than the cores the launcher bound it to
// (mpirun binds each of 2 ranks to a core, more ranks to a socket each).
int threads_for_rank(int ranks_on_node) {
  if (std::getenv("OMP_NUM_THREADS")) return omp_get_max_threads();
  cpu_set_t set;
  CPU_ZERO(&set);
  const int online = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  const int bound = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : online;
  return std::max(1, std::min(bound, online / std::max(1, ranks_on_node)));
}

class MpiCollective final : public Collective {
 public:
  MpiCollective() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_dup(MPI_COMM_WORLD, &comm_);
    MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN);
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    char name[MPI_MAX_PROCESSOR_NAME];
    int length = 0;
    MPI_Get_processor_name(name, &length);
    host_.assign(name, static_cast<std::size_t>(length));
    MPI_Comm node;
    MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &ranks_on_node_);
    MPI_Comm_free(&node);
    omp_set_num_threads(threads_for_rank(ranks_on_node_));
    if (rank_ == 0) signal(SIGTERM, on_stop_signal);
  }

  ~MpiCollective() override {
    if (rank_ == 0) signal(SIGTERM, SIG_DFL);
    if (!requests_.empty()) MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
    MPI_Comm_free(&comm_);
    MPI_Finalize();
  }

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::string where() const override {
    return fmt::format("rank {} of {} on {} ({} thread{})", rank_, size_, host_, omp_get_max_threads(),
                       omp_get_max_threads() == 1 ? "" : "s");
  }

  void start_sum(float* data, std::size_t n) override {
    for (std::size_t done = 0; done < n;) {
      const int count = static_cast<int>(std::min<std::size_t>(n - done, INT_MAX));
      requests_.emplace_back();
      check(MPI_Iallreduce(MPI_IN_PLACE, data + done, count, MPI_FLOAT, MPI_SUM, comm_, &requests_.back()),
            "MPI_Iallreduce");
      done += static_cast<std::size_t>(count);
    }
  }

  void progress() override {
    if (requests_.empty()) return;
    int done = 0;
    check(MPI_Testall(static_cast<int>(requests_.size()), requests_.data(), &done, MPI_STATUSES_IGNORE), "MPI_Testall");
    if (done) requests_.clear();
  }

  void wait() override {
    if (requests_.empty()) return;
    const int err = MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
    requests_.clear();
    check(err, "MPI_Waitall");
  }

  void sum(double* data, std::size_t n) override {
    check(MPI_Allreduce(MPI_IN_PLACE, data, static_cast<int>(n), MPI_DOUBLE, MPI_SUM, comm_), "MPI_Allreduce");
  }

  void broadcast(void* data, std::size_t bytes) override {
    char* p = static_cast<char*>(data);
    for (std::size_t done = 0; done < bytes;) {
      const int count = static_cast<int>(std::min<std::size_t>(bytes - done, INT_MAX));
      check(MPI_Bcast(p + done, count, MPI_BYTE, 0, comm_), "MPI_Bcast");
      done += static_cast<std::size_t>(count);
    }
  }

  std::vector<float> gather(const std::vector<float>& mine) override {
    const int count = static_cast<int>(mine.size());
    std::vector<int> counts(rank_ == 0 ? size_ : 0), offsets;
    check(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_), "MPI_Gather");
    std::vector<float> all;
    if (rank_ == 0) {
      long total = 0;
      for (int c : counts) {
        offsets.push_back(static_cast<int>(total));
        total += c;
      }
      if (total > INT_MAX) throw CommunicationError(fmt::format("{}: gather of {} floats is too large", where(), total));
      all.resize(static_cast<std::size_t>(total));
    }
    check(MPI_Gatherv(mine.data(), count, MPI_FLOAT, all.data(), counts.data(), offsets.data(), MPI_FLOAT, 0, comm_),
          "MPI_Gatherv");
    return all;
  }

  int lowest_failing(bool failed) override {
    int mine = failed ? rank_ : INT_MAX, lowest = INT_MAX;
    check(MPI_Allreduce(&mine, &lowest, 1, MPI_INT, MPI_MIN, comm_), "MPI_Allreduce");
    return lowest == INT_MAX ? -1 : lowest;
  }

  void barrier() override { check(MPI_Barrier(comm_), "MPI_Barrier"); }

  [[noreturn]] void abort(const std::string& message, int code) override {
    fmt::print(stderr, "chor: {}: {}\n", where(), message);
    std::fflush(stderr);
    MPI_Abort(comm_, code);
    std::_Exit(code);
  }

  void set_stop_note(const std::string& note) override {
    if (rank_ != 0) return;
    const int k = stop_note.load() == 0 ? 1 : 0;
    const std::string line = fmt::format("chor: {}: stopped by the launcher (did another rank die?). {}\n", where(), note);
    const std::size_t n = std::min(line.size(), sizeof stop_notes[k]);
    std::memcpy(stop_notes[k], line.data(), n);
    stop_note_length[k] = n;
    stop_note = k;
  }

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1, ranks_on_node_ = 1;
  std::string host_;
  std::vector<MPI_Request> requests_;

  void check(int err, const char* what) const {
    if (err == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(err, text, &length);
    throw CommunicationError(fmt::format("{}: {} failed: {} (did another rank die?)", where(), what,
                                         std::string(text, static_cast<std::size_t>(length))));
  }
};

}  // namespace

std::unique_ptr<Collective> join_mpi_job() { return std::make_unique<MpiCollective>(); }

}  // namespace chor::train
