#include "charanim/extract/extract.hpp"

#include <cmath>
#include <filesystem>
#include <string>
#include <tuple>
#include <utility>

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/extract/overlay.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

double iou(const cv::Mat& a, const cv::Mat& b) {
  const cv::Mat pa = a >= 128, pb = b >= 128;
  const double inter = cv::countNonZero(pa & pb), uni = cv::countNonZero(pa | pb);
  return uni > 0 ? inter / uni : 0;
}

TEST(Extract, SyntheticCharacterOnTexturedBackground) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = extract_character(Image{c.bgr, cv::Mat()});
  EXPECT_EQ(m.alpha.size(), c.bgr.size());
  EXPECT_GE(iou(m.alpha, c.mask), 0.95);
  EXPECT_EQ(m.source, "level-set-grabcut");
}

TEST(Extract, RegionsAreFilledInsideTheCharacterOnly) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = extract_character(Image{c.bgr, cv::Mat()});
  ASSERT_EQ(m.regions.type(), CV_32SC1);
  ASSERT_EQ(m.regions.size(), c.bgr.size());
  EXPECT_EQ(cv::countNonZero((m.regions != 0) & (m.alpha < 128)), 0);
  // The two-tone figure is more than one region.
  double hi = 0;
  cv::minMaxLoc(m.regions, nullptr, &hi);
  EXPECT_GT(cv::countNonZero(m.regions > 0), 0.8 * cv::countNonZero(m.alpha >= 128));
  std::vector<int> labels;
  for (int y = 0; y < m.regions.rows; ++y)
    for (int x = 0; x < m.regions.cols; ++x)
      if (int l = m.regions.at<int>(y, x); l > 0 && std::find(labels.begin(), labels.end(), l) == labels.end())
        labels.push_back(l);
  EXPECT_GE(labels.size(), 2u);
}

// A flat disk on a flat background: one split gives its two phases; deeper splitting finds
// little more to split (the disk's blurred rim at most), so the summary, which counts the phases
// that hold pixels, stays below the most the depth allows.
TEST(Extract, SummaryCountsThePhasesUsed) {
  cv::Mat bgr(120, 160, CV_8UC3, cv::Scalar(200, 180, 150));
  cv::circle(bgr, {80, 60}, 30, cv::Scalar(30, 40, 190), cv::FILLED);
  for (const int depth : {1, 2, 3}) {
    ExtractOptions o;
    o.split_depth = depth;
    const Matte m = extract_character(Image{bgr, cv::Mat()}, o);
    if (depth == 1) EXPECT_EQ(m.summary.phases, 2);
    else EXPECT_LE(m.summary.phases, 3) << "depth " << depth;
  }
  // The synthetic character on its textured background needs more, within the depth's limit.
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = extract_character(Image{c.bgr, cv::Mat()});
  EXPECT_GT(m.summary.phases, 2);
  EXPECT_LE(m.summary.phases, 4);
  EXPECT_GE(m.summary.regions, m.summary.character_regions);
  EXPECT_GT(m.summary.character_regions, 0);
}

TEST(Extract, LargerPictureOfTheSameCharacter) {
  const test::SyntheticCharacter c = test::make_synthetic_character({720, 600});
  const Matte m = extract_character(Image{c.bgr, cv::Mat()});
  EXPECT_GE(iou(m.alpha, c.mask), 0.95);
  // The edge is soft: some pixels are neither 0 nor 255, and only near the boundary.
  EXPECT_GT(cv::countNonZero((m.alpha > 0) & (m.alpha < 255)), 0);
}

TEST(Extract, UserRectangleSeedsTheStage) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  std::vector<cv::Point> pts;
  cv::findNonZero(c.mask, pts);
  const cv::Rect truth = cv::boundingRect(pts);
  ExtractOptions o;
  o.hint_rect = cv::Rect(truth.x - 4, truth.y - 4, truth.width + 8, truth.height + 8);
  const Matte m = extract_character(Image{c.bgr, cv::Mat()}, o);
  EXPECT_EQ(m.source, "user-rect");
  EXPECT_GE(iou(m.alpha, c.mask), 0.9);
  EXPECT_TRUE((m.box & *o.hint_rect) == m.box);
}

TEST(Extract, UserMaskSeedsTheStage) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ExtractOptions o;
  cv::dilate(c.mask, o.hint_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  const Matte m = extract_character(Image{c.bgr, cv::Mat()}, o);
  EXPECT_EQ(m.source, "user-mask");
  EXPECT_GE(iou(m.alpha, c.mask), 0.9);
}

