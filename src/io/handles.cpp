#include "charanim/io/handles.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

namespace {

constexpr std::uintmax_t kMaxFileBytes = 16u << 20;  // a handles file is small; refuse huge ones

Eigen::Vector2d point(const nlohmann::json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number()) {
    throw std::invalid_argument(where + " must be [x, y] with two numbers");
  }
  const Eigen::Vector2d p(v[0].get<double>(), v[1].get<double>());
  if (!p.allFinite()) throw std::invalid_argument(where + " is not finite");
  return p;
}

// The start of a landmark handle: `face`'s landmark of label `v`.
Eigen::Vector2d landmark_point(const nlohmann::json& v, const std::string& where,
                               const std::optional<Face>& face) {
  if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() >= kFaceLandmarks) {
    throw std::invalid_argument(where + " \"landmark\" must be a whole number from 0 to " +
                                std::to_string(kFaceLandmarks - 1) + ", a label of the 68-point face layout");
  }
  const int label = static_cast<int>(v.get<long long>());
  if (!face) {
    throw std::invalid_argument(where + " names landmark " + std::to_string(label) +
                                " but no face with landmarks was found in the picture");
  }
  return face->landmarks[static_cast<std::size_t>(label)];
}

// One handle: {"from": [x, y], "to": [x, y]} or {"landmark": k, "to": [x, y]}, inside the picture.
Handle parse_handle(const nlohmann::json& h, const std::string& where, cv::Size image_size,
                    const std::optional<Face>& face) {
  const bool landmark = h.is_object() && h.contains("landmark");
  if (!h.is_object() || !h.contains("to") || h.contains("from") == landmark) {
    throw std::invalid_argument(where + " must be an object with \"to\" and one of \"from\" or \"landmark\"");
  }
  for (const auto& [key, value] : h.items()) {
    (void)value;
    if (key != "from" && key != "to" && key != "landmark") throw std::invalid_argument(where + " has an unknown key \"" + key + "\"");
  }
  Handle handle{landmark ? landmark_point(h["landmark"], where, face) : point(h["from"], where + " \"from\""),
                point(h["to"], where + " \"to\"")};
  for (const auto& [label, p] : {std::pair{landmark ? "landmark" : "from", handle.from}, std::pair{"to", handle.to}}) {
    if (p.x() < 0 || p.y() < 0 || p.x() > image_size.width - 1 || p.y() > image_size.height - 1) {
      std::ostringstream s;
      s << where << " \"" << label << "\" (" << p.x() << ", " << p.y() << ") is outside the "
        << image_size.width << "x" << image_size.height << " picture";
      throw std::invalid_argument(s.str());
    }
  }
  return handle;
}

}  // namespace

std::vector<Handle> parse_handles(const std::string& text, const std::string& name,
                                  cv::Size image_size, std::size_t max_handles,
                                  const std::optional<Face>& face) {
  const std::string what = "cannot read handles '" + name + "': ";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const std::size_t byte = std::min<std::size_t>(e.byte, text.size());
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(byte > 0 ? byte - 1 : 0), '\n');
    std::string reason = e.what();
    const std::size_t colon = reason.rfind(": ");
    if (colon != std::string::npos) reason = reason.substr(colon + 2);
    throw Error(ErrorCode::input, what + "line " + std::to_string(line) + ": " + reason);
  } catch (const nlohmann::json::exception& e) {  // out_of_range: a number beyond double (1e999)
    std::string reason = e.what();
    const std::size_t bracket = reason.find("] ");
    if (bracket != std::string::npos) reason = reason.substr(bracket + 2);
    throw Error(ErrorCode::input, what + reason);
  }
  if (!j.is_array()) throw Error(ErrorCode::input, what + "expected a JSON list of {\"from\", \"to\"} objects");
  if (j.empty()) throw Error(ErrorCode::input, what + "the list of handles is empty");
  if (j.size() > max_handles) {
    throw Error(ErrorCode::input, what + std::to_string(j.size()) + " handles, more than " +
                                      std::to_string(max_handles));
  }
  std::vector<Handle> handles;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string where = "handle " + std::to_string(i + 1);
    try {
      handles.push_back(parse_handle(j[i], where, image_size, face));
    } catch (const std::invalid_argument& e) {
      throw Error(ErrorCode::input, what + e.what());
    }
  }
  return handles;
}

std::vector<Handle> read_handles(const std::filesystem::path& path, cv::Size image_size,
                                 const std::optional<Face>& face) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw Error(ErrorCode::input, "cannot read handles '" + name + "': no such file");
  }
  if (std::filesystem::file_size(path, ec) > kMaxFileBytes) {
    throw Error(ErrorCode::input, "cannot read handles '" + name + "': the file is over 16 MiB");
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return parse_handles(s.str(), name, image_size, kMaxHandles, face);
}

}  // namespace charanim
