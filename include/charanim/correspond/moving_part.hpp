#pragma once
// The moving part: the region of the character that key pose B mirrors. The
// paper mirrors the head of a comic character and keeps the body; `auto` looks for a face with
// OpenCV's cascade classifiers (frontal and profile faces, from Debian's opencv-data) inside the
// character and grows it to a head region; failing that (a drawn face is no photographed one)
// the silhouette above a clear neck; else the whole character.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "charanim/core/enum_names.hpp"
#include "charanim/core/image.hpp"
#include "charanim/extract/extract.hpp"
#include "charanim/face/landmarks.hpp"

namespace charanim {

enum class PartMode { automatic, whole, rect, mask };
CHARANIM_ENUM_NAMES(PartMode, {PartMode::automatic, "auto"}, {PartMode::whole, "whole"},
                    {PartMode::rect, "rect"}, {PartMode::mask, "mask"});

struct PartOptions {
  PartMode mode = PartMode::automatic;  // auto | whole | x,y,w,h | MASK.png
  cv::Rect rect;                        // for PartMode::rect, in pixels
  cv::Mat mask;                         // for PartMode::mask, CV_8UC1 the picture's size
  std::string cascade_dir = "/usr/share/opencv4/haarcascades";  // opencv-data's cascades
  // No face found: the head is the silhouette above a neck, a row at most this × as wide as the
  // widest rows above and below it (0 = never; a drawn face is no photographed one)
  double neck_ratio = 0.3;
  std::optional<std::string> validate() const;
};

// Parses a --part value: "auto", "whole", "x,y,w,h", or else a mask file path (loaded later).
// Throws Error(usage) for a malformed rectangle.
PartOptions parse_part(const std::string& value);

// How `auto` found the head: dlib's face landmarks, OpenCV's cascades, the silhouette's neck, or
// not at all (the whole character moves; also the value for a part the user gave).
enum class PartDetector { none, dlib, cascade, silhouette };
CHARANIM_ENUM_NAMES(PartDetector, {PartDetector::none, "none"}, {PartDetector::dlib, "dlib"},
                    {PartDetector::cascade, "cascade"}, {PartDetector::silhouette, "silhouette"});

struct MovingPart {
  cv::Mat mask;        // CV_8UC1, 255 inside the part, soft at its edge, 0 outside
  cv::Rect box;        // bounding box of the part; mirroring is about its vertical centre line
  std::string kind;    // "head", "whole", "rect" or "mask"
  std::string reason;  // why this part was chosen (for the report)
  PartDetector detector = PartDetector::none;  // how `auto` found the head
  std::optional<Face> face;     // the face the head was grown from (dlib: with its 68 landmarks)
  std::optional<double> axis;   // the mirror axis x the part fixes itself (a face: its jaw's
                                // midline); nullopt = the best axis of symmetry is searched
};

// Chooses the part for `image` with character `matte`. Throws Error(usage) for a rectangle or
// mask that does not overlap the character.
MovingPart choose_moving_part(const Image& image, const Matte& matte, const PartOptions& options);

}  // namespace charanim
