#pragma once
// The studio's page (web/), embedded into the binary at build time (web/embed.cmake writes the
// table into a generated .cpp): nothing is read from disk or from the network at run time.

#include <cstddef>
#include <string_view>

namespace charanim::cli {

struct StudioAsset {
  std::string_view path;          // "/index.html", "/studio.js", ...
  std::string_view content_type;  // from the file's extension
  std::string_view bytes;
};

// The asset served at `path` ("/" is "/index.html"), or nullptr.
const StudioAsset* find_studio_asset(std::string_view path);

}  // namespace charanim::cli
