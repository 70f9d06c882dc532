// Hostile and unusual inputs (tests/support/bad_inputs.hpp) through the CLI: every entry gets its
// documented exit code, one line on stderr naming the file (or the option) and the problem, no
// output file left behind, and an answer within seconds. A table of the runs is printed.
//
// Exit codes (README): 0 ok, 1 internal, 2 usage (options, --config), 3 unreadable or invalid
// input (pictures, --second-pose, --handles, output folder), 4 nothing to animate.

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "support/bad_inputs.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;
using test::CliOptions;
using test::CliResult;
using test::run_cli;

// Every entry answers within this. The sanitizers make the CLI 2–4 times slower, so the same
// runs get three times as long there (the Release build's table shows the real answer times).
#ifdef CHARANIM_SANITIZED
constexpr double kTimeLimitS = 30;
#else
constexpr double kTimeLimitS = 10;
#endif

struct Case {
  std::string entry;              // the table's first column
  std::vector<std::string> args;  // full argument list; "{in}" and "{out}" are replaced
  int exit_code;                  // expected
  std::string named;              // text the stderr line must contain (a file or an option)
  long long file_size_limit = -1; // simulate a full disk (RLIMIT_FSIZE)
};

struct Row {
  std::string entry;
  int exit_code;
  double seconds;
  std::string err;
};

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) {
    s.replace(p, from.size(), to);
  }
  return s;
}

// Files in `folder` and below, hidden temporaries included.
std::vector<std::string> everything_in(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    names.push_back(fs::relative(e.path(), folder).string());
  }
  return names;
}

void empty_folder(const fs::path& folder) {
  for (const auto& e : fs::directory_iterator(folder)) fs::remove_all(e.path());
}

class BadInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    test::write_corpus(in(), test::bad_pictures());
    test::write_corpus(in(), test::bad_json());
    fs::create_directory(out());
  }

  static void TearDownTestSuite() {
    std::printf("\n%-44s | %4s | %6s | %s\n", "entry", "exit", "s", "stderr line");
    std::printf("%s\n", std::string(120, '-').c_str());
    for (const Row& r : rows()) {
      std::string line = r.err;
      while (!line.empty() && line.back() == '\n') line.pop_back();
      std::printf("%-44s | %4d | %6.2f | %s\n", r.entry.c_str(), r.exit_code, r.seconds, line.c_str());
    }
    std::fflush(stdout);
  }

  fs::path in() const { return dir_ / "in"; }
  fs::path out() const { return dir_ / "out"; }

  // Runs one case and checks the contract.
  void check(const Case& c) {
    std::vector<std::string> args;
    for (const std::string& a : c.args) {
      args.push_back(replace_all(replace_all(a, "{in}", in().string()), "{out}", out().string()));
    }
    const std::map<std::string, std::string> before = snapshot(in());
    CliOptions options;
    options.timeout_s = 5 * kTimeLimitS;  // a hang still ends the test
    options.file_size_limit = c.file_size_limit;
    const CliResult r = run_cli(args, options);
    rows().push_back({c.entry, r.exit_code, r.seconds, r.err});
    SCOPED_TRACE(c.entry);
    EXPECT_FALSE(r.timed_out);
    EXPECT_LT(r.seconds, kTimeLimitS);
    EXPECT_EQ(r.exit_code, c.exit_code) << r.err;
    if (c.exit_code == 0) {
      EXPECT_TRUE(r.err.empty()) << r.err;
      EXPECT_FALSE(everything_in(out()).empty()) << "no output written";
    } else {
      EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
      EXPECT_EQ(r.err.rfind("charanim: ", 0), 0u) << r.err;
      const std::string named = replace_all(replace_all(c.named, "{in}", in().string()), "{out}", out().string());
      EXPECT_NE(r.err.find(named), std::string::npos) << "stderr names '" << named << "': " << r.err;
      EXPECT_TRUE(everything_in(out()).empty()) << "left behind: " << everything_in(out()).front();
    }
    EXPECT_EQ(snapshot(in()), before) << "an input file was changed";
    empty_folder(out());
  }

  static std::vector<Row>& rows() {
    static std::vector<Row> all;
    return all;
  }

 private:
  static std::map<std::string, std::string> snapshot(const fs::path& folder) {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::directory_iterator(folder)) {
      if (e.is_regular_file()) m[e.path().filename().string()] = test::slurp(e.path());
    }
    return m;
  }

  test::ScratchDir dir_;
};