TEST(Extract, HintsThatDoNotFitAreInputErrors) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ExtractOptions o;
  o.hint_mask = cv::Mat(10, 10, CV_8U, cv::Scalar(255));
  try {
    extract_character(Image{c.bgr, cv::Mat()}, o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input);
  }
  ExtractOptions r;
  r.hint_rect = cv::Rect(5000, 5000, 10, 10);
  try {
    extract_character(Image{c.bgr, cv::Mat()}, r);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input);
  }
}

TEST(Extract, ParseRect) {
  EXPECT_EQ(parse_rect("1,2,30,40"), cv::Rect(1, 2, 30, 40));
  EXPECT_THROW(parse_rect("1,2,30"), Error);
  EXPECT_THROW(parse_rect("1,2,0,4"), Error);
  EXPECT_THROW(parse_rect("1,2,3,4,5"), Error);
  EXPECT_THROW(parse_rect("a,b,c,d"), Error);
}

TEST(Extract, AlphaChannelPassesThroughUnchanged) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  cv::Mat soft;
  cv::GaussianBlur(c.mask, soft, {5, 5}, 0);
  const Matte m = extract_character(Image{c.bgr, soft});
  EXPECT_EQ(cv::norm(m.alpha, soft, cv::NORM_INF), 0);
  EXPECT_EQ(m.source, "alpha-channel");
}

TEST(Extract, UniformPictureHasNothingToAnimate) {
  cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(200, 180, 160));
  try {
    extract_character(Image{flat, cv::Mat()});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::nothing_to_animate);
  }
}

TEST(Extract, FullyTransparentPictureHasNothingToAnimate) {
  cv::Mat bgr(50, 50, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat alpha(50, 50, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(extract_character(Image{bgr, alpha}), Error);
}

TEST(Extract, Deterministic) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte a = extract_character(Image{c.bgr, cv::Mat()});
  const Matte b = extract_character(Image{c.bgr, cv::Mat()});
  EXPECT_EQ(cv::norm(a.alpha, b.alpha, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(a.regions, b.regions, cv::NORM_INF), 0);
}

// The drawn cartoon (examples/*.mvg, drawn at build time): flat colours and dark outlines on a
// sky, hills and grass, eye whites as light as the sky. Its character layer's alpha is the truth.
TEST(Extract, DrawnCartoonIsFoundWhole) {
  const cv::Mat picture = cv::imread(CHARANIM_CARTOON_PICTURE, cv::IMREAD_COLOR);
  const cv::Mat layer = cv::imread(CHARANIM_CARTOON_LAYER, cv::IMREAD_UNCHANGED);
  if (picture.empty() || layer.empty() || layer.channels() != 4) {
    GTEST_SKIP() << "the drawn cartoon was not built (ImageMagick's convert missing)";
  }
  cv::Mat truth;
  cv::extractChannel(layer, truth, 3);
  // Small holes are filled by default: the eye whites, as light as the sky, are inside.
  const Matte m = extract_character(Image{picture, cv::Mat()});
  EXPECT_GE(iou(m.alpha, truth), 0.98);
  EXPECT_GE(m.alpha.at<std::uint8_t>(184, 225), 128);
  EXPECT_GE(m.alpha.at<std::uint8_t>(184, 269), 128);
  // Without it they are holes, and the rest is found as well.
  ExtractOptions open;
  open.grabcut.hole_fraction = 0;
  const Matte holes = extract_character(Image{picture, cv::Mat()}, open);
  EXPECT_GE(iou(holes.alpha, truth), 0.96);
  EXPECT_LT(holes.alpha.at<std::uint8_t>(184, 225), 128);
  EXPECT_LT(holes.alpha.at<std::uint8_t>(184, 269), 128);
}

// A test picture and its true mask (`name` without extension, `ext` the picture's).
struct Truth {
  cv::Mat picture, mask;
};
Truth load_truth(const std::filesystem::path& data, const std::string& name,
                 const std::string& ext) {
  Truth t{cv::imread((data / (name + ext)).string(), cv::IMREAD_COLOR),
          cv::imread((data / (name + ".mask.png")).string(), cv::IMREAD_GRAYSCALE)};
  EXPECT_FALSE(t.picture.empty()) << name;
  EXPECT_FALSE(t.mask.empty()) << name;
  return t;
}

// Real pictures where the box choice decides. A cartoon pasted in front of a
// lit rock face: the regions take the rock in with the man. The box choice keeps a matte of him
// alone, because the rock's colours, neither the frame's nor his and mostly away from him, are
// not counted as his missing half (0.29 when they were).
TEST(Extract, PastedCartoonIsFoundWithoutTheRockBehindIt) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const Truth t = load_truth(data, "composites/composite_openclipart_man_01", ".jpg");
  ASSERT_FALSE(t.picture.empty() || t.mask.empty());
  const Matte m = extract_character(Image{t.picture, cv::Mat()});
  EXPECT_GE(iou(m.alpha, t.mask), 0.7);
}

// A cartoon dancer in front of a lit rock face, distinct in colour from the dark sky and grass
// of the frame: the colour regions and the centred boxes take the rock in with her; an edge-box
// proposal holds her alone and wins the box choice. Without proposals the rock is kept.
TEST(Extract, EdgeBoxProposalLeavesTheLitRockOut) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const Truth t = load_truth(data, "composites/composite_tuxpaint_woman_dancing", ".jpg");
  ASSERT_FALSE(t.picture.empty() || t.mask.empty());
  const Matte m = extract_character(Image{t.picture, cv::Mat()});
  EXPECT_EQ(m.summary.box_from, "edge-box");
  EXPECT_EQ(m.summary.box_candidates, 6);
  EXPECT_GE(iou(m.alpha, t.mask), 0.85);
  ExtractOptions without;
  without.proposals.count = 0;
  const Matte rock = extract_character(Image{t.picture, cv::Mat()}, without);
  EXPECT_NE(rock.summary.box_from, "edge-box");
  EXPECT_EQ(rock.summary.box_candidates, 4);
  EXPECT_LT(iou(rock.alpha, t.mask), 0.6);
}

