// Background work for chor studio: generations run one at a time on a single
// worker thread, in the order asked, each reporting its progress. The queue is
// bounded (a busy studio refuses new work instead of piling it up), and only
// the latest finished jobs keep their results. JobHandlers answers the
// /api/jobs endpoints from them.
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "serve/http.hpp"
#include "serve/routes.hpp"

namespace chor::serve {

// Thrown inside a job's work (from its progress callback) when it is cancelled.
struct JobCancelled {};

// A job's work: reports (done, total) as it goes, returns its result.
// The progress callback throws JobCancelled once the job is cancelled.
using JobProgress = std::function<void(long done, long total)>;
using JobWork = std::function<nlohmann::json(const JobProgress& progress)>;

class Jobs {
 public:
  // At most `max_pending` jobs queued or running; the results of the latest
  // `max_finished` finished jobs are kept.
  explicit Jobs(std::size_t max_pending = 4, std::size_t max_finished = 8);
  ~Jobs();  // cancels what is left and joins the worker
  Jobs(const Jobs&) = delete;
  Jobs& operator=(const Jobs&) = delete;

  // The new job's id, or none when max_pending jobs are already waiting.
  std::optional<long> submit(std::string kind, JobWork work);

  // {"id", "kind", "state": queued|running|done|failed|cancelled, "done", "total",
  //  "error" (failed), "result" (done)}; none for an unknown or forgotten id.
  std::optional<nlohmann::json> status(long id, bool with_result = true) const;
  // Every known job's status, without results.
  nlohmann::json list() const;

  // Cancels a queued or running job; false when it is unknown or finished.
  bool cancel(long id);
  // Cancels everything and stops the worker (the destructor does this too).
  void shutdown();

 private:
  struct Job {
    long id = 0;
    std::string kind;
    std::string state = "queued";
    long done = 0, total = 0;
    std::string error;
    nlohmann::json result;
    JobWork work;
    std::atomic<bool> cancelled{false};
  };
  void run_worker();
  static nlohmann::json describe(const Job& job, bool with_result);
  void forget_old();

  const std::size_t max_pending_, max_finished_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::map<long, std::shared_ptr<Job>> jobs_;
  std::deque<long> finished_;
  long next_id_ = 1;
  bool stopping_ = false;
  std::thread worker_;
};

// GET /api/jobs, GET /api/jobs/{id} (with its result), DELETE /api/jobs/{id} (cancel).
class JobHandlers {
 public:
  explicit JobHandlers(Jobs& jobs) : jobs_(jobs) {}
  void add_routes(RouteTable& table);

 private:
  Response get_jobs(const Request& request, const Captures& captures) const;
  Response get_job(const Request& request, const Captures& captures) const;
  Response cancel_job(const Request& request, const Captures& captures);

  Jobs& jobs_;
};

}  // namespace chor::serve
