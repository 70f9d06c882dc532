#include "charanim/pipeline/config.hpp"

#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/io/image_io.hpp"

namespace charanim {
namespace fs = std::filesystem;
using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

namespace {

constexpr std::uintmax_t kMaxConfigBytes = 16u << 20;  // a config is small (inline masks included)

// ---- Field lists: one line per field. A visitor v is called as v("key", field). ----------------
// Adding a field to an options struct means adding its line here (a field left out is neither
// saved nor accepted: its key in a file would be reported as unknown).

template <class V> void fields(V& v, ReadOptions& o) { v("max_pixels", o.max_pixels); }

template <class V> void fields(V& v, MemoryOptions& o) { v("max_mb", o.max_mb); }

template <class V> void fields(V& v, ChanVeseOptions& o) {
  v("mu", o.mu);
  v("nu", o.nu);
  v("lambda1", o.lambda1);
  v("lambda2", o.lambda2);
  v("tolerance", o.tolerance);
  v("max_iterations", o.max_iterations);
}

template <class V> void fields(V& v, CharacterRegionOptions& o) {
  v("select_ratio", o.select_ratio);
  v("strict_select_ratio", o.strict_select_ratio);
}

template <class V> void fields(V& v, GrabCutRefineOptions& o) {
  v("rect_iterations", o.rect_iterations);
  v("mask_iterations", o.mask_iterations);
  v("hole_fraction", o.hole_fraction);
  v("band", o.band);
  v("band_iterations", o.band_iterations);
}

template <class V> void fields(V& v, SoftAlphaOptions& o) {
  v("eps", o.eps);
}

template <class V> void fields(V& v, EdgeProposalOptions& o) {
  v("count", o.count);
}

template <class V> void fields(V& v, ExtractOptions& o) {
  v("working_size", o.working_size);
  v("region_size", o.region_size);
  v("split_depth", o.split_depth);
  v("choose_box", o.choose_box);
  v("choice_size", o.choice_size);
  v("chan_vese", o.chan_vese);
  v("regions", o.regions);
  v("proposals", o.proposals);
  v("grabcut", o.grabcut);
  v("soft", o.soft);
  v("hint_rect", o.hint_rect);
  v("hint_mask", o.hint_mask);
  v("seed", o.seed);
}

template <class V> void fields(V& v, PartOptions& o) {
  v("mode", o.mode);
  v("rect", o.rect);
  v("mask", o.mask);
  v("cascade_dir", o.cascade_dir);
  v("neck_ratio", o.neck_ratio);
}

template <class V> void fields(V& v, FaceOptions& o) {
  v("model_path", o.model_path);
  v("detector_max_side", o.detector_max_side);
  v("upsample_steps", o.upsample_steps);
  v("upsample_max_side", o.upsample_max_side);
  v("min_score", o.min_score);
}

template <class V> void fields(V& v, FeatureBlockOptions& o) {
  v("keep", o.keep);
  v("block_length_px", o.block_length_px);
  v("suppression_px", o.suppression_px);
}

template <class V> void fields(V& v, CorrespondOptions& o) {
  v("spacing", o.spacing);
  v("blocks", o.blocks);
  v("block_weight", o.block_weight);
  v("use_flow", o.use_flow);
  v("flow_check", o.flow_check);
  v("flow_weight", o.flow_weight);
  v("mirror_interior_shift", o.mirror_interior_shift);
  v("remove_crossings", o.remove_crossings);
}

template <class V> void fields(V& v, ErbfOptions& o) {
  v("shape", o.shape);
  v("kernels", o.kernels);
  v("ridge", o.ridge);
  v("max_iterations", o.max_iterations);
  v("refine_anchors", o.refine_anchors);
  v("loss", o.loss);
  v("loss_scale", o.loss_scale);
  v("circular_start", o.circular_start);
  v("elliptic_start", o.elliptic_start);
  v("variable_projection", o.variable_projection);
}

template <class V> void fields(V& v, MlsOptions& o) {
  // MlsOptions::transform is not a key: `warp` (mls-rigid, mls-similarity, mls-affine) sets it.
  v("alpha", o.alpha);
  v("step", o.step);
}

template <class V> void fields(V& v, TpsOptions& o) {
  v("smoothing", o.smoothing);
  v("merge_distance", o.merge_distance);
  v("max_anchors", o.max_anchors);
  v("step", o.step);
}

template <class V> void fields(V& v, LoessOptions& o) {
  v("grid", o.grid);
  v("bandwidth", o.bandwidth);
  v("prior_weight", o.prior_weight);
  v("anchor_targets", o.anchor_targets);
}

template <class V> void fields(V& v, FoldRepairOptions& o) {
  v("min_jacobian", o.min_jacobian);
  v("passes", o.passes);
}

template <class V> void fields(V& v, InverseMapOptions& o) { v("lattice_step", o.lattice_step); }

template <class V> void fields(V& v, BackgroundOptions& o) {
  v("plate", o.plate);
  v("fill", o.fill);
}

template <class V> void fields(V& v, Schedule& o) {
  v("frames", o.frames);
  v("fps", o.fps);
  v("duration", o.duration);
  v("loop", o.loop);
  v("easing", o.easing);
  v("hold", o.hold);
}

template <class V> void fields(V& v, GifOptions& o) {
  v("palette", o.palette);
  v("dithering", o.dithering);
}

template <class V> void fields(V& v, WebpOptions& o) { v("method", o.method); }

template <class V> void fields(V& v, Mp4Options& o) { v("preset", o.preset); }

template <class V> void fields(V& v, WriterOptions& o) {
  v("quality", o.quality);
  v("gif", o.gif);
  v("webp", o.webp);
  v("mp4", o.mp4);
  v("sprite_sheet", o.sprite_sheet);
}

template <class V> void fields(V& v, AnimateOptions& o) {
  v("read", o.read);
  v("memory", o.memory);
  v("extract", o.extract);
  v("part", o.part);
  v("face", o.face);
  v("second_pose", o.second_pose);
  v("handles", o.handles);
  v("flow_out", o.flow_out);
  v("correspond", o.correspond);
  v("warp", o.warp);
  v("fit", o.fit);
  v("mls", o.mls);
  v("tps", o.tps);
  v("detail", o.detail);
  v("loess", o.loess);
  v("folds", o.folds);
  v("inverse", o.inverse);
  v("background", o.background);
  v("schedule", o.schedule);
  v("writer", o.writer);
  v("format", o.format);
  v("seed", o.seed);
}

// ---- Pictures as base64 PNG ---------------------------------------------------------------------

constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64_encode(const std::vector<std::uint8_t>& in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const unsigned n = (in[i] << 16) | ((i + 1 < in.size() ? in[i + 1] : 0) << 8) |
                       (i + 2 < in.size() ? in[i + 2] : 0);
    out += kBase64[(n >> 18) & 63];
    out += kBase64[(n >> 12) & 63];
    out += i + 1 < in.size() ? kBase64[(n >> 6) & 63] : '=';
    out += i + 2 < in.size() ? kBase64[n & 63] : '=';
  }
  return out;
}

std::optional<std::vector<std::uint8_t>> base64_decode(const std::string& in) {
  std::vector<std::uint8_t> out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : in) {
    if (c == '=') break;
    const char* p = std::strchr(kBase64, c);
    if (!p || c == '\0') return std::nullopt;
    buffer = (buffer << 6) | static_cast<unsigned>(p - kBase64);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((buffer >> bits) & 0xFF));
    }
  }
  return out;
}

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw Error(ErrorCode::usage, "config: '" + where + "' " + what);
}

