#include "studio_server.hpp"

#include <algorithm>
#include <cctype>
#include <functional>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "charanim/core/options.hpp"
#include "charanim/pipeline/config.hpp"
#include "charanim/pipeline/memory_budget.hpp"
#include "charanim/render/background.hpp"
#include "charanim/version.hpp"
#include "studio_assets.hpp"

namespace charanim::cli {
namespace {

using httplib::Request;
using httplib::Response;
using nlohmann::json;

// Longest name an upload keeps in messages.
constexpr std::size_t kMaxNameLength = 80;

void answer(Response& res, const JobOutcome& outcome) {
  res.status = outcome.status;
  res.set_content(outcome.body, outcome.content_type.c_str());
}

void answer_error(Response& res, int status, const std::string& message) {
  answer(res, error_outcome(status, message));
}

JobOutcome busy() {
  return error_outcome(503, "busy: every job slot and the queue are taken; try again");
}

// An upload's file name as messages give it: its last component, letters, digits, '.', '-' and
// '_' only; "image" when nothing is left.
std::string safe_name(const std::string& filename, const std::string& fallback) {
  std::string base = filename.substr(filename.find_last_of("/\\") + 1);
  std::string out;
  for (const char c : base) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_') out += c;
  }
  if (out.size() > kMaxNameLength) out.resize(kMaxNameLength);
  return out.empty() || out.front() == '.' ? fallback : out;
}

// The extension the job's copy of a picture gets: the upload's, when it is a short word.
std::string suffix_of(const std::string& name) {
  const std::size_t dot = name.find_last_of('.');
  if (dot == std::string::npos || name.size() - dot > 6) return "";
  std::string ext = name.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// Keys whose value is a file on this machine: a client names none (the pictures are uploads).
void refuse_client_paths(const AnimateOptions& o) {
  const AnimateOptions d;
  std::vector<std::string> keys;
  if (!o.second_pose.empty()) keys.push_back("second_pose");
  if (!o.handles.empty()) keys.push_back("handles");
  if (!o.flow_out.empty()) keys.push_back("flow_out");
  if (!o.writer.sprite_sheet.empty()) keys.push_back("writer.sprite_sheet");
  if (o.part.cascade_dir != d.part.cascade_dir) keys.push_back("part.cascade_dir");
  if (o.face.model_path != d.face.model_path && o.face.model_path != "none")
    keys.push_back("face.model_path");
  if (parse_plate(o.background.plate).kind == PlateKind::image) keys.push_back("background.plate");
  if (keys.empty()) return;
  throw Error(ErrorCode::usage, "config: '" + keys.front() +
                                    "' names a file on the server; the studio takes pictures only "
                                    "as uploads");
}

// The options of a request: its `config` field over the defaults (as `--config`), with the
// studio's pixel limit.
AnimateOptions options_of(const Request& req, const StudioSettings& settings) {
  AnimateOptions options;
  options.read.max_pixels = settings.max_pixels;
  if (req.has_file("config")) {
    try {
      apply_config_json(req.get_file_value("config").content, options);
    } catch (const Error& e) {
      const std::string what = e.what();  // the library names the key ("config: …") already
      throw Error(e.code(), what.rfind("config", 0) == 0 ? what : "config: " + what);
    }
  }
  if (options.read.max_pixels > settings.max_pixels) {
    throw Error(ErrorCode::usage, "config: read.max_pixels is over the studio's limit of " +
                                      std::to_string(settings.max_pixels) + " (--max-pixels)");
  }
  // The memory budget a config may set is at most what the machine has (0 = that, the default).
  const std::optional<std::int64_t> available = available_memory_bytes();
  if (options.memory.max_mb > 0 && available && options.memory.max_mb > (*available >> 20)) {
    throw Error(ErrorCode::usage, "config: memory.max_mb is over the " +
                                      std::to_string(*available >> 20) + " MiB available");
  }
  refuse_client_paths(options);
  ensure_valid(options);
  return options;
}

OutputFormat format_of(const Request& req) {
  if (!req.has_file("format")) return OutputFormat::gif;
  const std::string name = req.get_file_value("format").content;
  const std::optional<OutputFormat> f = parse_output_format(name);
  if (!f || (*f != OutputFormat::gif && *f != OutputFormat::webp && *f != OutputFormat::mp4)) {
    throw Error(ErrorCode::usage,
                "format: '" + name.substr(0, kMaxNameLength) + "' is not gif, webp or mp4");
  }
  return *f;
}

// A job from a multipart request: `image`, and optionally `config`, `format` and `second` (a
// second picture of the character: key pose B instead of the mirror).
JobSpec job_of(const Request& req, JobKind kind, const StudioSettings& settings) {
  if (!req.is_multipart_form_data()) {
    throw Error(ErrorCode::usage, "the request is not multipart/form-data with a field 'image'");
  }
  if (!req.has_file("image"))
    throw Error(ErrorCode::usage, "the field 'image' (the picture) is missing");
  JobSpec spec;
  spec.kind = kind;
  spec.options = options_of(req, settings);
  spec.format = kind == JobKind::animate ? format_of(req) : OutputFormat::gif;
  const httplib::MultipartFormData image = req.get_file_value("image");
  spec.image = image.content;
  spec.image_name = safe_name(image.filename, "image");
  spec.image_suffix = suffix_of(spec.image_name);
  if (req.has_file("second")) {
    const httplib::MultipartFormData second = req.get_file_value("second");
    spec.second = second.content;
    spec.second_name = safe_name(second.filename, "second");
    spec.second_suffix = suffix_of(spec.second_name);
    if (spec.second.empty())
      throw Error(ErrorCode::input, spec.second_name + ": the file is empty");
  }
  return spec;
}

// Runs `handler`, turning a library error into its JSON answer.
void guarded(Response& res, const std::function<void()>& handler) {
  try {
    handler();
  } catch (const Error& e) {
    std::string m = e.what();
    std::replace(m.begin(), m.end(), '\n', ' ');
    answer_error(res, http_status(e.code()), m);
  }
}

json status_json(const Job& job) {
  const JobStatus s = job.status();
  const double progress = s.state == JobState::done ? 1.0
                          : s.total > 0             ? static_cast<double>(s.done) / s.total
                                                    : 0.0;
  return {{"id", job.id()},   {"state", state_name(s.state)}, {"stage", s.stage}, {"done", s.done},
          {"total", s.total}, {"progress", progress}};
}

// The message of an error answer httplib made itself (no route, an upload over the limit).
std::string default_message(int status, const StudioSettings& settings) {
  switch (status) {
    case 404:
      return "not found";
    case 405:
      return "method not allowed";
    case 413:
      return "upload too large: the limit is " + std::to_string(settings.max_upload >> 20) +
             " MiB (--max-upload)";
    default:
      return "HTTP " + std::to_string(status);
  }
}

}  // namespace

StudioServer::StudioServer(const StudioSettings& settings, JobQueue& queue)
    : settings_(settings), queue_(queue), server_(std::make_unique<httplib::Server>()) {
  add_routes();
}

StudioServer::~StudioServer() = default;

int StudioServer::bind() {
  int port = settings_.port;
  if (port == 0) {
    port = server_->bind_to_any_port(settings_.host);
  } else if (!server_->bind_to_port(settings_.host, port)) {
    port = -1;
  }
  if (port <= 0) {
    throw Error(ErrorCode::usage, "studio: cannot listen on " + settings_.host + ":" +
                                      std::to_string(settings_.port));
  }
  const std::string p = std::to_string(port);
  for (const std::string& name :
       {settings_.host, std::string("localhost"), std::string("127.0.0.1")}) {
    const std::string shown = name.find(':') != std::string::npos ? "[" + name + "]" : name;
    hosts_.push_back(shown);
    hosts_.push_back(shown + ":" + p);
  }
  return port;
}

bool StudioServer::listen() { return server_->listen_after_bind(); }
void StudioServer::stop() { server_->stop(); }
bool StudioServer::running() const { return server_->is_running(); }

bool StudioServer::host_allowed(const std::string& host) const {
  return std::find(hosts_.begin(), hosts_.end(), host) != hosts_.end();
}

bool StudioServer::origin_allowed(const std::string& origin) const {
  constexpr std::string_view kScheme = "http://";
  return origin.rfind(kScheme, 0) == 0 && host_allowed(origin.substr(kScheme.size()));
}

void StudioServer::add_routes() {
  httplib::Server& s = *server_;
  s.set_payload_max_length(settings_.max_upload);
  s.set_pre_routing_handler([this](const Request& req, Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Content-Type-Options", "nosniff");
    if (!host_allowed(req.get_header_value("Host"))) {
      answer_error(res, 403, "refused: the Host header is not this studio's address");
      return httplib::Server::HandlerResponse::Handled;
    }
    const bool reads = req.method == "GET" || req.method == "HEAD";
    if (!reads && req.has_header("Origin") && !origin_allowed(req.get_header_value("Origin"))) {
      answer_error(res, 403, "refused: the request comes from another site (Origin)");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  s.set_error_handler([this](const Request&, Response& res) {
    if (res.body.empty()) answer_error(res, res.status, default_message(res.status, settings_));
  });
  s.set_exception_handler([](const Request&, Response& res, std::exception_ptr) {
    answer_error(res, 500, "internal error");
  });
  s.Get("/api/health", [](const Request&, Response& res) {
    res.set_content(json{{"status", "ok"}, {"version", kVersion}}.dump(), "application/json");
  });
  s.Post("/api/config", [this](const Request& req, Response& res) {
    guarded(res, [&] {
      res.set_content(config_to_json(options_of(req, settings_)), "application/json");
    });
  });
  for (const auto& [route, kind] :
       {std::pair{"/api/animate", JobKind::animate}, std::pair{"/api/inspect", JobKind::inspect}}) {
    s.Post(route, [this, kind = kind](const Request& req, Response& res) {
      guarded(res, [&] {
        const std::shared_ptr<Job> job = queue_.submit(job_of(req, kind, settings_));
        if (!job) return answer(res, busy());
        const JobOutcome outcome = job->wait();
        queue_.remove(job->id());
        answer(res, outcome);
      });
    });
  }
  s.Post("/api/jobs", [this](const Request& req, Response& res) {
    guarded(res, [&] {
      const std::shared_ptr<Job> job = queue_.submit(job_of(req, JobKind::animate, settings_));
      if (!job) return answer(res, busy());
      res.status = 202;
      res.set_content(status_json(*job).dump(), "application/json");
    });
  });
  const char* kJob = R"(/api/jobs/([0-9a-f]{1,40}))";
  s.Get(kJob, [this](const Request& req, Response& res) {
    const std::shared_ptr<Job> job = queue_.find(req.matches[1]);
    if (!job) return answer_error(res, 404, "no such job");
    res.set_content(status_json(*job).dump(), "application/json");
  });
  s.Get(std::string(kJob) + "/result", [this](const Request& req, Response& res) {
    const std::shared_ptr<Job> job = queue_.find(req.matches[1]);
    if (!job) return answer_error(res, 404, "no such job");
    answer(res, job->outcome());
  });
  s.Delete(kJob, [this](const Request& req, Response& res) {
    if (!queue_.remove(req.matches[1])) return answer_error(res, 404, "no such job");
    res.set_content(json{{"state", "cancelled"}}.dump(), "application/json");
  });
  s.Get(R"(/[a-z0-9_./-]*)", [](const Request& req, Response& res) {
    const StudioAsset* asset = find_studio_asset(req.path);
    if (!asset) return answer_error(res, 404, "not found");
    res.set_header("Content-Security-Policy",
                   "default-src 'self'; img-src 'self' blob: data:; media-src 'self' blob:");
    res.set_content(std::string(asset->bytes), std::string(asset->content_type).c_str());
  });
}

}  // namespace charanim::cli
