#include "charanim/pipeline/extract_report.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "charanim/version.hpp"

namespace charanim {

namespace {

nlohmann::json rect_json(const cv::Rect& r) {
  return nlohmann::json::array({r.x, r.y, r.width, r.height});
}

// The faces the extraction was given: their boxes (best first), and why none were read.
nlohmann::json faces_json(FaceReader& faces, const Image& image) {
  nlohmann::json boxes = nlohmann::json::array();
  if (faces.tried())
    for (const Face& f : faces.faces(image.bgr))
      boxes.push_back({f.box.x, f.box.y, f.box.width, f.box.height});
  return {{"read", faces.tried()},
          {"boxes", boxes},
          {"problem",
           faces.problem().empty() ? nlohmann::json(nullptr) : nlohmann::json(faces.problem())}};
}

}  // namespace

std::string extract_report_json(const std::string& input_path, const Image& image,
                                const Matte& matte, FaceReader& faces, double read_ms) {
  const ExtractSummary& s = matte.summary;
  // box_score is -inf when GrabCut kept too little to score: null in JSON.
  nlohmann::json candidates = nlohmann::json::array();
  for (const BoxCandidate& c : s.candidates)
    candidates.push_back(
        {{"kind", c.kind},
         {"box", rect_json(c.box)},
         {"score", std::isfinite(c.score) ? nlohmann::json(c.score) : nlohmann::json(nullptr)}});
  nlohmann::json j = {
      {"version", kVersion},
      {"input", {{"path", input_path}, {"width", image.width()}, {"height", image.height()}}},
      {"source", matte.source},
      {"box", rect_json(matte.box)},
      {"working_box", rect_json(s.working_box)},
      {"box_from", s.box_from.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.box_from)},
      {"box_candidates", s.box_candidates},
      {"candidates", candidates},
      {"area", cv::countNonZero(matte.alpha >= 128)},
      {"phases", s.phases},
      {"regions", s.regions},
      {"character_regions", s.character_regions},
      {"timings_ms",
       {{"read", read_ms},
        {"regions", s.regions_ms},
        {"grabcut", s.grabcut_ms},
        {"refine", s.refine_ms},
        {"extract", s.total_ms}}},
      {"faces", faces_json(faces, image)}};
  return j.dump(2) + "\n";
}

}  // namespace charanim
