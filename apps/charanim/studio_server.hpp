#pragma once
// The studio's HTTP side (cpp-httplib): the embedded page, GET /api/health, POST /api/animate and
// /api/inspect (answered when the job ends), the jobs API with progress and cancel, and
// POST /api/config (a partial config in, the full --save-config JSON out). Every error is JSON
// {"error": "..."} with the CLI's words. Requests whose Host is not the bound address or
// localhost are refused (DNS rebinding), and so are state-changing requests from another Origin.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "studio_jobs.hpp"

namespace httplib {
class Server;
}

namespace charanim::cli {

struct StudioSettings {
  std::string host = "127.0.0.1";
  int port = 8765;                     // 0 = any free port
  std::size_t max_upload = 64u << 20;  // bytes of one request
  std::int64_t max_pixels = 64000000;  // pictures over this are refused; a config may only lower it
};

class StudioServer {
 public:
  StudioServer(const StudioSettings& settings, JobQueue& queue);
  ~StudioServer();
  // Binds the address; returns the port. Throws Error(usage) when it cannot.
  int bind();
  // Serves until stop(); false when it could not serve.
  bool listen();
  void stop();
  bool running() const;

 private:
  void add_routes();
  bool host_allowed(const std::string& host) const;
  bool origin_allowed(const std::string& origin) const;

  StudioSettings settings_;
  JobQueue& queue_;
  std::unique_ptr<httplib::Server> server_;
  std::vector<std::string> hosts_;  // Host values accepted, with and without the port
};

}  // namespace charanim::cli