// A cartoon before a lit rock face: his proposal scores a little above the 3 % box (by more
// than the proposals' margin), which takes the rock in with him.
TEST(Extract, AProposalAheadByMoreThanItsMarginWins) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const Truth t =
      load_truth(data, "composites/composite_openclipart_cartoon_squirrel_mike_sm1", ".jpg");
  ASSERT_FALSE(t.picture.empty() || t.mask.empty());
  const Matte m = extract_character(Image{t.picture, cv::Mat()});
  EXPECT_EQ(m.summary.box_from, "edge-box");
  EXPECT_GE(iou(m.alpha, t.mask), 0.9);
  ExtractOptions without;
  without.proposals.count = 0;
  const Matte rock = extract_character(Image{t.picture, cv::Mat()}, without);
  EXPECT_EQ(rock.summary.box_from, "centred");
  EXPECT_LT(iou(rock.alpha, t.mask), 0.6);
}

// A scarecrow on a plain wall: his hat and face, in colours of their own, are a few pixels
// above his collar. The regions' box leaves them out; the colours left out next to the matte
// count as his missing part, so a box that holds the head wins (0.77 when they did not).
TEST(Extract, AHeadInColoursOfItsOwnIsKept) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const Truth t = load_truth(data, "twopose/tuxpaint_scarecrow.A", ".png");
  ASSERT_FALSE(t.picture.empty() || t.mask.empty());
  const Matte m = extract_character(Image{t.picture, cv::Mat()});
  EXPECT_GE(iou(m.alpha, t.mask), 0.93);
  EXPECT_GE(m.alpha.at<std::uint8_t>(100, 270), 128) << "his face";
}

// The box choice's quick passes run side by side with the regions being found; each starts from
// the seed, so one thread gives the matte two give. Three pictures: one where a frame box wins,
// one where the strict regions' box (scored after the regions) wins, one where a proposal wins.
TEST(Extract, TheMatteDoesNotDependOnTheNumberOfThreads) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const int threads = cv::getNumThreads();
  for (const auto& [name, ext, from] :
       {std::tuple<std::string, std::string, std::string>{
            "composites/composite_openclipart_man_01", ".jpg", ""},
        {"masks/grabcut_376043", ".jpg", "strict-regions"},
        {"composites/composite_tuxpaint_woman_dancing", ".jpg", "edge-box"}}) {
    const Truth t = load_truth(data, name, ext);
    ASSERT_FALSE(t.picture.empty());
    cv::setNumThreads(1);
    const Matte serial = extract_character(Image{t.picture, cv::Mat()});
    cv::setNumThreads(2);
    const Matte parallel = extract_character(Image{t.picture, cv::Mat()});
    EXPECT_EQ(cv::norm(serial.alpha, parallel.alpha, cv::NORM_INF), 0) << name;
    EXPECT_EQ(parallel.summary.box_from, serial.summary.box_from) << name;
    if (!from.empty()) EXPECT_EQ(serial.summary.box_from, from) << name;
  }
  cv::setNumThreads(threads);
}

TEST(Extract, OverlayHasThePicturesSize) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Image image{c.bgr, cv::Mat()};
  const Matte m = extract_character(image);
  const cv::Mat o = extraction_overlay(image, m);
  EXPECT_EQ(o.size(), c.bgr.size());
  EXPECT_EQ(o.type(), CV_8UC3);
  EXPECT_GT(cv::norm(o, c.bgr, cv::NORM_L1), 0);
}

