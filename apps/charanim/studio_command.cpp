#include "studio_command.hpp"

#include <pthread.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "charanim/core/error.hpp"
#include "shared_flags.hpp"
#include "studio_jobs.hpp"
#include "studio_server.hpp"

namespace charanim::cli {
namespace {

// Jobs that may wait behind the running ones before the studio answers 503.
constexpr int kQueueLength = 4;

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1";
}

// SIGINT and SIGTERM blocked in this thread and every thread started after: the watcher takes
// them with sigwait() and stops the server, so no handler runs in the middle of a job.
sigset_t block_stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a client that hangs up is no reason to exit
  return set;
}

// Waits for SIGINT or SIGTERM, then cancels the jobs and stops the server.
void watch_signals(sigset_t set, JobQueue& queue, StudioServer& server,
                   const std::atomic<bool>& ended) {
  int signal = 0;
  sigwait(&set, &signal);
  queue.cancel_all();
  while (!server.running() && !ended) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  server.stop();
}

std::string url_of(const std::string& host, int port) {
  const std::string shown = host.find(':') != std::string::npos ? "[" + host + "]" : host;
  return "http://" + shown + ":" + std::to_string(port) + "/";
}

}  // namespace

CLI::App* setup_studio(CLI::App& app, StudioCli& cli) {
  CLI::App* cmd = app.add_subcommand(
      "studio",
      "Serve a local web page to animate a picture: drop it, see the matte, face and "
      "part, fix them, preview, export (Ctrl-C stops it).");
  cmd->footer("Example:\n  charanim studio            # then open http://127.0.0.1:8765/");
  const char* kServer = "Server";
  cmd->add_option("--host", cli.host,
                  "Address to listen on (another than 127.0.0.1 prints a warning)")
      ->default_str(cli.host)
      ->group(kServer);
  cmd->add_option("--port", cli.port, "Port to listen on (0 = any free port)")
      ->check(CLI::Range(0, 65535))
      ->default_str(std::to_string(cli.port))
      ->group(kServer);
  cmd->add_option("--max-upload", cli.max_upload_mib, "Largest request, in MiB (413 above)")
      ->check(CLI::Range(1, 4096))
      ->default_str(std::to_string(cli.max_upload_mib))
      ->type_name("MIB")
      ->group(kServer);
  cmd->add_option("--jobs", cli.jobs, "Jobs that run at once; a few more wait, then 503")
      ->check(CLI::Range(1, 64))
      ->default_str(std::to_string(cli.jobs))
      ->group(kServer);
  add_max_pixels_flag(cmd, cli.read, kServer);
  return cmd;
}

int run_studio(const StudioCli& cli) {
  if (!is_loopback(cli.host)) {
    std::cerr << "charanim studio: warning: listening on " << cli.host
              << ": other machines can reach this page, and it asks nobody who they are\n";
  }
  const sigset_t signals = block_stop_signals();
  StudioSettings settings;
  settings.host = cli.host;
  settings.port = cli.port;
  settings.max_upload = static_cast<std::size_t>(cli.max_upload_mib) << 20;
  settings.max_pixels = cli.read.max_pixels;
  JobQueue queue(cli.jobs, kQueueLength);
  StudioServer server(settings, queue);
  const int port = server.bind();
  std::cout << "charanim studio: " << url_of(cli.host, port) << " (Ctrl-C stops it)" << std::endl;
  std::atomic<bool> ended{false};
  std::thread watcher(watch_signals, signals, std::ref(queue), std::ref(server), std::cref(ended));
  const bool served = server.listen();
  ended = true;
  if (!served) pthread_kill(watcher.native_handle(), SIGTERM);  // wakes the watcher's sigwait
  watcher.join();
  queue.stop();
  if (!served) throw Error(ErrorCode::internal, "studio: the server stopped unexpectedly");
  std::cout << "charanim studio: stopped" << std::endl;
  return 0;
}

}  // namespace charanim::cli
