#include "shared_flags.hpp"

namespace charanim::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

CLI::Option* add_max_pixels_flag(CLI::App* cmd, ReadOptions& read, const std::string& group) {
  return cmd
      ->add_option("--max-pixels", read.max_pixels,
                   "Refuse pictures with more pixels than this (checked before decoding)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->group(group);
}

CLI::Option* add_part_flag(CLI::App* cmd, std::string& value, const std::string& group) {
  return cmd
      ->add_option("--part", value,
                   "Moving part mirrored by key pose B: auto (a detected face's head, cut at the "
                   "jaw, else the silhouette above a clear neck, else the whole character), "
                   "whole, x,y,w,h, or a mask picture (white = part)")
      ->capture_default_str()
      ->group(group);
}

CLI::Option* add_face_model_flag(CLI::App* cmd, std::string& path, const std::string& group) {
  return cmd
      ->add_option("--face-model", path,
                   "dlib's 68-point face landmark model (libdlib-data's file), or none: a face it "
                   "reads guides the extraction and its head is the auto part. none, missing or "
                   "unreadable: OpenCV's cascades find the face instead (the report says which)")
      ->capture_default_str()
      ->group(group);
}

CLI::Option* add_key_pose_flags(CLI::App* cmd, std::filesystem::path& second_pose,
                                std::filesystem::path& handles, const std::string& group,
                                const std::string& second_pose_extra) {
  CLI::Option* second =
      cmd->add_option("--second-pose", second_pose,
                      "Second picture of the character in another pose (same size) instead of "
                      "the mirror" +
                          (second_pose_extra.empty() ? std::string() : "; " + second_pose_extra))
          ->group(group);
  cmd->add_option("--handles", handles,
                  "Handles JSON [{\"from\":[x,y],\"to\":[x,y]}, …] in the picture's pixels (or "
                  "{\"landmark\":K,\"to\":[x,y]}: face landmark K, 0-67): key pose B is the "
                  "picture deformed by them")
      ->excludes(second)
      ->group(group);
  return second;
}

CLI::Option* add_seed_flag(CLI::App* cmd, std::uint64_t& seed, const std::string& group) {
  return cmd->add_option("--seed", seed, "Seed for every random choice (same seed, same bytes)")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            // CLI11 would wrap "-1" to 2^64 − 1 and clamp numbers beyond 64 bits.
            const bool digits = !v.empty() && v.size() <= 20 &&
                                v.find_first_not_of("0123456789") == std::string::npos;
            if (digits && (v.size() < 20 || v <= "18446744073709551615")) return {};
            return "--seed must be a whole number in [0, 18446744073709551615], got '" + v + "'";
          },
          "UINT64"))
      ->group(group);
}

void add_extraction_hint_flags(CLI::App* cmd, std::string& rect, std::string& mask,
                               const std::string& group) {
  cmd->add_option("--rect", rect,
                  "Rectangle x,y,w,h around the character (replaces the automatic box)")
      ->group(group);
  cmd->add_option("--mask", mask,
                  "Rough mask of the character (white = character), same size as INPUT")
      ->excludes("--rect")
      ->group(group);
}

}  // namespace charanim::cli
