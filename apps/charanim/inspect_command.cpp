#include "inspect_command.hpp"

#include <iostream>

#include "charanim/pipeline/inspect.hpp"
#include "progress_bar.hpp"
#include "shared_flags.hpp"

namespace charanim::cli {

CLI::App* setup_inspect(CLI::App& app, InspectCli& cli) {
  CLI::App* cmd = app.add_subcommand(
      "inspect", "Write pictures of every stage (matte, part, regions, contours, feature blocks, "
                 "matches, anchors) into a folder.");
  cmd->footer("Example:\n  charanim inspect wizard.png -o look");
  const char* kIo = "Input and output";
  const char* kPose = "Key poses";
  cmd->add_option("INPUT", cli.input, "Picture with a character")->required()->group(kIo);
  cmd->add_option("-o,--output", cli.output_dir, "Folder for the pictures (made when missing)")
      ->required()
      ->group(kIo);
  add_max_pixels_flag(cmd, cli.options.read, kIo);
  add_part_flag(cmd, cli.part, kPose);
  add_face_model_flag(cmd, cli.options.face.model_path, kPose);
  add_key_pose_flags(cmd, cli.options.second_pose, cli.options.handles, kPose);
  add_seed_flag(cmd, cli.options.seed, kPose);
  cmd->add_flag("-q,--quiet", cli.quiet, "Print nothing")->group(kIo);
  return cmd;
}

int run_inspect(InspectCli& cli) {
  cli.options.part = part_from_argument(cli.part, cli.options.read);
  ProgressBar progress(!cli.quiet && ProgressBar::stderr_is_terminal());
  const auto written = inspect_file(cli.input, cli.output_dir, cli.options, progress);
  if (!cli.quiet) {
    for (const auto& p : written) std::cout << p.string() << "\n";
  }
  return 0;
}

}  // namespace charanim::cli
