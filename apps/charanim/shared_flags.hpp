#pragma once
// Flags that several subcommands take, declared once so that their names, checks and help agree;
// and small helpers every subcommand uses.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "charanim/core/enum_names.hpp"
#include "charanim/io/image_io.hpp"

namespace charanim::cli {

// `s` with its line breaks turned into spaces and trailing spaces dropped: a message on one line.
std::string one_line(std::string s);

// --max-pixels N: refuse pictures with more pixels than this.
CLI::Option* add_max_pixels_flag(CLI::App* cmd, ReadOptions& read, const std::string& group);
// --part auto|whole|x,y,w,h|MASK.png (`value` is parsed later with part_from_argument).
CLI::Option* add_part_flag(CLI::App* cmd, std::string& value, const std::string& group);
// --face-model PATH: dlib's 68-point shape predictor.
CLI::Option* add_face_model_flag(CLI::App* cmd, std::string& path, const std::string& group);
// --second-pose PICTURE and --handles JSON (one excludes the other); `second_pose_extra` ends the
// help of --second-pose (what the subcommand does with it), empty for nothing.
CLI::Option* add_key_pose_flags(CLI::App* cmd, std::filesystem::path& second_pose,
                                std::filesystem::path& handles, const std::string& group,
                                const std::string& second_pose_extra = {});
// --seed UINT64: the seed of every random choice.
CLI::Option* add_seed_flag(CLI::App* cmd, std::uint64_t& seed, const std::string& group);
// --rect x,y,w,h and --mask MASK.png: hints for the extraction (parsed later).
void add_extraction_hint_flags(CLI::App* cmd, std::string& rect, std::string& mask,
                               const std::string& group);

// An option taking one of an enum's names (core/enum_names.hpp), its default shown by name.
template <NamedEnum E>
CLI::Option* add_enum_option(CLI::App* cmd, const std::string& name, E& value,
                             const std::string& help, const std::string& group) {
  std::map<std::string, E> choices;
  for (const auto& [e, n] : EnumNames<E>::table) choices.emplace(n, e);
  return cmd->add_option(name, value, help)
      ->transform(CLI::CheckedTransformer(choices).description(""))
      ->type_name(enum_choices<E>())
      ->default_str(enum_name(value))
      ->group(group);
}

}  // namespace charanim::cli