TEST(ExtractCli, WritesMatteOverlayAndReport) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  test::ScratchDir dir;
  cv::imwrite((dir / "in.png").string(), c.bgr);
  const auto r = test::run_cli({"extract", (dir / "in.png").string(), "-o", (dir / "matte.png").string(),
                                "--overlay", (dir / "overlay.png").string(), "--report",
                                (dir / "r.json").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat matte = cv::imread((dir / "matte.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(matte.type(), CV_8UC1);
  EXPECT_GE(iou(matte, c.mask), 0.95);
  EXPECT_EQ(dir.files(), (std::vector<std::string>{"in.png", "matte.png", "overlay.png", "r.json"}));
}

TEST(ExtractCli, UniformPictureExitsWith4) {
  test::ScratchDir dir;
  cv::imwrite((dir / "flat.png").string(), cv::Mat(90, 120, CV_8UC3, cv::Scalar(40, 90, 200)));
  const auto r = test::run_cli({"extract", (dir / "flat.png").string(), "-o", (dir / "m.png").string()});
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("blank"), std::string::npos) << r.err;
  EXPECT_EQ(dir.files(), std::vector<std::string>{"flat.png"});
}

TEST(ExtractCli, BadHintsExitWithOneLine) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  test::ScratchDir dir;
  cv::imwrite((dir / "in.png").string(), c.bgr);
  cv::imwrite((dir / "small.png").string(), cv::Mat(10, 10, CV_8U, cv::Scalar(255)));
  const std::string in = (dir / "in.png").string(), out = (dir / "m.png").string();
  auto bad_rect = test::run_cli({"extract", in, "-o", out, "--rect", "1,2,3"});
  EXPECT_EQ(bad_rect.exit_code, 2);
  EXPECT_EQ(test::count_lines(bad_rect.err), 1) << bad_rect.err;
  auto wrong_size = test::run_cli({"extract", in, "-o", out, "--mask", (dir / "small.png").string()});
  EXPECT_EQ(wrong_size.exit_code, 3);
  EXPECT_EQ(test::count_lines(wrong_size.err), 1) << wrong_size.err;
  auto missing = test::run_cli({"extract", in, "-o", out, "--mask", (dir / "none.png").string()});
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace charanim

namespace charanim {
namespace {

// A person whose face is in the background's own colours: a red body under a grey head on a
// grey ground. Nothing but the face tells the head from the ground.
cv::Mat person_with_a_hidden_face() {
  cv::Mat bgr(320, 240, CV_8UC3);
  cv::randu(bgr, cv::Scalar(95, 95, 95), cv::Scalar(110, 110, 110));
  cv::Mat body(bgr(cv::Rect(70, 150, 100, 170)));
  cv::randu(body, cv::Scalar(30, 30, 180), cv::Scalar(50, 50, 210));
  cv::Mat neck(bgr(cv::Rect(110, 118, 20, 32)));
  cv::randu(neck, cv::Scalar(30, 30, 180), cv::Scalar(50, 50, 210));
  return bgr;
}

TEST(Extract, AFaceFoundInThePictureIsTheCharacters) {
  const cv::Mat bgr = person_with_a_hidden_face();
  const Matte without = extract_character(Image{bgr, cv::Mat()});
  ASSERT_LT(without.alpha.at<std::uint8_t>(100, 120), 128) << "the grey face alone is ground";
  int asked = 0;
  const Matte with = extract_character(Image{bgr, cv::Mat()}, {}, [&] {
    ++asked;
    return std::vector<cv::Rect2d>{cv::Rect2d(95, 70, 50, 60)};
  });
  EXPECT_EQ(asked, 1);
  EXPECT_GE(with.alpha.at<std::uint8_t>(100, 120), 128) << "the face's core is the character";
  EXPECT_GE(with.alpha.at<std::uint8_t>(250, 120), 128) << "and so is the body";
  bool tried = false;
  for (const BoxCandidate& c : with.summary.candidates) {
    tried = tried || c.kind == "face";
    // Every box left in the choice holds the face's core.
    if (std::isfinite(c.score)) EXPECT_EQ(c.box & cv::Rect(110, 80, 20, 40), cv::Rect(110, 80, 20, 40)) << c.kind;
  }
  EXPECT_TRUE(tried) << "the person's box grown from the face was a candidate";
}

TEST(Extract, NoFaceLeavesTheExtractionAsItIs) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte plain = extract_character(Image{c.bgr, cv::Mat()});
  const Matte none = extract_character(Image{c.bgr, cv::Mat()}, {},
                                       [] { return std::vector<cv::Rect2d>{}; });
  EXPECT_EQ(cv::norm(plain.alpha, none.alpha, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace charanim
