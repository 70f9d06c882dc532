#include "charanim/pipeline/prepare.hpp"

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/correspond/keypose.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/io/handles.hpp"
#include "charanim/pipeline/handle_pose.hpp"
#include "stopwatch.hpp"

namespace charanim {
namespace fs = std::filesystem;

namespace {

Matte extract_with_seed(const Image& image, const AnimateOptions& options) {
  ExtractOptions extract = options.extract;
  extract.seed = options.seed;
  return extract_character(image, extract);
}

void report_extraction(const Matte& matte, AnimateReport& report) {
  report.extraction_source = matte.source;
  report.box[0] = matte.box.x;
  report.box[1] = matte.box.y;
  report.box[2] = matte.box.width;
  report.box[3] = matte.box.height;
}

void report_part(const MovingPart& part, AnimateReport& report) {
  report.part = part.kind;
  report.part_reason = part.reason;
  report.part_box[0] = part.box.x;
  report.part_box[1] = part.box.y;
  report.part_box[2] = part.box.width;
  report.part_box[3] = part.box.height;
}

// Key pose B from handles: the picture deformed by them; the handles are the anchors.
void handle_poses(Preparation& prep, const AnimateOptions& options) {
  const std::vector<Handle> handles = read_handles(options.handles, prep.image.size());
  HandlePoses h = make_handle_poses(prep.image, prep.matte, handles, options.fit);
  prep.poses = std::move(h.poses);
  prep.anchors = std::move(h.anchors);
}

// Key pose B from the mirror of the moving part or from a second picture, then the anchors.
void corresponding_poses(Preparation& prep, const fs::path& output, const AnimateOptions& options,
                         AnimateReport& report) {
  cv::Mat regions_b;
  if (options.second_pose.empty()) {
    const MovingPart part = choose_moving_part(prep.image, prep.matte, options.part);
    prep.poses = make_mirror_poses(prep.image, prep.matte, part);
  } else {
    ensure_not_same_file(options.second_pose, output);
    const Image second = read_image(options.second_pose, options.read);
    const Matte matte_b = extract_with_seed(second, options);
    prep.poses = make_two_picture_poses(prep.image, prep.matte, second, matte_b);
    regions_b = matte_b.regions;
  }
  prep.correspondence = correspond(prep.poses, prep.matte.regions, regions_b, options.correspond);
  prep.anchors = prep.correspondence->anchors;
  report.removed_crossing_anchors = prep.correspondence->removed_crossing;
}

}  // namespace

Preparation prepare_poses(const fs::path& input, const fs::path& output,
                          const AnimateOptions& options, Progress& progress,
                          AnimateReport& report) {
  Preparation prep;
  Stopwatch lap;
  prep.image = read_image(input, options.read);
  check_memory_budget(input, output, prep.image.size(), options);  // before the big allocations
  report.width = prep.image.width();
  report.height = prep.image.height();
  {
    ProgressStage stage(progress, "extract", 0);
    prep.matte = extract_with_seed(prep.image, options);
  }
  report_extraction(prep.matte, report);
  report.timings_ms.extract = lap.lap_ms();
  {
    ProgressStage stage(progress, "correspond", 0);
    if (!options.second_pose.empty() && !options.handles.empty()) {
      throw Error(ErrorCode::usage, "--second-pose and --handles cannot be used together");
    }
    if (!options.handles.empty()) {
      handle_poses(prep, options);
    } else {
      corresponding_poses(prep, output, options, report);
    }
    report_part(prep.poses.part, report);
  }
  report.anchors = static_cast<int>(prep.anchors.size());
  report.timings_ms.correspond = lap.lap_ms();
  return prep;
}

}  // namespace charanim
