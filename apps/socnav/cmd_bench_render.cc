// `socnav bench render <trajectories.h5> --episode K [--frames N] [--json]`: the cost of an
// animated episode (issue 32's target: 500 frames in at most 2 s). Draws N frames of the
// episode (cycling through its steps) and encodes them as a GIF, timing the two apart.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/socnav/commands.h"
#include "engine/animation.h"
#include "engine/episode_render.h"
#include "engine/hdf5.h"

namespace socnav::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct BenchRenderArgs {
  std::string file;
  int episode = 0;
  int frames = 500;
  int px_per_cell = 0;
  bool json = false;
};

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

int RunBenchRender(const BenchRenderArgs& args) {
  const h5::File file = h5::File::Open(args.file);
  const EpisodeView view = LoadEpisodeView(file, args.episode);
  EpisodePainter painter(view, args.px_per_cell);
  const fs::path gif =
      fs::temp_directory_path() / ("socnav_bench_render_" + std::to_string(::getpid()) + ".gif");
  auto anim = OpenAnimation(gif, 10);
  Clock::duration draw{}, encode{};
  int width = 0, height = 0;
  for (int i = 0; i < args.frames; ++i) {
    const auto t0 = Clock::now();
    const Image& frame = painter.Frame(i % view.rows);
    const auto t1 = Clock::now();
    anim->AddFrame(frame);
    encode += Clock::now() - t1;
    draw += t1 - t0;
    width = frame.width, height = frame.height;
  }
  const auto t2 = Clock::now();
  anim->Close();
  encode += Clock::now() - t2;
  const double bytes = double(fs::file_size(gif));
  fs::remove(gif);
  const double total = Seconds(draw) + Seconds(encode);
  if (args.json) {
    nlohmann::json j = {{"bench", "render"},       {"frames", args.frames},
                        {"width", width},          {"height", height},
                        {"draw_s", Seconds(draw)}, {"encode_s", Seconds(encode)},
                        {"total_s", total},        {"frames_per_s", args.frames / total},
                        {"gif_bytes", bytes},      {"scene", view.scene}};
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "render: %d frames of %dx%d px (%s): draw %.2f s, GIF %.2f s, %.0f frames/s, "
        "%.1f MB\n",
        args.frames, width, height, view.scene.c_str(), Seconds(draw), Seconds(encode),
        args.frames / total, bytes / 1e6);
  }
  return 0;
}

}  // namespace

void AddBenchRenderCommand(CLI::App* bench, Runner* run) {
  auto args = std::make_shared<BenchRenderArgs>();
  CLI::App* cmd = bench->add_subcommand("render", "draw and encode an animated episode");
  cmd->add_option("file", args->file, "trajectories.h5 written by socnav eval --trajectories")
      ->required();
  cmd->add_option("--episode", args->episode, "episode number (default 0)");
  cmd->add_option("--frames", args->frames, "frames to draw (default 500)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--px", args->px_per_cell, "pixels per map cell (default 4)")
      ->check(CLI::Range(0, 16));
  cmd->add_flag("--json", args->json, "one JSON object");
  cmd->callback([args, run] { *run = [args] { return RunBenchRender(*args); }; });
}

}  // namespace socnav::cli
