#pragma once
// The moving part: the region of the character that key pose B mirrors. The
// paper mirrors the head of a comic character and keeps the body. `auto` takes the face that
// dlib's 68 landmarks were read on (face/landmarks.hpp) when one lies on the character, and
// makes the head region of it: the face, the hair and headwear connected to it, cut at the jaw
// and neck (head_region()). Without such a face it looks for one with OpenCV's cascade
// classifiers (frontal and profile faces, from Debian's opencv-data) inside the character and
// grows it to a head region; failing that (a drawn face is no photographed one) the silhouette
// above a clear neck; else the whole character.

#include <optional>
#include <string>
#include <vector>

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
  std::vector<cv::Point> seam;  // a dlib head's cut under the jaw, one point per column, left
                                // to right (empty for any other part)
};

// Chooses the part for `image` with character `matte`. `faces` are dlib's faces of the picture
// (detect_faces(); empty when none was found or the model could not be read): in PartMode::
// automatic the one face_on_character() picks is the head, before the cascades are tried.
// Throws Error(usage) for a rectangle or mask that does not overlap the character.
MovingPart choose_moving_part(const Image& image, const Matte& matte, const PartOptions& options,
                              const std::vector<Face>& faces = {});

// The best-scoring face whose landmarks' centre lies on the character (matte alpha ≥ 128), or
// nullptr: a face elsewhere in the picture (a portrait on the wall) does not move.
const Face* face_on_character(const std::vector<Face>& faces, const Matte& matte);

// The mirror axis of a face: the jaw's midline, the mean over k = 0…7 of (x_k + x_{16−k}) / 2.
// Mirrored about it the face outline lies on itself and the features slide across the face.
double face_axis(const Face& face);

// The head of a face with 68 landmarks, as mirror key pose B moves it.
struct HeadRegion {
  cv::Mat hard;                 // CV_8UC1, 255 on the head, 0 elsewhere
  cv::Mat mask;                 // CV_8UC1, `hard` feathered outward (MovingPart::mask)
  std::vector<cv::Point> seam;  // the cut under the jaw, one point per column, left to right
};

// The head region of `face` on the character of `matte` (bgr: the picture, CV_8UC3), mirrored
// about x = axis: the face polygon (the jaw 0–16 closed by a forehead: the brows 17–26 raised by
// the brow-to-nose-base distance, the facial thirds), and the part of the character connected to
// it above the cut and within a reach around the face (hair, headwear). The cut runs through a
// thin band under the jaw line (continued level beyond the jaw's ends), on the path of least
// |A − mirror(A)| (premultiplied colour), one row per column and at most one row of change from
// column to column (a minimum-cost seam, as image stitching uses): the neck, collar and body
// below it are not in the region, and the mirrored head meets the neck where the two agree. The
// feather is a small fraction of the face's height and ends well above 0.15 face heights below
// the chin. Empty `hard` when the face is not on the picture.
HeadRegion head_region(const cv::Mat& bgr, const Matte& matte, const Face& face, double axis);

}  // namespace charanim
