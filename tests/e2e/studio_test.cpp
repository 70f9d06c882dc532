// `charanim studio` through its HTTP API, on loopback: the page and health, the same bytes as
// the CLI, the bad-input corpus answered with 4xx JSON, concurrent uploads answered 200 or 503,
// Host and Origin checks, the upload limit, the jobs API, and SIGINT during a job (exit 0, the
// jobs' temporary folder gone).

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "support/bad_inputs.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

#ifdef CHARANIM_SANITIZED
constexpr int kSlowdown = 4;
#else
constexpr int kSlowdown = 1;
#endif

// A free loopback port (the kernel's choice, released again for the studio to take).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

std::string png_of(const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  cv::imencode(".png", image, bytes);
  return {bytes.begin(), bytes.end()};
}

httplib::MultipartFormDataItems upload(const std::string& image, const std::string& name,
                                       const std::string& config = "",
                                       const std::string& format = "") {
  httplib::MultipartFormDataItems items = {{"image", image, name, "application/octet-stream"}};
  if (!config.empty()) items.push_back({"config", config, "", ""});
  if (!format.empty()) items.push_back({"format", format, "", ""});
  return items;
}

bool is_json_error(const httplib::Result& r) {
  if (!r) return false;
  const json j = json::parse(r->body, nullptr, false);
  return !j.is_discarded() && j.contains("error") && j["error"].is_string() &&
         !j["error"].get<std::string>().empty();
}

// A studio on a free port, its temporary folder under a scratch folder of its own.
class Studio : public ::testing::Test {
 protected:
  void start(std::vector<std::string> extra = {}) {
    port_ = free_port();
    std::vector<std::string> args = {"studio", "--port", std::to_string(port_)};
    args.insert(args.end(), extra.begin(), extra.end());
    test::CliOptions options;
    options.env = {"TMPDIR=" + tmp_.path().string()};
    options.timeout_s = 300 * kSlowdown;
    const auto start = std::chrono::steady_clock::now();
    server_ = std::make_unique<test::CliProcess>(args, options);
    while (std::chrono::steady_clock::now() - start < std::chrono::seconds(10 * kSlowdown)) {
      if (auto r = client().Get("/"); r && r->status == 200) {
        startup_s_ =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return;
      }
      ASSERT_TRUE(server_->running()) << "the studio ended: " << server_->wait().err;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    FAIL() << "the studio did not answer GET /";
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(std::chrono::seconds(120 * kSlowdown));
    c.set_write_timeout(std::chrono::seconds(30));
    return c;
  }

  // Posts a job long enough to be stopped while it runs (5000 frames); its id, empty (with a
  // failure recorded) when the studio did not take it.
  std::string start_long_job() const {
    auto r = client().Post("/api/jobs",
                           upload(small_picture(), "c.png", R"({"schedule": {"frames": 5000}})"));
    if (!r || r->status != 202) {
      ADD_FAILURE() << "POST /api/jobs: "
                    << (r ? std::to_string(r->status) + " " + r->body : "no answer");
      return {};
    }
    return json::parse(r->body)["id"];
  }

  // The status of GET `path`, or −1 when no answer came.
  int status_of(const std::string& path) const {
    auto r = client().Get(path);
    return r ? r->status : -1;
  }

  // Stops the studio with SIGINT and expects a clean exit with no temporary folder left.
  void stop_cleanly() {
    server_->send_signal(SIGINT);
    const test::CliResult r = server_->wait();
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("http://127.0.0.1:" + std::to_string(port_) + "/"), std::string::npos)
        << r.out;
    EXPECT_TRUE(tmp_.files().empty()) << "left in the temporary folder: " << tmp_.files().front();
  }

  static std::string small_picture() {
    return png_of(test::make_synthetic_character({96, 80}).bgr);
  }

  test::ScratchDir tmp_;
  test::ScratchDir work_;
  int port_ = 0;
  double startup_s_ = 0;  // from starting the process to the first answer to GET /
  std::unique_ptr<test::CliProcess> server_;
};