template <class T> constexpr bool is_optional = false;
template <class T> constexpr bool is_optional<std::optional<T>> = true;

// ---- Writing ------------------------------------------------------------------------------------

struct Writer {
  ordered_json& out;

  template <class T>
  static ordered_json encode(T& value) {
    if constexpr (requires(Writer& w) { fields(w, value); }) {
      ordered_json sub = ordered_json::object();
      Writer w{sub};
      fields(w, value);
      return sub;
    } else if constexpr (std::is_enum_v<T>) {
      for (const auto& [e, name] : EnumNames<T>::table)
        if (e == value) return name;
      CHARANIM_ASSERT(false);
      return nullptr;
    } else if constexpr (is_optional<T>) {
      if (!value) return nullptr;
      return encode(*value);
    } else if constexpr (std::is_same_v<T, cv::Rect>) {
      return ordered_json::array({value.x, value.y, value.width, value.height});
    } else if constexpr (std::is_same_v<T, cv::Mat>) {
      if (value.empty()) return nullptr;
      std::vector<std::uint8_t> png;
      CHARANIM_ASSERT(cv::imencode(".png", value, png));
      return "png:" + base64_encode(png);
    } else if constexpr (std::is_same_v<T, fs::path>) {
      return value.string();
    } else {
      return value;
    }
  }

  template <class T>
  void operator()(const char* key, T& value) {
    out[key] = encode(value);
  }
};

// ---- Reading ------------------------------------------------------------------------------------

struct Reader {
  const json& in;
  std::string where;
  std::set<std::string> known;

