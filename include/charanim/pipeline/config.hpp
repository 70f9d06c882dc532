#pragma once
// Configuration files (`--save-config` / `--config`): every AnimateOptions field, nested stage
// options included, as JSON. Saving writes every field (defaults and the seed too), so a saved
// file replays the same run byte for byte; loading starts from the options given and overwrites
// only the keys present, so a partial file is fine. An unknown key (a typo, or a field from
// another version) is an error naming it, never silently ignored.
//
// Pictures given as options (a user mask, a part mask) are stored inline as PNG in base64 so the
// file stands alone.

#include <string>

#include "charanim/pipeline/animate.hpp"

namespace charanim {

// Pretty-printed JSON of every field of `options`, in declaration order.
std::string config_to_json(const AnimateOptions& options);

// Applies the JSON text onto `options`. Throws Error(usage) naming the key for unknown keys, wrong
// types and bad values, and for text that is not JSON.
void apply_config_json(const std::string& text, AnimateOptions& options);

// Reads a config file onto `options`. Throws Error(input) when it cannot be read, Error(usage)
// as apply_config_json().
void load_config_file(const std::filesystem::path& path, AnimateOptions& options);

// `--fast-fit`: sets each field of `options.fit` in which ErbfOptions::fast() differs from the
// defaults, and leaves the others as they are.
void apply_fast_fit(AnimateOptions& options);

// Writes the config of `options` to `path` atomically.
void save_config_file(const std::filesystem::path& path, const AnimateOptions& options);

}  // namespace charanim
