// `socnav render-episode trajectories.h5 --episode K --out ep.gif|ep.mp4|frames/`:
// one evaluated episode as an animation (GIF through giflib, MP4 through ffmpeg) or as PNG
// frames; `--episodes failed|all --out DIR` renders many, one animation each.
// What a frame shows: engine/episode_render.h.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "engine/episode_render.h"
#include "engine/hdf5.h"

namespace socnav::cli {
namespace {

namespace fs = std::filesystem;

struct RenderEpisodeArgs {
  std::string file;
  int episode = -1;
  std::string episodes;  // failed | all
  std::string out;
  std::string format = "gif";  // of each animation with --episodes
  int every = 1;
  int px_per_cell = 0;
  std::string maps;
};

// Draws one episode into `out`: a name with an extension is an animation (.gif or .mp4, else
// OpenAnimation refuses it), one without a folder of PNG frames. The frame count.
int RenderOne(const EpisodeView& view, const fs::path& out, const RenderEpisodeArgs& args) {
  if (out.has_extension()) return AnimateEpisode(view, out, args.every, args.px_per_cell);
  fs::create_directories(out);
  EpisodePainter painter(view, args.px_per_cell);
  int frames = 0;
  for (int t = 0; t < view.rows; ++t) {
    if (t % args.every != 0 && t != view.rows - 1) continue;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", frames++);
    WritePng(out / name, painter.Frame(t));
  }
  return frames;
}

int RunRenderEpisode(const RenderEpisodeArgs& args) {
  const h5::File file = h5::File::Open(args.file);
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> which;
  if (args.episode >= 0) {
    which.push_back(args.episode);
  } else {
    for (const auto& [k, outcome] : ListEpisodes(file))
      if (args.episodes == "all" || outcome != "success") which.push_back(k);
    if (which.empty()) {
      std::printf("no %s episodes in %s\n", args.episodes == "all" ? "" : "failed",
                  args.file.c_str());
      return 0;
    }
  }
  int frames = 0;
  for (int k : which) {
    const EpisodeView view = LoadEpisodeView(file, k, args.maps);
    const fs::path out =
        args.episode >= 0
            ? fs::path(args.out)
            : fs::path(args.out) / ("episode_" + std::to_string(k) + "." + args.format);
    const int n = RenderOne(view, out, args);
    frames += n;
    std::printf("episode %d (%s, %d pedestrians, %s): %d steps, %s; %d frames: %s\n", k,
                view.scene.c_str(), view.num_peds, view.mode.c_str(), view.rows - 1,
                view.outcome.c_str(), n, out.c_str());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (which.size() > 1) std::printf("%zu episodes, %d frames in %.1f s\n", which.size(), frames, s);
  return 0;
}

}  // namespace

void AddRenderEpisodeCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<RenderEpisodeArgs>();
  CLI::App* cmd = root.add_subcommand(
      "render-episode", "draw evaluated episodes of trajectories.h5 as a GIF, MP4 or PNG frames");
  cmd->add_option("file", args->file, "trajectories.h5 written by socnav eval --trajectories")
      ->required();
  auto* one = cmd->add_option("--episode", args->episode,
                              "episode number (the 'episode' column of episodes.csv)");
  auto* many = cmd->add_option("--episodes", args->episodes,
                               "render every failed episode, or all of them, into --out DIR")
                   ->check(CLI::IsMember({"failed", "all"}));
  one->excludes(many);
  cmd->add_option("--out", args->out,
                  "with --episode: ep.gif, ep.mp4, or a folder for PNG frames; with --episodes: "
                  "a folder")
      ->required();
  cmd->add_option("--format", args->format, "animation format with --episodes (default gif)")
      ->check(CLI::IsMember({"gif", "mp4"}));
  cmd->add_option("--every", args->every, "draw every N-th step")->check(CLI::Range(1, 100000));
  cmd->add_option("--px", args->px_per_cell, "pixels per map cell (default 4)")
      ->check(CLI::Range(0, 16));
  cmd->add_option("--maps", args->maps, "iGibson maps folder (default: the one the run used)");
  cmd->callback([args, run] {
    if (args->episode < 0 && args->episodes.empty())
      throw CLI::ValidationError("render-episode", "give --episode K or --episodes failed|all");
    *run = [args] { return RunRenderEpisode(*args); };
  });
}

}  // namespace socnav::cli
