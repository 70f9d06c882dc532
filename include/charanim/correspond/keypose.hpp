#pragma once
// Key poses (paper §5, §6). Key pose A is the extracted character. Key pose B is, by default, A
// with the moving part mirrored about that part's vertical centre line, the rest unchanged (the
// paper mirrors the head of a comic character and keeps its body); or a second picture of the
// character; or A deformed by user handles.

#include <optional>

#include <opencv2/core.hpp>

#include "charanim/core/image.hpp"
#include "charanim/correspond/moving_part.hpp"
#include "charanim/extract/extract.hpp"

namespace charanim {

// One key pose as a layer the size of the picture.
struct KeyPose {
  cv::Mat bgr;    // CV_8UC3 colour (meaningful where alpha > 0)
  cv::Mat alpha;  // CV_8UC1 coverage
};

enum class KeyPoseKind { mirror, second_picture, handles };

struct KeyPoses {
  KeyPose a;
  KeyPose b;
  MovingPart part;                       // what moves (the whole character for two pictures)
  KeyPoseKind kind = KeyPoseKind::mirror;
  // The face of each pose with its 68 landmarks, when one was read: for mirror poses B's is A's
  // mirrored with the left–right label permutation (mirrored_landmarks), for two pictures each
  // picture's own. Landmark k of A corresponds to landmark k of B.
  std::optional<Face> face_a, face_b;
};

// B = A with the part mirrored about its axis (part.axis when the part fixes one, else the
// centre line of symmetric_mirror_box(); the box centred on it becomes the returned part's box),
// x ↦ 2·axis − x. A head replaces A's own: where A's head was and the mirrored head is not, B is
// transparent (the background plate shows, not the head twice), and in the soft edge outside
// the head (the neck under the jaw) the mirror and A blend at full coverage. A rectangle or mask
// part is laid over A instead: where it does not cover what the part covered, B keeps A's own
// pixels (B's coverage is never less than A's). For the whole character B is the plain mirror
// inside the box.
KeyPoses make_mirror_poses(const Image& image, const Matte& matte, const MovingPart& part);

// A from the first picture and its matte, B from the second picture and its matte (same size).
KeyPoses make_two_picture_poses(const Image& a, const Matte& matte_a, const Image& b,
                                const Matte& matte_b);

// The box, as tall as `box`, whose vertical centre line is the best mirror axis of the
// premultiplied picture (bgr weighted by `coverage`) within the middle half of `box`: the axis
// whose mirror overlays the part best (least mean absolute difference). It covers `box` where the
// picture's edges allow it. make_mirror_poses() mirrors inside it.
cv::Rect symmetric_mirror_box(const cv::Mat& bgr, const cv::Mat& coverage, const cv::Rect& box);

// The box as tall as `box`, centred on the vertical line x = axis, that covers `box` where a
// picture `width` pixels wide allows it (`box` itself when no such box exists).
cv::Rect mirror_box_about(double axis, const cv::Rect& box, int width);

// The mirror of a point about `box`'s vertical centre line.
inline double mirror_x(double x, const cv::Rect& box) { return 2.0 * box.x + box.width - 1.0 - x; }

}  // namespace charanim