// GET / is answered within a second of what any charanim command takes to start (the shared
// libraries' loading, slow on a busy machine): the studio loads nothing before it listens.
TEST_F(Studio, ServesThePageAndHealthWithNoExternalUrl) {
  const double version_s = test::run_cli({"--version"}).seconds;
  start();
  EXPECT_LT(startup_s_, version_s + 1.0 * kSlowdown)
      << "charanim --version took " << version_s << " s";
  std::printf("GET / answered %.2f s after the start (charanim --version: %.2f s)\n", startup_s_,
              version_s);
  auto page = client().Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->get_header_value("Content-Type").rfind("text/html", 0), 0u);
  for (const char* asset : {"/", "/studio.js", "/studio.css"}) {
    auto r = client().Get(asset);
    ASSERT_TRUE(r) << asset;
    EXPECT_EQ(r->status, 200) << asset;
    EXPECT_EQ(r->body.find("://"), std::string::npos) << asset << " names an external URL";
  }
  auto health = client().Get("/api/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(json::parse(health->body)["status"], "ok");
  auto missing = client().Get("/no-such-page");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_TRUE(is_json_error(missing));
  stop_cleanly();
}

TEST_F(Studio, AnimateGivesTheCliBytesWithASavedConfig) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const fs::path picture = data / "portraits" / "painting_mona-lisa.jpg";
  const test::CliResult cli =
      test::run_cli({"animate", picture.string(), "-o", (work_ / "cli.gif").string(), "--frames",
                     "4", "--save-config", (work_ / "run.json").string(), "-q"});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  start();
  auto r = client().Post("/api/animate", upload(test::slurp(picture), "painting_mona-lisa.jpg",
                                                test::slurp(work_ / "run.json"), "gif"));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "image/gif");
  EXPECT_TRUE(r->body == test::slurp(work_ / "cli.gif"))
      << "the studio's GIF (" << r->body.size() << " bytes) differs from the CLI's";
  stop_cleanly();
}

TEST_F(Studio, BadInputsGiveA4xxJsonErrorEach) {
  // The corpus' pictures that the CLI animates (exit 0) are left out; the rest exit 3 or 4.
  const std::set<std::string> animated = {"good.png",
                                          "deep_16bit.png",
                                          "grey.png",
                                          "grey_alpha.png",
                                          "palette.png",
                                          "cmyk.jpg",
                                          "all_character.png",
                                          "opaque_rgba.png",
                                          "second_pose_wrong_size.png",
                                          "single_frame.gif",
                                          "heic.heic",
                                          "avif.avif",
                                          "jpeg_orientation_6.jpg"};
  start();
  const std::string frames = R"({"schedule": {"frames": 4}})";
  for (const test::CorpusFile& f : test::bad_pictures()) {
    if (animated.count(f.name)) continue;
    auto r = client().Post("/api/animate", upload(f.bytes, f.name, frames));
    ASSERT_TRUE(r) << f.name << ": no answer";
    EXPECT_TRUE(r->status == 415 || r->status == 422)
        << f.name << ": " << r->status << " " << r->body;
    EXPECT_TRUE(is_json_error(r)) << f.name << ": " << r->body;
  }
  std::string good;
  for (const test::CorpusFile& f : test::bad_pictures()) {
    if (f.name == "good.png") good = f.bytes;
  }
  for (const test::CorpusFile& f : test::bad_json(false)) {
    if (f.kind != test::CorpusKind::config || f.name.find("_good") != std::string::npos) continue;
    auto r = client().Post("/api/animate", upload(good, "good.png", f.bytes));
    ASSERT_TRUE(r) << f.name << ": no answer";
    EXPECT_EQ(r->status, 400) << f.name << ": " << r->body.substr(0, 200);
    EXPECT_TRUE(is_json_error(r)) << f.name << ": " << r->body.substr(0, 200);
  }
  // Fields: no picture, a format charanim does not export, a config naming a server file, a
  // memory budget over the machine's.
  httplib::MultipartFormDataItems none = {{"format", "gif", "", ""}};
  for (const auto& items : {none, upload(good, "good.png", "", "bmp"),
                            upload(good, "good.png", R"({"flow_out": "/tmp/x.flo"})"),
                            upload(good, "good.png", R"({"memory": {"max_mb": 1000000000}})")}) {
    auto r = client().Post("/api/animate", items);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << r->body;
    EXPECT_TRUE(is_json_error(r)) << r->body;
  }
  EXPECT_EQ(status_of("/api/health"), 200);
  stop_cleanly();
}