  template <class T>
  static void decode(const json& j, T& value, const std::string& where) {
    if constexpr (requires(Reader& r) { fields(r, value); }) {
      if (!j.is_object()) bad(where, "must be an object");
      Reader r{j, where, {}};
      fields(r, value);
      for (const auto& item : j.items()) {
        if (!r.known.count(item.key())) {
          throw Error(ErrorCode::usage, "config: unknown key '" +
                                            (where.empty() ? "" : where + ".") + item.key() + "'");
        }
      }
    } else if constexpr (std::is_enum_v<T>) {
      if (!j.is_string()) bad(where, "must be a string");
      std::string names;
      for (const auto& [e, name] : EnumNames<T>::table) {
        if (j.get<std::string>() == name) {
          value = e;
          return;
        }
        names += names.empty() ? name : std::string("|") + name;
      }
      bad(where, "must be one of " + names + ", got '" + j.get<std::string>() + "'");
    } else if constexpr (is_optional<T>) {
      if (j.is_null()) {
        value.reset();
      } else {
        typename T::value_type inner{};
        decode(j, inner, where);
        value = std::move(inner);
      }
    } else if constexpr (std::is_same_v<T, cv::Rect>) {
      if (!j.is_array() || j.size() != 4) bad(where, "must be [x, y, width, height]");
      int v[4];
      for (int i = 0; i < 4; ++i) decode(j[static_cast<std::size_t>(i)], v[i], where);
      value = cv::Rect(v[0], v[1], v[2], v[3]);
    } else if constexpr (std::is_same_v<T, cv::Mat>) {
      if (j.is_null()) {
        value = cv::Mat();
        return;
      }
      const std::string s = j.is_string() ? j.get<std::string>() : std::string();
      const auto bytes = s.rfind("png:", 0) == 0 ? base64_decode(s.substr(4)) : std::nullopt;
      if (!bytes) bad(where, "must be null or a picture as \"png:BASE64\"");
      // Through read_image's checks (pixel limit from the header, damage as one line); masks
      // are grey, and grey → BGR → grey is exact.
      try {
        cv::cvtColor(decode_image(*bytes, where).bgr, value, cv::COLOR_BGR2GRAY);
      } catch (const Error& e) {
        bad(where, std::string("is not a usable picture: ") + e.what());
      }
    } else if constexpr (std::is_same_v<T, fs::path>) {
      if (!j.is_string()) bad(where, "must be a string");
      value = j.get<std::string>();
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!j.is_string()) bad(where, "must be a string");
      value = j.get<std::string>();
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!j.is_boolean()) bad(where, "must be true or false");
      value = j.get<bool>();
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!j.is_number()) bad(where, "must be a number");
      value = j.get<T>();
    } else if constexpr (std::is_integral_v<T>) {
      if (!j.is_number_integer()) bad(where, "must be a whole number");
      if constexpr (std::is_unsigned_v<T>) {
        if (!j.is_number_unsigned()) bad(where, "must not be negative");
        value = j.get<T>();
      } else {
        const auto v = j.get<std::int64_t>();
        if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
          bad(where, "is out of range");
        }
        value = static_cast<T>(v);
      }
    } else {
      static_assert(sizeof(T) == 0, "no JSON decoding for this field type");
    }
  }

  template <class T>
  void operator()(const char* key, T& value) {
    known.insert(key);
    if (const auto it = in.find(key); it != in.end()) {
      decode(*it, value, where.empty() ? std::string(key) : where + "." + key);
    }
  }
};

}  // namespace

std::string config_to_json(const AnimateOptions& options) {
  AnimateOptions copy = options;  // the field lists take references; nothing is modified
  return Writer::encode(copy).dump(2) + "\n";
}

void apply_config_json(const std::string& text, AnimateOptions& options) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for 1e999
    throw Error(ErrorCode::usage, std::string("config is not valid JSON: ") + e.what());
  }
  AnimateOptions updated = options;
  Reader::decode(j, updated, "");
  options = std::move(updated);
}

void load_config_file(const fs::path& path, AnimateOptions& options) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec) && fs::file_size(path, ec) > kMaxConfigBytes) {
    throw Error(ErrorCode::input, "cannot read config '" + path.string() + "': the file is over 16 MiB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::input, "cannot read config '" + path.string() + "'");
  std::stringstream s;
  s << in.rdbuf();
  try {
    apply_config_json(s.str(), options);
  } catch (const Error& e) {
    throw Error(e.code(), "'" + path.string() + "': " + e.what());
  }
}

void apply_fast_fit(AnimateOptions& options) {
  ErbfOptions defaults, fast = ErbfOptions::fast();
  const ordered_json from = Writer::encode(defaults), to = Writer::encode(fast);
  json changed = json::object();
  for (const auto& item : to.items())
    if (from.at(item.key()) != item.value()) changed[item.key()] = item.value();
  Reader::decode(changed, options.fit, "fit");
}

void save_config_file(const fs::path& path, const AnimateOptions& options) {
  write_file_atomic(path, config_to_json(options));
}

}  // namespace charanim
