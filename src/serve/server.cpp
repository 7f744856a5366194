#include "serve/server.hpp"

#include <httplib.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"

namespace chor::serve {

namespace {

void answer(Studio& studio, const httplib::Request& in, httplib::Response& out) {
  Request r;
  r.method = in.method;
  r.path = in.path;
  for (const auto& [key, value] : in.params) r.query[key] = value;  // the last of a repeated key
  r.body = in.body;
  const Response a = studio.handle(r);
  out.status = a.status;
  if (!a.download.empty()) out.set_header("Content-Disposition", fmt::format("attachment; filename=\"{}\"", a.download));
  if (!a.allow.empty()) out.set_header("Allow", a.allow);
  out.set_header("Cache-Control", "no-store");
  out.set_content(a.body, a.content_type);
}

// The Live panel's moments as server-sent events: each new one as it comes
// (a slow page gets the latest, not a backlog), a comment every second
// between them, until the page goes or the server stops.
void live_events(LiveHandlers& live, httplib::Response& out) {
  out.set_header("Cache-Control", "no-store");
  out.set_chunked_content_provider("text/event-stream", [&live, seen = -1L](std::size_t, httplib::DataSink& sink) mutable {
    const auto event = live.next_event(seen, std::chrono::milliseconds(1000));
    const std::string text = event ? fmt::format("data: {}\n\n", event->second) : std::string(": waiting\n\n");
    if (event) seen = event->first;
    return sink.is_writable() && sink.write(text.data(), text.size());
  });
}

}  // namespace

Server::Server(Studio& studio) : studio_(studio), http_(std::make_unique<httplib::Server>()) {
  auto handler = [this](const httplib::Request& in, httplib::Response& out) { answer(studio_, in, out); };
  http_->Get("/api/live/events", [this](const httplib::Request&, httplib::Response& out) { live_events(studio_.live(), out); });
  http_->Get(".*", handler);
  http_->Post(".*", handler);
  http_->Delete(".*", handler);
  http_->set_payload_max_length(studio.limits().max_body);
  // A response goes out as headers, then body: under Nagle the body waits for
  // the client's delayed ACK of the headers, about 45 ms a request on a
  // kept-alive connection (test_soak.cpp's 10,000 requests: minutes; with
  // TCP_NODELAY on both ends, 3 s).
  http_->set_tcp_nodelay(true);
  http_->set_read_timeout(10, 0);
  http_->set_write_timeout(30, 0);
  // What httplib answers itself (413 for an oversize body, 400 for a request
  // it cannot parse, 404/405 for other methods) gets a JSON message too.
  http_->set_error_handler([](const httplib::Request&, httplib::Response& out) {
    if (!out.body.empty()) return;
    const std::string message = out.status == 413 ? "the body is too large" : fmt::format("HTTP {}", out.status);
    out.set_content(nlohmann::json{{"error", message}}.dump(), "application/json");
  });
  http_->set_exception_handler([](const httplib::Request&, httplib::Response& out, std::exception_ptr) {
    out.status = 500;
    out.set_content(R"({"error":"internal error"})", "application/json");
  });
}

Server::~Server() { stop(); }

int Server::bind(const std::string& host, int port) {
  if (port < 0 || port > 65535) throw ParameterError(fmt::format("--port: {} is not between 0 and 65535", port));
  const int bound = port == 0 ? http_->bind_to_any_port(host) : (http_->bind_to_port(host, port) ? port : -1);
  if (bound <= 0) throw ParameterError(fmt::format("--host/--port: cannot listen on {}:{} (in use, or not an address here)", host, port));
  return bound;
}

void Server::run() { http_->listen_after_bind(); }

void Server::stop() {
  if (http_->is_running()) http_->stop();
}

bool Server::running() const { return http_->is_running(); }

}  // namespace chor::serve
