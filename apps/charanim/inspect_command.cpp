#include "inspect_command.hpp"

#include <iostream>

#include "charanim/pipeline/inspect.hpp"
#include "progress_bar.hpp"

namespace charanim::cli {

CLI::App* setup_inspect(CLI::App& app, InspectCli& cli) {
  CLI::App* cmd = app.add_subcommand(
      "inspect", "Write pictures of every stage (matte, part, regions, contours, feature blocks, "
                 "matches, anchors) into a folder.");
  cmd->footer("Example:\n  mkdir -p look && charanim inspect wizard.png -o look");
  cmd->add_option("INPUT", cli.input, "Picture with a character")->required()->group("Input and output");
  cmd->add_option("-o,--output", cli.output_dir, "Existing folder for the pictures")->required()->group("Input and output");
  cmd->add_option("--max-pixels", cli.options.read.max_pixels, "Refuse pictures with more pixels than this")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->group("Input and output");
  cmd->add_option("--part", cli.part, "Moving part: auto, whole, x,y,w,h, or a mask picture")
      ->capture_default_str()
      ->group("Key poses");
  CLI::Option* second = cmd->add_option("--second-pose", cli.options.second_pose,
                                        "Second picture of the character in another pose")
                            ->group("Key poses");
  cmd->add_option("--handles", cli.options.handles, "Handles JSON for a handle-driven key pose")
      ->excludes(second)
      ->group("Key poses");
  cmd->add_option("--seed", cli.options.seed, "Seed for every random choice")->capture_default_str()->group("Key poses");
  cmd->add_flag("-q,--quiet", cli.quiet, "Print nothing")->group("Input and output");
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