// animate INPUT -o OUT.gif with a small frame budget.
std::vector<std::string> animate(const std::string& input, std::vector<std::string> more = {}) {
  std::vector<std::string> a = {"animate", "{in}/" + input, "-o", "{out}/o.gif", "--frames", "4", "-q"};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

TEST_F(BadInputs, PicturesGiveTheirExitCodeInOneLine) {
  // Expected exit code of every picture of the corpus, for animate and for extract.
  const std::map<std::string, int> expected = {
      {"good.png", 0},           {"empty.png", 3},        {"random.bin", 3},
      {"text.png", 3},           {"text.jpg", 3},         {"png_truncated.png", 3},
      {"jpeg_truncated.jpg", 3}, {"png_bad_crc.png", 3},  {"png_bad_zlib.png", 3},
      {"png_bomb.png", 3},       {"jpeg_bomb.jpg", 3},    {"jpeg_corrupt.jpg", 3},
      {"pnm_bomb.ppm", 3},       {"bmp_bomb.bmp", 3},     {"bmp_truncated.bmp", 3},
      {"tiff_truncated.tiff", 3}, {"webp_truncated.webp", 3}, {"ppm_truncated.ppm", 3},
      {"pgm_bad_maxval.pgm", 3}, {"tiny_1x1.png", 4},
      {"thin_1x5000.png", 4},    {"thin_5000x1.png", 4},  {"deep_16bit.png", 0},
      {"grey.png", 0},           {"grey_alpha.png", 0},   {"palette.png", 0},
      {"cmyk.jpg", 0},           {"animated.gif", 3},     {"transparent.png", 4},
      {"uniform.png", 4},        {"all_character.png", 0}, {"opaque_rgba.png", 0},
      {"second_pose_wrong_size.png", 0},
      {"single_frame.gif", 0},   {"heic.heic", 0},        {"avif.avif", 0},
      {"heic_truncated.heic", 3}, {"avif_truncated.avif", 3}, {"heic_bomb.heic", 3},
      {"avif_bomb.avif", 3},     {"jpeg_orientation_6.jpg", 0}, {"jpeg_orientation_9.jpg", 3},
      {"jpeg_icc_corrupt.jpg", 3}};
  for (const test::CorpusFile& f : test::bad_pictures()) {
    ASSERT_TRUE(expected.count(f.name)) << "no expected exit code for corpus entry " << f.name;
    const int code = expected.at(f.name);
    check({f.name, animate(f.name), code, "{in}/" + f.name});
    check({f.name + " (extract)", {"extract", "{in}/" + f.name, "-o", "{out}/m.png", "-q"}, code,
           "{in}/" + f.name});
  }
}

TEST_F(BadInputs, OtherInputFilesNameThemselves) {
  check({"missing.png", animate("missing.png"), 3, "{in}/missing.png"});
  fs::create_directory(in() / "folder.png");
  check({"folder.png (a folder)", animate("folder.png"), 3, "{in}/folder.png"});
  ASSERT_EQ(::mkfifo((in() / "fifo.png").c_str(), 0644), 0);
  check({"fifo.png (a named pipe)", animate("fifo.png"), 3, "{in}/fifo.png"});
  check({"/dev/zero", {"animate", "/dev/zero", "-o", "{out}/o.gif", "-q"}, 3, "/dev/zero"});
  check({"--second-pose of another size", animate("good.png", {"--second-pose", "{in}/second_pose_wrong_size.png"}),
         3, "{in}/second_pose_wrong_size.png"});
  check({"--second-pose text.png", animate("good.png", {"--second-pose", "{in}/text.png"}), 3, "{in}/text.png"});
  check({"--mask text.png", animate("good.png", {"--mask", "{in}/text.png"}), 3, "{in}/text.png"});
  check({"--mask of another size", animate("good.png", {"--mask", "{in}/second_pose_wrong_size.png"}), 3,
         "{in}/good.png"});
  check({"--background text.png", animate("good.png", {"--background", "{in}/text.png"}), 3, "{in}/text.png"});
}

TEST_F(BadInputs, HandlesAndConfigFiles) {
  for (const test::CorpusFile& f : test::bad_json()) {
    const bool handles = f.kind == test::CorpusKind::handles;
    const bool good = f.name.find("_good") != std::string::npos;
    // --handles files are inputs (3); --config files are options (2).
    const int code = good ? 0 : handles ? 3 : 2;
    check({f.name, animate("good.png", {handles ? "--handles" : "--config", "{in}/" + f.name}), code,
           "{in}/" + f.name});
  }
}

TEST_F(BadInputs, OptionValuesNaNNegativeZeroHuge) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"--frames", "0"},           {"--frames", "-5"},         {"--frames", "99999999999"},
      {"--frames", "1e9"},         {"--fps", "nan"},           {"--fps", "inf"},
      {"--fps", "-1"},             {"--fps", "0"},             {"--fps", "1e308"},
      {"--duration", "nan"},       {"--duration", "0"},        {"--duration", "-3"},
      {"--hold", "-1"},            {"--hold", "20"},           {"--quality", "101"},
      {"--quality", "-1"},         {"--dither", "nan"},        {"--max-pixels", "0"},
      {"--max-pixels", "-1"},      {"--max-pixels", "1e20"},   {"--kernels", "-1"},
      {"--kernels", "1000000"},    {"--kernels", "nan"},       {"--rect", "0,0,0,0"},
      {"--rect", "-5,-5,10,10"},   {"--rect", "0,0,99999999999,5"},
      {"--rect", "2147483647,0,2147483647,5"},                  {"--part", "0,0,0,0"},
      {"--part", "2147483647,2147483647,2147483647,2147483647"}, {"--seed", "-1"},
      {"--seed", "99999999999999999999999"},                    {"-j", "0"},
      {"--max-memory", "-1"},      {"--max-memory", "nan"},
      {"--loop", "sideways"},      {"--format", "bmp"},        {"--background", "#12345"}};
  for (const auto& [option, value] : bad) {
    // The option's name without dashes is in the line (CLI11 says "--frames", validate() "frames").
    std::string name = option.substr(option.find_first_not_of('-'));
    if (name == "j") name = "jobs";
    if (name == "rect" || name == "part" || name == "background" || name == "max-pixels" ||
        name == "max-memory") {
      name = value;  // these quote the value
    }
    if (option == "--hold") name = "hold";
    check({option + " " + value, animate("good.png", {option, value}), 2, name});
  }
}

