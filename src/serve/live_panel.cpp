#include "serve/live_panel.hpp"

#include <omp.h>

#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

#include "serve/fields.hpp"
#include "serve/generation.hpp"
#include "serve/live.hpp"

namespace chor::serve {

using nlohmann::json;

namespace {

// A text field, `fallback` when absent; 400 naming it when it is not text or too long.
std::string text_field(const json& body, const char* key, std::string fallback) {
  const json* v = field(body, key);
  if (!v) return fallback;
  if (!v->is_string() || v->get<std::string>().size() > 200)
    throw HttpError(400, fmt::format("{}: {} is not a text of at most 200 characters", key, v->dump().substr(0, 40)));
  return v->get<std::string>();
}

LiveOptions live_options(const json& body) {
  LiveOptions o;
  o.listen = text_field(body, "listen", "9001");
  o.osc = text_field(body, "osc", "");
  if (const std::string mode = text_field(body, "mode", ""); !mode.empty()) o.mode = live_mode_from_name(mode);
  o.input = generate::osc_layout_from_name(text_field(body, "input", "chor"), "input");
  o.modes.pause_seconds = number_field(body, "pause", o.modes.pause_seconds, 0.1, 600);
  o.modes.hold_seconds = number_field(body, "hold", o.modes.hold_seconds, 0.1, 3600);
  o.modes.follow = number_field(body, "follow", o.modes.follow, 0, 1);
  o.modes.start_seconds = number_field(body, "start_seconds", o.modes.start_seconds, 0.1, 60);
  return o;
}

// Millimetres are enough to draw, and keep an event a few kilobytes.
json rounded(const float* p, std::size_t n) {
  json a = json::array();
  for (std::size_t i = 0; i < n; ++i) a.push_back(std::round(p[i] * 1000.f) / 1000.0);
  return a;
}

}  // namespace

LiveHandlers::LiveHandlers(const std::optional<model::Model>& model, const Limits& limits)
    : model_(model), limits_(limits) {}

LiveHandlers::~LiveHandlers() {
  std::lock_guard control(control_);
  finish();
}

void LiveHandlers::add_routes(RouteTable& table) {
  table.add("POST", "/api/live", member_handler(*this, &LiveHandlers::start));
  table.add("GET", "/api/live", member_handler(*this, &LiveHandlers::get));
  table.add("DELETE", "/api/live", member_handler(*this, &LiveHandlers::stop));
}

json LiveHandlers::state() const {
  json skeleton = nullptr;
  if (model_) skeleton = {{"joints", model_->skeleton.names}, {"parents", model_->skeleton.parents}};
  return {{"running", running_},   {"port", running_ ? json(port_) : json(nullptr)},
          {"mode", mode_},         {"frames_in", frames_in_},
          {"frames_sent", frames_sent_}, {"report", report_},
          {"error", error_.empty() ? json(nullptr) : json(error_)}, {"skeleton", skeleton}};
}

Response LiveHandlers::start(const Request& request, const Captures&) {
  std::lock_guard control(control_);
  if (!model_) throw HttpError(409, "the studio has no model: start it with --model RUN to dance live");
  const json body = parse_body(request.body);
  const LiveOptions options = live_options(body);
  generate::Settings settings = read_settings(body, limits_);
  if (!field(body, "variations")) settings.variations = 1;
  {
    std::lock_guard lock(mutex_);
    if (running_) throw HttpError(409, "live is running: stop it first (DELETE /api/live)");
  }
  finish();  // a run that ended by itself is joined before another starts
  std::lock_guard lock(mutex_);
  session_ = std::make_unique<LiveSession>(*model_, settings, options);  // ParameterError: a 400 naming the field
  session_->watch([this](const LiveMoment& m) {
    std::lock_guard held(mutex_);
    ++moment_;
    index_ = m.index;
    // The latest of each: the dancer as last seen, the model as last sent.
    const std::size_t values = model_->skeleton.size() * 3;
    if (m.dancer) ++frames_in_, dancer_.assign(m.dancer, m.dancer + values);
    if (m.model) {
      ++frames_sent_;
      model_frames_.assign(m.model, m.model + static_cast<std::size_t>(m.streams) * values);
      streams_ = m.streams;
    }
    moved_.notify_all();
  });
  running_ = true;
  port_ = session_->port();
  mode_ = live_mode_name(session_->mode());
  report_ = nullptr;
  error_.clear();
  frames_in_ = frames_sent_ = 0;
  dancer_.clear();
  model_frames_.clear();
  streams_ = 0;
  stopping_.store(false);
  worker_ = std::thread([this] {
    // One thread, as chor live runs (cli/cmd_live.cpp says why), unless told otherwise.
    if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(1);
    json report;
    std::string error;
    try {
      report = session_->run(stopping_).to_json();
    } catch (const std::exception& e) {
      error = e.what();
    }
    std::lock_guard held(mutex_);
    running_ = false;
    report_ = report;
    error_ = error;
    ++moment_;  // the page hears that it ended
    moved_.notify_all();
  });
  return json_response({{"live", state()}});
}

Response LiveHandlers::get(const Request&, const Captures&) {
  std::lock_guard lock(mutex_);
  return json_response({{"live", state()}});
}

Response LiveHandlers::stop(const Request&, const Captures&) {
  std::lock_guard control(control_);
  {
    std::lock_guard lock(mutex_);
    if (!running_ && !worker_.joinable()) throw HttpError(409, "live is not running");
  }
  finish();
  std::lock_guard lock(mutex_);
  return json_response({{"live", state()}});
}

void LiveHandlers::finish() {
  stopping_.store(true);
  if (worker_.joinable()) worker_.join();
  std::lock_guard lock(mutex_);
  session_.reset();
}

std::optional<std::pair<long, std::string>> LiveHandlers::next_event(long seen, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!moved_.wait_for(lock, timeout, [&] { return moment_ != seen; })) return std::nullopt;
  const std::size_t values = model_ ? model_->skeleton.size() * 3 : 0;
  json models = json::array();
  for (int k = 0; k < streams_; ++k) models.push_back(rounded(model_frames_.data() + k * values, values));
  const json event = {{"moment", moment_},
                      {"index", index_},
                      {"running", running_},
                      {"frames_in", frames_in_},
                      {"frames_sent", frames_sent_},
                      {"dancer", dancer_.empty() ? json(nullptr) : rounded(dancer_.data(), dancer_.size())},
                      {"model", models}};
  return std::pair{moment_, event.dump()};
}

}  // namespace chor::serve
