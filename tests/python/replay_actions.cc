// The C++ side of test_alignment.py: steps a BatchEnv with the actions in a file and writes
// everything a Python loop sees, so the test can compare the two bit for bit.
//
//   socnav_py_replay <config.yaml or ""> <num_envs> <seed> <actions.f32> <out_dir> [key=value...]
//
// actions.f32: float32 [T, num_envs, 2]. Writes into out_dir, one raw file per buffer, rows of
// every step after the reset: vector.f32 [T+1, N, V], local.u8 / ped.u8 [T+1, N, C, C] (row 0:
// the reset), reward.f32 / terminated.u8 / truncated.u8 [T, N], final_vector.f32 [T, N, V],
// final_local.u8 / final_ped.u8 [T, N, C, C] (rows of envs that did not end are zero), and
// records.jsonl (the episodes that ended, in order).
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "engine/records.h"
#include "envs/batch_env.h"

namespace {

void Append(const std::filesystem::path& path, const void* data, size_t bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::app);
  out.write(static_cast<const char*>(data), std::streamsize(bytes));
  if (!out) throw socnav::InputError(path.string(), "cannot write");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: %s config num_envs seed actions.f32 out_dir [key=value...]\n",
                 argv[0]);
    return 2;
  }
  try {
    namespace fs = std::filesystem;
    const std::vector<std::string> overrides(argv + 6, argv + argc);
    socnav::WorldConfig config = socnav::LoadConfig<socnav::WorldConfig>(argv[1], overrides);
    const int n = std::stoi(argv[2]);
    config.env.seed = std::stoull(argv[3]);
    const fs::path out = argv[5];
    fs::create_directories(out);
    std::ifstream in(argv[4], std::ios::binary | std::ios::ate);
    if (!in) throw socnav::InputError(argv[4], "no such file");
    std::vector<float> actions(size_t(in.tellg()) / sizeof(float));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(actions.data()),
            std::streamsize(actions.size() * sizeof(float)));
    const size_t steps = actions.size() / (2 * size_t(n));

    socnav::BatchEnv env(config, n);
    const size_t v = size_t(env.vector_size()) * n;
    const size_t cells = size_t(env.map_cells()) * env.map_cells() * n;
    auto write_obs = [&] {
      Append(out / "vector.f32", env.vector_obs(), v * sizeof(float));
      Append(out / "local.u8", env.local_maps(), cells);
      Append(out / "ped.u8", env.ped_maps(), cells);
    };
    env.Reset();
    write_obs();
    std::ofstream records(out / "records.jsonl");
    std::vector<float> final_vector(v);
    std::vector<uint8_t> final_local(cells), final_ped(cells);
    const size_t vrow = env.vector_size(), crow = cells / n;
    for (size_t t = 0; t < steps; ++t) {
      std::memcpy(env.actions(), &actions[t * 2 * n], sizeof(float) * 2 * n);
      env.Step();
      write_obs();
      Append(out / "reward.f32", env.rewards(), n * sizeof(float));
      Append(out / "terminated.u8", env.terminated(), n);
      Append(out / "truncated.u8", env.truncated(), n);
      std::fill(final_vector.begin(), final_vector.end(), 0.f);
      std::fill(final_local.begin(), final_local.end(), 0);
      std::fill(final_ped.begin(), final_ped.end(), 0);
      for (const socnav::EpisodeRecord& r : env.finished()) {
        const size_t e = size_t(r.env);
        std::memcpy(&final_vector[e * vrow], env.final_vector_obs() + e * vrow,
                    vrow * sizeof(float));
        std::memcpy(&final_local[e * crow], env.final_local_maps() + e * crow, crow);
        std::memcpy(&final_ped[e * crow], env.final_ped_maps() + e * crow, crow);
        records << socnav::RecordToJson(r).dump() << "\n";
      }
      Append(out / "final_vector.f32", final_vector.data(), v * sizeof(float));
      Append(out / "final_local.u8", final_local.data(), cells);
      Append(out / "final_ped.u8", final_ped.data(), cells);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav_py_replay: error: %s\n", e.what());
    return 2;
  }
}
