#include "charanim/io/handles.hpp"

#include <gtest/gtest.h>

#include "charanim/core/error.hpp"

namespace charanim {
namespace {

Face face_with_landmarks() {
  Face face;
  for (int k = 0; k < kFaceLandmarks; ++k)
    face.landmarks[k] = Eigen::Vector2d(10 + k, 20 + k / 2.0);
  return face;
}

// The message of the Error(input) that parsing `text` throws (empty when none is thrown).
std::string input_error(const std::string& text, const std::optional<Face>& face) {
  try {
    parse_handles(text, "h.json", {100, 80}, kMaxHandles, face);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input) << e.what();
    return e.what();
  }
  return "";
}

TEST(Handles, PointHandlesParseAsBefore) {
  const std::vector<Handle> h =
      parse_handles(R"([{"from": [48, 30], "to": [52, 26]}])", "h.json", {100, 80});
  ASSERT_EQ(h.size(), 1u);
  EXPECT_EQ(h[0].from, Eigen::Vector2d(48, 30));
  EXPECT_EQ(h[0].to, Eigen::Vector2d(52, 26));
}

TEST(Handles, ALandmarkHandleStartsAtThatLandmarkOfTheFace) {
  const Face face = face_with_landmarks();
  const std::vector<Handle> h = parse_handles(
      R"([{"landmark": 48, "to": [60, 50]}, {"from": [5, 6], "to": [7, 8]}, {"landmark": 0, "to": [1, 2]}])",
      "h.json", {100, 80}, kMaxHandles, face);
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(h[0].from, face.landmarks[48]);
  EXPECT_EQ(h[0].to, Eigen::Vector2d(60, 50));
  EXPECT_EQ(h[1].from, Eigen::Vector2d(5, 6));
  EXPECT_EQ(h[2].from, face.landmarks[0]);
}

TEST(Handles, ALandmarkHandleNeedsAFaceAndALabelFrom0To67) {
  const std::string handle = R"([{"landmark": 48, "to": [60, 50]}])";
  EXPECT_NE(input_error(handle, std::nullopt).find("handle 1 names landmark 48 but no face"),
            std::string::npos);
  const Face face = face_with_landmarks();
  for (const char* label : {"68", "-1", "4.5", "\"48\"", "null"}) {
    const std::string text = std::string(R"([{"landmark": )") + label + R"(, "to": [60, 50]}])";
    EXPECT_NE(input_error(text, face).find("\"landmark\" must be a whole number from 0 to 67"),
              std::string::npos)
        << label;
  }
  EXPECT_NE(input_error(R"([{"landmark": 3, "from": [1, 1], "to": [2, 2]}])", face)
                .find("one of \"from\" or \"landmark\""),
            std::string::npos);
  EXPECT_NE(input_error(R"([{"to": [2, 2]}])", face).find("one of \"from\" or \"landmark\""),
            std::string::npos);
  // A landmark outside the picture is refused like a point outside it.
  Face far = face;
  far.landmarks[10] = Eigen::Vector2d(500, 20);
  EXPECT_NE(input_error(R"([{"landmark": 10, "to": [2, 2]}])", far)
                .find("\"landmark\" (500, 20) is outside the 100x80 picture"),
            std::string::npos);
}

}  // namespace
}  // namespace charanim
