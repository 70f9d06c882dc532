#include "charanim/extract/grabcut_refine.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/image.hpp"
#include "charanim/extract/extract.hpp"
#include "charanim/extract/grabcut_solve.hpp"
#include "charanim/io/image_io.hpp"

namespace charanim {
namespace {

// A head (disc) parted from a body (box) by a gap, a far-off blob, and a speck beside the body.
cv::Mat split_character() {
  cv::Mat m(200, 200, CV_8U, cv::Scalar(0));
  cv::circle(m, {100, 50}, 30, cv::Scalar(255), cv::FILLED);        // head, ~2,800 px
  cv::rectangle(m, {70, 86}, {130, 180}, cv::Scalar(255), cv::FILLED);  // body, 5,795 px, 5 px below
  cv::rectangle(m, {180, 10}, {195, 40}, cv::Scalar(255), cv::FILLED);  // far-off blob, 50 px away
  cv::rectangle(m, {134, 120}, {136, 122}, cv::Scalar(255), cv::FILLED);  // speck, 9 px
  return m;
}

TEST(GrabCutPieces, NearbyLargePiecesJoinTheLargest) {
  const cv::Mat m = split_character();
  const cv::Mat kept = character_pieces(m, 0.1, 0.04);  // gap 8 px
  EXPECT_EQ(kept.at<std::uint8_t>(50, 100), 255);   // head
  EXPECT_EQ(kept.at<std::uint8_t>(150, 100), 255);  // body
  EXPECT_EQ(kept.at<std::uint8_t>(25, 187), 0);     // far-off blob
  EXPECT_EQ(kept.at<std::uint8_t>(121, 135), 0);    // speck: below piece_fraction
}

TEST(GrabCutPieces, FractionOneKeepsOnlyTheLargest) {
  const cv::Mat kept = character_pieces(split_character(), 1.0, 0.04);
  EXPECT_EQ(kept.at<std::uint8_t>(50, 100), 0);
  EXPECT_EQ(kept.at<std::uint8_t>(150, 100), 255);
}

TEST(GrabCutPieces, APieceJoinsThroughAnother) {
  cv::Mat m(100, 300, CV_8U, cv::Scalar(0));
  cv::rectangle(m, {0, 20}, {99, 80}, cv::Scalar(255), cv::FILLED);     // largest
  cv::rectangle(m, {105, 30}, {150, 70}, cv::Scalar(255), cv::FILLED);  // near the largest
  cv::rectangle(m, {156, 30}, {200, 70}, cv::Scalar(255), cv::FILLED);  // near the second only
  const cv::Mat kept = character_pieces(m, 0.1, 0.03);               // gap 9 px
  EXPECT_EQ(kept.at<std::uint8_t>(50, 180), 255);
}

TEST(GrabCutPieces, EmptyMaskIsNothingToAnimate) {
  try {
    (void)character_pieces(cv::Mat(50, 50, CV_8U, cv::Scalar(0)), 0.1, 0.04);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::nothing_to_animate);
  }
}

TEST(GrabCutHoles, SmallEnclosedHolesAreFilledLargeOnesAndOpenGapsStay) {
  cv::Mat m(200, 200, CV_8U, cv::Scalar(0));
  cv::rectangle(m, {20, 20}, {180, 180}, cv::Scalar(255), cv::FILLED);  // 25,921 px
  cv::circle(m, {60, 60}, 8, cv::Scalar(0), cv::FILLED);                // eye: ~200 px, filled
  cv::rectangle(m, {90, 90}, {150, 150}, cv::Scalar(0), cv::FILLED);   // 3,721 px: > 2 %, stays
  cv::rectangle(m, {0, 170}, {100, 175}, cv::Scalar(0), cv::FILLED);   // notch open to the frame
  const cv::Mat out = without_small_holes(m, 0.02);
  EXPECT_EQ(out.at<std::uint8_t>(60, 60), 255);
  EXPECT_EQ(out.at<std::uint8_t>(120, 120), 0);
  EXPECT_EQ(out.at<std::uint8_t>(172, 50), 0);
  EXPECT_EQ(cv::countNonZero(without_small_holes(m, 0.0) != m), 0);
}

// A red and a blue disk side by side on a grey, lightly noisy ground, both inside one box.
cv::Mat two_disks(cv::Mat* red, cv::Mat* blue) {
  cv::Mat bgr(160, 240, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat noise(bgr.size(), CV_8UC3);
  cv::RNG rng(11);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 24);
  bgr += noise;
  red->create(bgr.size(), CV_8U);
  blue->create(bgr.size(), CV_8U);
  red->setTo(0);
  blue->setTo(0);
  cv::circle(*red, {80, 80}, 34, cv::Scalar(255), cv::FILLED);
  cv::circle(*blue, {150, 80}, 34, cv::Scalar(255), cv::FILLED);
  bgr.setTo(cv::Scalar(40, 40, 220), *red);
  bgr.setTo(cv::Scalar(220, 60, 40), *blue);
  return bgr;
}

double iou(const cv::Mat& a, const cv::Mat& b) {
  return static_cast<double>(cv::countNonZero(a & b)) / cv::countNonZero(a | b);
}

TEST(GrabCutRefine, ACoarseCharacterStartsTheConstrainedPass) {
  cv::Mat red, blue;
  GrabCutInput in;
  in.bgr = two_disks(&red, &blue);
  in.box = cv::Rect(30, 30, 180, 100);
  const GrabCutRefineOptions o;
  // From the bare box both disks are the character (two pieces 2 px apart); given the red disk
  // found at half size, the constrained pass starts from it, its colour model is red and the
  // blue disk is background.
  const cv::Mat from_box = grabcut_refine(in, o);
  EXPECT_GT(cv::countNonZero(from_box & blue), 0.9 * cv::countNonZero(blue));
  cv::Mat half;
  cv::resize(red, half, {120, 80}, 0, 0, cv::INTER_AREA);
  in.coarse_fg = half >= 128;
  const cv::Mat from_coarse = grabcut_refine(in, o);
  EXPECT_GT(iou(from_coarse, red), 0.95);
  EXPECT_EQ(cv::countNonZero(from_coarse & blue), 0);
  // A coarse result that is a speck (under 5% of the box) is not trusted: the first pass runs,
  // as with no coarse result at all.
  in.coarse_fg = cv::Mat(half.size(), CV_8U, cv::Scalar(0));
  cv::circle(in.coarse_fg, {40, 40}, 3, cv::Scalar(255), cv::FILLED);
  const cv::Mat speck = grabcut_refine(in, o);
  in.coarse_fg.release();
  EXPECT_EQ(cv::countNonZero(speck != grabcut_refine(in, o)), 0);
}

// A character (a red disc with a thin arm, 3 px wide) on a noisy green-grey background; the
// matte solved at a quarter of the size is blocky and has lost the arm.
TEST(GrabCutBand, TheFullSizeBandTakesBackWhatTheSmallCopyLost) {
  cv::Mat bgr(240, 320, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(bgr, cv::RNG::UNIFORM, cv::Scalar(60, 90, 60), cv::Scalar(110, 140, 110));
  cv::Mat truth(bgr.size(), CV_8U, cv::Scalar(0));
  cv::circle(truth, {160, 120}, 70, cv::Scalar(255), cv::FILLED);
  cv::rectangle(truth, {229, 118}, {238, 120}, cv::Scalar(255), cv::FILLED);  // the arm, 10 x 3 px
  bgr.setTo(cv::Scalar(40, 40, 200), truth);
  cv::Mat quarter;
  cv::resize(truth, quarter, {80, 60}, 0, 0, cv::INTER_AREA);
  cv::Mat coarse;
  cv::resize(quarter >= 128, coarse, truth.size(), 0, 0, cv::INTER_NEAREST);
  cv::Mat arm(truth.size(), CV_8U, cv::Scalar(0));
  cv::rectangle(arm, {231, 118}, {238, 120}, cv::Scalar(255),
                cv::FILLED);  // the arm beyond the disc
  ASSERT_LT(cv::countNonZero(coarse & arm), 0.5 * cv::countNonZero(arm))
      << "the small copy lost it";
  GrabCutRefineOptions o;
  o.band = 0.03;  // 10 px either side
  const cv::Mat fine = band_refine(bgr, coarse, o);
  EXPECT_LT(iou(coarse, truth), 0.985);
  EXPECT_GT(iou(fine, truth), 0.995);
  EXPECT_GT(cv::countNonZero(fine & arm), 0.9 * cv::countNonZero(arm));
  // Beyond the band nothing changes: a character region far from the coarse boundary stays out.
  cv::Mat far_off = coarse.clone();
  cv::circle(far_off, {160, 120}, 30, cv::Scalar(0), cv::FILLED);  // a hole; its middle is 20 px
                                                                   // beyond the band
  EXPECT_EQ(cv::countNonZero(band_refine(bgr, far_off, o)(cv::Rect(150, 110, 20, 20))), 0);
  // No band: the matte is returned as it is.
  o.band = 0;
  EXPECT_EQ(cv::countNonZero(band_refine(bgr, coarse, o) != coarse), 0);
}

// The band is GrabCut's energy with the labels beyond the band fixed, and its colour models are
// fitted as cv::grabCut fits them on the band's bounding box: cv::grabCut run on that box, with
// definite labels outside the band, must find the same matte, after one iteration and after two.
// The picture (striped_character_on_blocks) has noise, so that the second iteration moves the
// matte.
// An ellipse and a pole in two striped colours on 20-px blocks of six colours (one of them like a
// stripe), with noise; `truth` gets the character.
cv::Mat striped_character_on_blocks(cv::Mat& truth) {
  cv::Mat bgr(300, 400, CV_8UC3);
  cv::RNG rng(11);
  const cv::Scalar palette[6] = {{90, 120, 100}, {40, 160, 60}, {200, 200, 210},
                                 {120, 80, 60},  {60, 60, 200}, {30, 30, 30}};
  for (int y = 0; y < bgr.rows; y += 20)
    for (int x = 0; x < bgr.cols; x += 20)
      cv::rectangle(bgr, {x, y}, {x + 19, y + 19}, palette[rng.uniform(0, 6)], cv::FILLED);
  truth = cv::Mat(bgr.size(), CV_8U, cv::Scalar(0));
  cv::ellipse(truth, {200, 150}, {110, 80}, 20, 0, 360, cv::Scalar(255), cv::FILLED);
  cv::rectangle(truth, {290, 60}, {296, 150}, cv::Scalar(255), cv::FILLED);  // a pole, 7 px
  cv::Mat stripes(bgr.size(), CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y)
    stripes.row(y).setTo((y / 12) % 2 ? cv::Scalar(50, 50, 190) : cv::Scalar(0, 200, 230));
  stripes.copyTo(bgr, truth);
  cv::Mat noise(bgr.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar(128, 128, 128), cv::Scalar(20, 20, 20));
  cv::addWeighted(bgr, 1.0, noise, 1.0, -128, bgr);
  return bgr;
}

TEST(GrabCutBand, SolvesWhatGrabCutOnTheBandsBoxSolves) {
  cv::Mat truth;
  const cv::Mat bgr = striped_character_on_blocks(truth);
  cv::Mat small, coarse;
  cv::resize(truth, small, {100, 75}, 0, 0, cv::INTER_AREA);
  cv::resize(small >= 128, coarse, truth.size(), 0, 0, cv::INTER_NEAREST);
  GrabCutRefineOptions o;
  o.band = 0.03;  // 12 px either side
  o.hole_fraction = 0;
  cv::Mat d_in, d_out;
  cv::distanceTransform(coarse, d_in, cv::DIST_L2, 3);
  cv::distanceTransform(~coarse, d_out, cv::DIST_L2, 3);
  const cv::Mat band = (coarse & (d_in <= 12)) | (~coarse & (d_out <= 12));
  const cv::Rect roi = cv::boundingRect(band);
  // The same band, free for cv::grabCut on its bounding box, every other pixel definite.
  auto grabcut_on_box = [&](int iterations) {
    cv::Mat mask(roi.size(), CV_8U, cv::Scalar(cv::GC_BGD)), bgd, fgd;
    mask.setTo(cv::GC_FGD, coarse(roi));
    mask.setTo(cv::GC_PR_BGD, band(roi) & ~coarse(roi));
    mask.setTo(cv::GC_PR_FGD, band(roi) & coarse(roi));
    cv::theRNG().state = 5;
    cv::grabCut(bgr(roi), mask, cv::Rect(), bgd, fgd, iterations, cv::GC_INIT_WITH_MASK);
    cv::Mat out = coarse.clone();
    out(roi).setTo(0);
    out(roi).setTo(255, (mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD));
    return character_pieces(out);  // as band_refine keeps them
  };
  auto ours = [&](int iterations) {
    o.band_iterations = iterations;
    cv::theRNG().state = 5;  // the k-means from the same state as cv::grabCut's
    return band_refine(bgr, coarse, o, 1);  // start 1: cv::grabCut's k-means on every pixel
  };
  const cv::Mat theirs1 = grabcut_on_box(1), theirs2 = grabcut_on_box(2);
  const cv::Mat ours1 = ours(1), ours2 = ours(2);
  // The second iteration matters here (measured: 252 pixels move).
  ASSERT_GT(cv::countNonZero(theirs1 != theirs2), 100);
  ASSERT_GT(cv::countNonZero(ours1 != coarse), 100);  // and the first moved the coarse matte
  // The same mattes, pixel for pixel (two minimum cuts could part at an exact tie, which noisy
  // colours and double weights make unlikely; a graph carried over from the first iteration to
  // the second, a defect once, parts from cv::grabCut's in 1 pixel here).
  EXPECT_EQ(cv::countNonZero(ours1 != theirs1), 0);
  EXPECT_EQ(cv::countNonZero(ours2 != theirs2), 0);
}

// The band's colour models started from k-means on every 4th pixel of its box (the default)
// instead of every pixel: on a real picture, a matte upsampled from a 320-px copy of its truth,
// the band's cut moves few pixels and the matte is as good.
TEST(GrabCutBand, ASubsampledStartMovesFewOfTheBandsPixels) {
  const std::filesystem::path folder = std::filesystem::path(CHARANIM_SHARED_DATA) / "composites";
  const cv::Mat bgr = read_image(folder / "composite_openclipart_a_happy_boy_01.jpg").bgr;
  const cv::Mat truth =
      cv::imread((folder / "composite_openclipart_a_happy_boy_01.mask.png").string(),
                 cv::IMREAD_GRAYSCALE) >= 128;
  ASSERT_EQ(truth.size(), bgr.size());
  const double s = 320.0 / std::max(bgr.cols, bgr.rows);
  cv::Mat small, coarse;
  cv::resize(truth, small, cv::Size(), s, s, cv::INTER_AREA);
  cv::resize(small >= 128, coarse, truth.size(), 0, 0, cv::INTER_NEAREST);
  GrabCutRefineOptions o;
  ASSERT_EQ(kSubsampledStart, 4);
  auto refined = [&](int step) {
    cv::theRNG().state = 5;
    return band_refine(bgr, coarse, o, step);
  };
  const cv::Mat every = refined(1), fourth = refined(4);
  auto iou = [&](const cv::Mat& m) {
    return cv::countNonZero(m & truth) / static_cast<double>(cv::countNonZero(m | truth));
  };
  const int b = static_cast<int>(std::lround(o.band * std::max(bgr.cols, bgr.rows)));
  const int band_px = cv::countNonZero(near_both_labels(coarse, b));
  const int moved = cv::countNonZero(every != fourth);
  RecordProperty("moved", moved);
  RecordProperty("band_px", band_px);
  RecordProperty("iou", cv::format("%.4f %.4f %.4f", iou(coarse), iou(every), iou(fourth)));
  const int band_moved = cv::countNonZero(every != coarse);
  RecordProperty("band_moved", band_moved);
  EXPECT_GT(moved, 0);  // the subsample is used (measured: 172 pixels)
  EXPECT_LT(moved, 0.01 * band_px);
  EXPECT_LT(moved, 0.25 * band_moved);  // far fewer than the band's cut itself moves
  EXPECT_GT(iou(fourth), iou(every) - 0.002);
}

// cv::grabCut from a box (GC_INIT_WITH_RECT) on `bgr`, `iterations`, k-means from RNG state 5.
cv::Mat cv_grabcut_from_box(const cv::Mat& bgr, const cv::Rect& box, int iterations) {
  cv::Mat mask, bgd, fgd;
  cv::theRNG().state = 5;
  cv::grabCut(bgr, mask, box, bgd, fgd, iterations, cv::GC_INIT_WITH_RECT);
  return mask;
}

// grabcut_solve from the same box and RNG state (with the picture's pair weights shared when
// `pairs` is given).
cv::Mat solved_from_box(const cv::Mat& bgr, const cv::Rect& box, int iterations,
                        const GrabCutPairs* pairs = nullptr, int start_step = 1) {
  cv::Mat mask(bgr.size(), CV_8U, cv::Scalar(cv::GC_BGD));
  mask(box).setTo(cv::GC_PR_FGD);
  cv::theRNG().state = 5;
  grabcut_solve(bgr, mask, iterations, pairs, start_step);
  return mask;
}

// Only the free pixels are nodes and the max-flow goes on from the last iteration's flow and
// trees, but the labels are cv::grabCut's, after one iteration (a fresh solve) and after three
// (two solves on the reused flow), on a scene where the later iterations move the labels; and
// so they are with the picture's pair weights computed once and shared (GrabCutPairs).
TEST(GrabCutSolve, LabelsAreCvGrabCutsAfterOneAndAfterThreeIterations) {
  cv::Mat truth;
  const cv::Mat bgr = striped_character_on_blocks(truth);
  const cv::Rect box(70, 40, 260, 220);
  const cv::Mat theirs1 = cv_grabcut_from_box(bgr, box, 1),
                theirs3 = cv_grabcut_from_box(bgr, box, 3);
  ASSERT_GT(cv::countNonZero(theirs1 != theirs3), 100);  // the reused flow has work to do
  EXPECT_EQ(cv::countNonZero(solved_from_box(bgr, box, 1) != theirs1), 0);
  EXPECT_EQ(cv::countNonZero(solved_from_box(bgr, box, 3) != theirs3), 0);
  const GrabCutPairs pairs(bgr);  // as the box choice's passes share them
  EXPECT_EQ(cv::countNonZero(solved_from_box(bgr, box, 1, &pairs) != theirs1), 0);
  EXPECT_EQ(cv::countNonZero(solved_from_box(bgr, box, 3, &pairs) != theirs3), 0);
}

// The same on real pictures at the box choice's size (200 px, the 3 % box, 3 iterations):
// a painted sprite and a cartoon pasted on photos (JPEG), with the
// pair weights computed in the pass and shared.
TEST(GrabCutSolve, LabelsAreCvGrabCutsOnRealPictures) {
  const std::filesystem::path folder = std::filesystem::path(CHARANIM_SHARED_DATA) / "composites";
  for (const char* name :
       {"composite_wesnoth_monsters_yeti.jpg", "composite_tuxpaint_zebra2.jpg"}) {
    SCOPED_TRACE(name);
    const cv::Mat full = read_image(folder / name).bgr;
    const double s = 200.0 / std::max(full.cols, full.rows);
    cv::Mat bgr;
    cv::resize(full, bgr, cv::Size(), s, s, cv::INTER_AREA);
    const int mx = static_cast<int>(std::lround(0.03 * bgr.cols));
    const int my = static_cast<int>(std::lround(0.03 * bgr.rows));
    const cv::Rect box(mx, my, bgr.cols - 2 * mx, bgr.rows - 2 * my);
    const cv::Mat theirs = cv_grabcut_from_box(bgr, box, 3);
    ASSERT_GT(cv::countNonZero(theirs == cv::GC_PR_FGD), 0.05 * box.area());
    EXPECT_EQ(cv::countNonZero(solved_from_box(bgr, box, 3) != theirs), 0);
    const GrabCutPairs pairs(bgr);
    EXPECT_EQ(cv::countNonZero(solved_from_box(bgr, box, 3, &pairs) != theirs), 0);
  }
}

// The k-means start on every 4th pixel of each label (start_step, the working-size passes'
// default): the labels are no longer cv::grabCut's, but on real pictures at 320 px, three
// iterations from the 15 % box, they stay within a small share of the box.
TEST(GrabCutSolve, ASubsampledStartStaysCloseToCvGrabCut) {
  const std::filesystem::path folder = std::filesystem::path(CHARANIM_SHARED_DATA) / "composites";
  for (const char* name :
       {"composite_wesnoth_monsters_yeti.jpg", "composite_openclipart_a_happy_boy_01.jpg"}) {
    SCOPED_TRACE(name);
    const cv::Mat full = read_image(folder / name).bgr;
    const double s = 320.0 / std::max(full.cols, full.rows);
    cv::Mat bgr;
    cv::resize(full, bgr, cv::Size(), s, s, cv::INTER_AREA);
    const int mx = static_cast<int>(std::lround(0.15 * bgr.cols));
    const int my = static_cast<int>(std::lround(0.15 * bgr.rows));
    const cv::Rect box(mx, my, bgr.cols - 2 * mx, bgr.rows - 2 * my);
    const cv::Mat theirs = cv_grabcut_from_box(bgr, box, 3);
    const cv::Mat fg_theirs = (theirs == cv::GC_PR_FGD) | (theirs == cv::GC_FGD);
    const cv::Mat step4 = solved_from_box(bgr, box, 3, nullptr, 4);
    const cv::Mat fg4 = (step4 == cv::GC_PR_FGD) | (step4 == cv::GC_FGD);
    const int differ = cv::countNonZero(fg4 != fg_theirs);
    RecordProperty(std::string("differ_") + name, differ);
    EXPECT_GT(differ, 0);  // the subsample is used (measured: 13 and 22 pixels)
    EXPECT_LT(differ, 0.005 * box.area());
    EXPECT_GT(cv::countNonZero(fg4), 0.1 * box.area());
  }
}

TEST(GrabCutSolve, ALabelWithNoPixelIsNothingToAnimate) {
  cv::Mat truth;
  const cv::Mat bgr = striped_character_on_blocks(truth);
  cv::Mat mask(bgr.size(), CV_8U, cv::Scalar(cv::GC_PR_FGD));  // no background anywhere
  try {
    grabcut_solve(bgr, mask, 2);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::nothing_to_animate);
  }
}

TEST(GrabCutSolve, WithNoFreePixelTheMaskStays) {
  cv::Mat truth;
  const cv::Mat bgr = striped_character_on_blocks(truth);
  cv::Mat mask(bgr.size(), CV_8U, cv::Scalar(cv::GC_BGD));
  mask.setTo(cv::GC_FGD, truth);
  const cv::Mat before = mask.clone();
  grabcut_solve(bgr, mask, 2);
  EXPECT_EQ(cv::countNonZero(mask != before), 0);
}

TEST(GrabCutRefine, PieceAndHoleOptionsAreValidated) {
  EXPECT_FALSE(GrabCutRefineOptions{}.validate());
  // Each setter alone makes the defaults invalid.
  const std::vector<void (*)(GrabCutRefineOptions&)> bad = {
      [](GrabCutRefineOptions& o) { o.hole_fraction = 0.9; },
      [](GrabCutRefineOptions& o) { o.band = 0.5; },
      [](GrabCutRefineOptions& o) { o.band_iterations = 0; }};
  for (std::size_t i = 0; i < bad.size(); ++i) {
    GrabCutRefineOptions o;
    bad[i](o);
    EXPECT_TRUE(o.validate()) << "setter " << i;
  }
  ExtractOptions e;
  EXPECT_FALSE(e.validate());
  e.choice_size = 0;
  EXPECT_TRUE(e.validate());
}

}  // namespace
}  // namespace charanim