TEST_F(BadInputs, MemoryBudgetRefusesBeforeTheWork) {
  // 1 MiB cannot hold any job: refused once the picture's size is known, naming it.
  check({"--max-memory 1", animate("good.png", {"--max-memory", "1"}), 3, "{in}/good.png"});
}

TEST_F(BadInputs, OutputsThatCannotBeWritten) {
  check({"output folder missing", {"animate", "{in}/good.png", "-o", "{out}/no/such/o.gif", "-q"}, 3,
         "{out}/no/such/o.gif"});
  check({"output equal to the input", {"animate", "{in}/good.png", "-o", "{in}/good.png", "-q"}, 2, "{in}/good.png"});
  check({"output equal to the input (./)", {"animate", "{in}/good.png", "-o", "{in}/./good.png", "-q"}, 2,
         "{in}/./good.png"});
  fs::create_symlink(in() / "good.png", in() / "link.png");
  check({"output a symlink to the input", {"animate", "{in}/good.png", "-o", "{in}/link.png", "-q"}, 2,
         "{in}/link.png"});
  check({"extract output equal to the input", {"extract", "{in}/good.png", "-o", "{in}/good.png", "-q"}, 2,
         "{in}/good.png"});
  check({"extract output folder missing", {"extract", "{in}/good.png", "-o", "{out}/no/m.png", "-q"}, 3,
         "{out}/no/m.png"});
  // Not writable: a read-only folder (root writes anyway, so /sys for root).
  if (::geteuid() != 0) {
    fs::create_directory(out() / "ro");
    ::chmod((out() / "ro").c_str(), 0555);
    check({"output folder not writable", {"animate", "{in}/good.png", "-o", "{out}/ro/o.gif", "-q"}, 3,
           "{out}/ro/o.gif"});
    ::chmod((out() / "ro").c_str(), 0755);
    fs::remove(out() / "ro");
  } else if (fs::is_directory("/sys")) {
    check({"output folder not writable (/sys)",
           {"animate", "{in}/good.png", "-o", "/sys/charanim-bad-input-test.gif", "-q"}, 3,
           "/sys/charanim-bad-input-test.gif"});
    EXPECT_FALSE(fs::exists("/sys/charanim-bad-input-test.gif"));
  }
  // A full disk: every write past 3000 bytes fails (EFBIG), in every format.
  for (const char* ext : {"gif", "webp", "mp4", "png"}) {
    const std::string o = std::string("{out}/o.") + ext;
    check({std::string("disk full (") + ext + ")",
           {"animate", "{in}/good.png", "-o", o, "--frames", "6", "-q"}, 3,
           ext == std::string("png") ? "{out}/o-000.png" : o, 3000});
  }
  check({"disk full (extract)", {"extract", "{in}/good.png", "-o", "{out}/m.png", "--overlay", "{out}/v.png", "-q"},
         3, "{out}/", 600});
}

}  // namespace
}  // namespace charanim
