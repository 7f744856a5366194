// chor studio over HTTP (cpp-httplib): every request is turned into a
// serve::Request and answered by the Studio; bodies over the studio's limit
// get 413 before they are read. Bound to 127.0.0.1 unless told otherwise.
#pragma once
#include <memory>
#include <string>

#include "serve/studio.hpp"

namespace httplib {
class Server;
}

namespace chor::serve {

class Server {
 public:
  explicit Server(Studio& studio);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds host:port (port 0: any free port); returns the port, or throws
  // ParameterError when the address cannot be bound.
  int bind(const std::string& host, int port);
  // Serves until stop() (from another thread or a signal watcher).
  void run();
  void stop();
  bool running() const;

 private:
  Studio& studio_;
  std::unique_ptr<httplib::Server> http_;
};

}  // namespace chor::serve
