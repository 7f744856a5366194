#include "serve/jobs.hpp"

#include <exception>
#include <utility>

#include <fmt/format.h>

#include "serve/fields.hpp"

namespace chor::serve {

using nlohmann::json;

Jobs::Jobs(std::size_t max_pending, std::size_t max_finished)
    : max_pending_(max_pending), max_finished_(max_finished), worker_([this] { run_worker(); }) {}

Jobs::~Jobs() { shutdown(); }

std::optional<long> Jobs::submit(std::string kind, JobWork work) {
  std::lock_guard lock(mutex_);
  if (stopping_) return std::nullopt;
  std::size_t pending = queue_.size();
  for (const auto& [id, job] : jobs_) pending += job->state == "running";
  if (pending >= max_pending_) return std::nullopt;
  auto job = std::make_shared<Job>();
  job->id = next_id_++;
  job->kind = std::move(kind);
  job->work = std::move(work);
  jobs_[job->id] = job;
  queue_.push_back(job);
  wake_.notify_one();
  return job->id;
}

json Jobs::describe(const Job& job, bool with_result) {
  json j = {{"id", job.id}, {"kind", job.kind}, {"state", job.state}, {"done", job.done}, {"total", job.total}};
  if (job.state == "failed") j["error"] = job.error;
  if (with_result && job.state == "done") j["result"] = job.result;
  return j;
}

std::optional<json> Jobs::status(long id, bool with_result) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return describe(*it->second, with_result);
}

json Jobs::list() const {
  std::lock_guard lock(mutex_);
  json all = json::array();
  for (const auto& [id, job] : jobs_) all.push_back(describe(*job, false));
  return all;
}

bool Jobs::cancel(long id) {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return false;
  Job& job = *it->second;
  if (job.state == "queued") {
    std::erase_if(queue_, [&](const auto& q) { return q->id == id; });
    job.state = "cancelled";
    job.work = nullptr;
    finished_.push_back(id);
    forget_old();
    return true;
  }
  if (job.state != "running") return false;
  job.cancelled = true;  // the work sees it at its next progress report
  return true;
}

void Jobs::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && !worker_.joinable()) return;
    stopping_ = true;
    for (auto& [id, job] : jobs_)
      if (job->state == "queued" || job->state == "running") job->cancelled = true;
    for (auto& job : queue_) job->state = "cancelled";
    queue_.clear();
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void Jobs::forget_old() {
  while (finished_.size() > max_finished_) {
    jobs_.erase(finished_.front());
    finished_.pop_front();
  }
}

void Jobs::run_worker() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = queue_.front();
      queue_.pop_front();
      job->state = "running";
    }
    const JobProgress progress = [this, &job](long done, long total) {
      if (job->cancelled) throw JobCancelled{};
      std::lock_guard lock(mutex_);
      job->done = done;
      job->total = total;
    };
    std::string state = "done", error;
    json result;
    try {
      result = job->work(progress);
    } catch (const JobCancelled&) {
      state = "cancelled";
    } catch (const std::exception& e) {
      state = "failed";
      error = e.what();
    } catch (...) {
      state = "failed";
      error = "unknown error";
    }
    std::lock_guard lock(mutex_);
    if (job->cancelled && state == "done") state = "cancelled";
    job->state = state;
    job->error = error;
    job->result = std::move(result);
    job->work = nullptr;
    finished_.push_back(job->id);
    forget_old();
  }
}

// ------------------------------------------------------------------- endpoints

namespace {

long job_id(const Captures& c) { return whole_number("id", c.at("id"), 1, 1L << 40); }

}  // namespace

void JobHandlers::add_routes(RouteTable& table) {
  table.add("GET", "/api/jobs", member_handler(*this, &JobHandlers::get_jobs));
  table.add("GET", "/api/jobs/{id}", member_handler(*this, &JobHandlers::get_job));
  table.add("DELETE", "/api/jobs/{id}", member_handler(*this, &JobHandlers::cancel_job));
}

Response JobHandlers::get_jobs(const Request&, const Captures&) const { return json_response({{"jobs", jobs_.list()}}); }

Response JobHandlers::get_job(const Request&, const Captures& c) const {
  const long id = job_id(c);
  auto s = jobs_.status(id);
  if (!s) throw HttpError(404, fmt::format("job {}: no such job (finished jobs are kept a while only)", id));
  return json_response(*s);
}

Response JobHandlers::cancel_job(const Request&, const Captures& c) {
  const long id = job_id(c);
  if (!jobs_.cancel(id)) throw HttpError(404, fmt::format("job {}: not queued or running", id));
  return json_response(*jobs_.status(id, false));
}

}  // namespace chor::serve
