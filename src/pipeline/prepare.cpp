#include "charanim/pipeline/prepare.hpp"

#include <future>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/correspond/keypose.hpp"
#include "charanim/face/landmarks.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/io/handles.hpp"
#include "charanim/pipeline/face_reader.hpp"
#include "charanim/pipeline/handle_pose.hpp"
#include "stopwatch.hpp"

namespace charanim {
namespace fs = std::filesystem;

namespace {

Matte extract_with_seed(const Image& image, const AnimateOptions& options, FaceReader& faces) {
  ExtractOptions extract = options.extract;
  extract.seed = options.seed;
  return extract_character(image, extract, faces.boxes_of(image.bgr));
}

void report_extraction(const Matte& matte, AnimateReport& report) {
  report.extraction_source = matte.source;
  report.box[0] = matte.box.x;
  report.box[1] = matte.box.y;
  report.box[2] = matte.box.width;
  report.box[3] = matte.box.height;
}

void report_part(const KeyPoses& poses, AnimateReport& report) {
  const MovingPart& part = poses.part;
  report.part = part.kind;
  report.part_detector = enum_name(part.detector);
  report.part_reason = part.reason;
  report.part_box[0] = part.box.x;
  report.part_box[1] = part.box.y;
  report.part_box[2] = part.box.width;
  report.part_box[3] = part.box.height;
  if (!poses.face_a) return;
  const Face& f = *poses.face_a;
  FaceReport face;
  face.detector = "dlib";
  face.score = f.score;
  face.box = {f.box.x, f.box.y, f.box.width, f.box.height};
  for (const Eigen::Vector2d& p : f.landmarks) face.landmarks.push_back({p.x(), p.y()});
  face.yaw_estimate = f.yaw_estimate;
  report.face = std::move(face);
}

// Faces are read for `auto` parts of mirror poses, for both pictures of two-picture poses, for
// handles (they may name landmarks) and wherever the extraction runs GrabCut (a face guides it).
bool poses_read_faces(const AnimateOptions& options) {
  return !options.handles.empty() || !options.second_pose.empty() ||
         options.part.mode == PartMode::automatic;
}

bool extraction_reads_faces(const Image& image) {
  return !image.has_alpha() || is_constant(image.alpha, 255);
}

// The part's reason, and a warning, when the face model was not read or read no face.
void note_face_reading(const FaceReader& reader, bool found, MovingPart& part,
                       AnimateReport& report) {
  if (!reader.tried()) return;
  if (!reader.problem().empty()) {
    part.reason = "no face model (" + reader.problem() + "); " + part.reason;
    report.warnings.push_back("no face model (" + reader.problem() +
                              "): the head is looked for with OpenCV's cascades");
  } else if (!found) {
    part.reason = "dlib found no face; " + part.reason;
  }
}

std::optional<Face> optional_face(const Face* face) {
  return face ? std::optional<Face>(*face) : std::nullopt;
}

// Key pose B from handles: the picture deformed by them; the handles are the anchors.
void handle_poses(Preparation& prep, const AnimateOptions& options, FaceReader& faces) {
  const std::optional<Face> face =
      optional_face(face_on_character(faces.faces(prep.image.bgr), prep.matte));
  const std::vector<Handle> handles = read_handles(options.handles, prep.image.size(), face);
  HandlePoses h = make_handle_poses(prep.image, prep.matte, handles, options.fit);
  prep.poses = std::move(h.poses);
  prep.anchors = std::move(h.anchors);
}

// Key pose B from the mirror of the moving part or from a second picture, then the anchors.
// The faces on the characters (dlib's, when the model was read) go with the poses.
void corresponding_poses(Preparation& prep, const fs::path& output, const AnimateOptions& options,
                         FaceReader& faces, AnimateReport& report) {
  cv::Mat regions_b;
  if (options.second_pose.empty()) {
    const std::vector<Face> found =
        options.part.mode == PartMode::automatic ? faces.faces(prep.image.bgr) : std::vector<Face>{};
    MovingPart part = choose_moving_part(prep.image, prep.matte, options.part, found);
    note_face_reading(faces, !found.empty(), part, report);
    prep.poses = make_mirror_poses(prep.image, prep.matte, part);
  } else {
    ensure_not_same_file(options.second_pose, output);
    const Image second = read_image(options.second_pose, options.read);
    FaceReader faces_b(options.face);
    faces_b.start();
    const Matte matte_b = extract_with_seed(second, options, faces_b);
    prep.poses = make_two_picture_poses(prep.image, prep.matte, second, matte_b);
    regions_b = matte_b.regions;
    prep.poses.face_a = optional_face(face_on_character(faces.faces(prep.image.bgr), prep.matte));
    prep.poses.face_b = optional_face(face_on_character(faces_b.faces(second.bgr), matte_b));
    if (!faces.problem().empty())
      report.warnings.push_back("no face model (" + faces.problem() + ")");
  }
  prep.correspondence = correspond(prep.poses, prep.matte.regions, regions_b, options.correspond);
  prep.anchors = prep.correspondence->anchors;
  report.removed_crossing_anchors = prep.correspondence->removed_crossing;
}

}  // namespace

namespace {

// The shared stages from the picture on; `lap` has run since the job started.
Preparation prepare_read_poses(Image image, FaceReader& faces, const fs::path& output,
                               const AnimateOptions& options, Progress& progress,
                               AnimateReport& report, Stopwatch& lap) {
  Preparation prep;
  prep.image = std::move(image);
  report.width = prep.image.width();
  report.height = prep.image.height();
  if (extraction_reads_faces(prep.image)) faces.start();
  {
    ProgressStage stage(progress, "extract", 0);
    prep.matte = extract_with_seed(prep.image, options, faces);
  }
  report_extraction(prep.matte, report);
  report.timings_ms.extract = lap.lap_ms();
  {
    ProgressStage stage(progress, "correspond", 0);
    if (!options.second_pose.empty() && !options.handles.empty()) {
      throw Error(ErrorCode::usage, "--second-pose and --handles cannot be used together");
    }
    if (!options.handles.empty()) {
      handle_poses(prep, options, faces);
    } else {
      corresponding_poses(prep, output, options, faces, report);
    }
    report_part(prep.poses, report);
  }
  report.anchors = static_cast<int>(prep.anchors.size());
  report.timings_ms.correspond = lap.lap_ms();
  return prep;
}

}  // namespace

Preparation prepare_poses(const fs::path& input, const fs::path& output,
                          const AnimateOptions& options, Progress& progress,
                          AnimateReport& report) {
  Stopwatch lap;
  // The face model loads while the picture is read and the character extracted (which asks for
  // the faces once its regions are found).
  FaceReader faces(options.face);
  if (poses_read_faces(options)) faces.start();
  Image image = read_image(input, options.read);
  check_memory_budget(input, output, image.size(), options);  // before the big allocations
  return prepare_read_poses(std::move(image), faces, output, options, progress, report, lap);
}

Preparation prepare_poses(Image image, const fs::path& output, const AnimateOptions& options,
                          Progress& progress, AnimateReport& report) {
  Stopwatch lap;
  FaceReader faces(options.face);
  if (poses_read_faces(options)) faces.start();
  return prepare_read_poses(std::move(image), faces, output, options, progress, report, lap);
}

}  // namespace charanim