TEST_F(Studio, UploadOverTheLimitIs413) {
  start({"--max-upload", "1"});
  auto r = client().Post("/api/animate", upload(std::string(3u << 20, 'x'), "big.png"));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  EXPECT_TRUE(is_json_error(r)) << r->body;
  stop_cleanly();
}

TEST_F(Studio, TwentyConcurrentUploadsAreEachAnswered200Or503) {
  start();
  const std::string picture = small_picture();
  constexpr int kClients = 20;
  std::vector<int> status(kClients, -1);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      auto r =
          client().Post("/api/animate", upload(picture, "c.png", R"({"schedule": {"frames": 4}})"));
      status[static_cast<std::size_t>(i)] = r ? r->status : 0;
    });
  }
  for (std::thread& t : clients) t.join();
  int ok = 0, busy = 0;
  for (const int s : status) {
    EXPECT_TRUE(s == 200 || s == 503) << "status " << s;
    ok += s == 200;
    busy += s == 503;
  }
  EXPECT_EQ(ok + busy, kClients);
  EXPECT_GE(ok, 1);
  EXPECT_EQ(status_of("/api/health"), 200);
  stop_cleanly();
}

TEST_F(Studio, RefusesAnotherHostAndAnotherOrigin) {
  start();
  auto evil = client().Get("/api/health", {{"Host", "evil.example"}});
  ASSERT_TRUE(evil);
  EXPECT_EQ(evil->status, 403);
  EXPECT_TRUE(is_json_error(evil));
  auto page = client().Get("/", {{"Host", "evil.example:" + std::to_string(port_)}});
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 403);
  auto local = client().Get("/api/health", {{"Host", "localhost:" + std::to_string(port_)}});
  ASSERT_TRUE(local);
  EXPECT_EQ(local->status, 200);
  auto cross = client().Post("/api/animate", {{"Origin", "http://evil.example"}},
                             upload(small_picture(), "c.png"));
  ASSERT_TRUE(cross);
  EXPECT_EQ(cross->status, 403);
  EXPECT_TRUE(is_json_error(cross));
  stop_cleanly();
}

// POST /api/jobs, then its state with the CLI's stage names until it is done, then the result.
TEST_F(Studio, JobsReportStagesAndGiveTheResult) {
  start();
  auto r = client().Post("/api/jobs",
                         upload(small_picture(), "c.png", R"({"schedule": {"frames": 6}})", "gif"));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  const std::string id = json::parse(r->body)["id"];
  std::set<std::string> stages;
  std::string state = "queued";
  for (int i = 0; i < 3000 && (state == "queued" || state == "running"); ++i) {
    auto s = client().Get("/api/jobs/" + id);
    ASSERT_TRUE(s);
    const json j = json::parse(s->body);
    state = j["state"];
    if (!j["stage"].get<std::string>().empty()) stages.insert(j["stage"]);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(state, "done");
  for (const std::string& s : stages) {
    EXPECT_TRUE(s == "extract" || s == "correspond" || s == "fit" || s == "detail" || s == "render")
        << s;
  }
  auto result = client().Get("/api/jobs/" + id + "/result");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 200);
  EXPECT_EQ(result->body.rfind("GIF89a", 0), 0u);
  EXPECT_EQ(status_of("/api/jobs/0123456789abcdef"), 404);
  stop_cleanly();
}

TEST_F(Studio, CancelledJobEnds) {
  start();
  const std::string id = start_long_job();
  ASSERT_FALSE(id.empty());
  auto d = client().Delete("/api/jobs/" + id);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->status, 200);
  auto s = client().Get("/api/jobs/" + id);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->status, 404);
  stop_cleanly();  // the cancelled job's folder is gone too
}

TEST_F(Studio, SigintDuringAJobExitsZeroAndRemovesItsFolder) {
  start();
  const std::string id = start_long_job();
  ASSERT_FALSE(id.empty());
  std::string stage;
  for (int i = 0; i < 2000 && stage != "render"; ++i) {
    auto s = client().Get("/api/jobs/" + id);
    ASSERT_TRUE(s);
    stage = json::parse(s->body)["stage"];
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(stage, "render");
  EXPECT_FALSE(tmp_.files().empty()) << "the job has no temporary folder";
  stop_cleanly();
}

}  // namespace
}  // namespace charanim
