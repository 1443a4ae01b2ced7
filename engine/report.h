#pragma once
// The evaluation report (`socnav report`): one self-contained HTML file, no script and no
// network, with inline SVG plots and GIF animations. For each eval folder (summary.json,
// episodes.csv, and trajectories.h5 when run with --trajectories), side by side:
//   - SR, CO and TO by scene, by pedestrian count and by mode, as bar charts and a table;
//   - the guidelines' metrics (envs/social_metrics.h) of each planner;
//   - the failure kinds (collision or time-out, by mode) with a few animated episodes of each.
// For a training run folder (validation.jsonl, metrics.jsonl): the learning curves, validation
// SR against env steps and wall-clock, the losses and alpha.
#include <filesystem>
#include <string>
#include <vector>

namespace socnav {

struct ReportOptions {
  std::vector<std::filesystem::path> dirs;  // eval folders and training run folders
  int examples_per_kind = 2;                // animated episodes per failure kind and planner
  int every = 2;                            // draw every N-th step of an animation
  int px_per_cell = 2;                      // animation scale
  std::string maps_dir;                     // where to reload maps (default: as recorded)
};

// The page. InputError for a folder that is neither an eval folder nor a training run.
std::string BuildReport(const ReportOptions& options);

// RFC 4648 base64, for inline images.
std::string Base64(const std::string& bytes);

}  // namespace socnav
