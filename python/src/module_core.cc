// socnav._core: the BatchEnv for Python (wrapped by socnav.VectorEnv, socnav/_vector_env.py),
// maps and evaluation. No torch here: the policy is in socnav._learner.
//
// Buffers reach Python as numpy views without copies: the observations, rewards and flags of
// the last step (read-only views onto the BatchEnv's own buffers) and the final-episode arrays
// (owned here, rewritten in every step in which an episode ends). Every view holds a reference
// to the BatchEnv, so a view outliving close() or a re-seeding reset stays valid. A step
// allocates a handful of Python objects (the result tuple and dicts), none per env.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "core/error.h"
#include "engine/policies.h"
#include "envs/map_loaders.h"
#include "python/src/common.h"

namespace socnav::py {
namespace {
namespace pyb = pybind11;
using pyb::ssize_t;

// A read-only numpy view of `count` rows of `row_shape` at `data`, kept alive by `owner`.
template <class T>
pyb::array View(const T* data, std::vector<ssize_t> shape, const pyb::handle& owner,
                const char* dtype = nullptr) {
  pyb::array a(dtype ? pyb::dtype(dtype) : pyb::dtype::of<T>(), shape, data, owner);
  a.attr("setflags")(pyb::arg("write") = false);
  return a;
}

// The columns of an episode record (as in engine/records.cc) as arrays over the batch.
struct FinalInfo {
  explicit FinalInfo(int n)
      : mask(n),
        success(n),
        collision(n),
        timeout(n),
        broken(n),
        coop(n),
        steps(n),
        psv_steps(n),
        wall_contacts(n),
        random_actions(n),
        clamped_actions(n),
        peds(n),
        env(n),
        replans(n),
        discovery_replans(n),
        path_length_m(n),
        geodesic_m(n),
        min_ped_dist_m(n),
        seed(n),
        index(n),
        scene(pyb::module_::import("numpy").attr("full")(n, "", pyb::arg("dtype") = "O")) {
    const SocialMetrics none;
    ForEachSocialMetric(none, [&](const char* name, double) {
      social.emplace_back(name, pyb::array_t<double>(n));
    });
    Clear();
  }
  void Clear() {
    for (pyb::array* a : std::initializer_list<pyb::array*>{&mask,
                                                            &success,
                                                            &collision,
                                                            &timeout,
                                                            &broken,
                                                            &coop,
                                                            &steps,
                                                            &psv_steps,
                                                            &wall_contacts,
                                                            &random_actions,
                                                            &clamped_actions,
                                                            &peds,
                                                            &env,
                                                            &path_length_m,
                                                            &geodesic_m,
                                                            &min_ped_dist_m,
                                                            &replans,
                                                            &discovery_replans,
                                                            &seed,
                                                            &index})
      std::memset(a->mutable_data(), 0, size_t(a->nbytes()));
    for (auto& [name, a] : social) std::memset(a.mutable_data(), 0, size_t(a.nbytes()));
    for (ssize_t i = 0; i < scene.size(); ++i) Scene(i, pyb::str(""));
  }
  void Scene(ssize_t i, const pyb::object& name) {
    PyObject** slot = static_cast<PyObject**>(scene.mutable_data()) + i;
    PyObject* old = *slot;
    *slot = pyb::object(name).release().ptr();
    Py_XDECREF(old);
  }
  void Set(const EpisodeRecord& r, const pyb::object& scene_name) {
    const int e = r.env;
    mask.mutable_at(e) = true;
    success.mutable_at(e) = r.success;
    collision.mutable_at(e) = r.ped_collision;
    timeout.mutable_at(e) = r.timeout;
    broken.mutable_at(e) = r.broken;
    coop.mutable_at(e) = r.cooperative;
    steps.mutable_at(e) = r.steps;
    psv_steps.mutable_at(e) = r.psv_steps;
    wall_contacts.mutable_at(e) = r.wall_contacts;
    random_actions.mutable_at(e) = r.random_actions;
    clamped_actions.mutable_at(e) = r.clamped_actions;
    peds.mutable_at(e) = r.num_peds;
    env.mutable_at(e) = r.env;
    path_length_m.mutable_at(e) = r.path_length_m;
    geodesic_m.mutable_at(e) = r.geodesic_m;
    min_ped_dist_m.mutable_at(e) = r.num_peds > 0 ? r.min_ped_dist_m : -1.0;
    replans.mutable_at(e) = r.replans;
    discovery_replans.mutable_at(e) = r.discovery_replans;
    seed.mutable_at(e) = r.seed;
    index.mutable_at(e) = r.index;
    size_t k = 0;
    ForEachSocialMetric(r.social,
                        [&](const char*, double v) { social[k++].second.mutable_at(e) = v; });
    Scene(e, scene_name);
  }
  // {"success": ..., "_success": mask, ...}; copies when `copy`.
  pyb::dict Dict(bool copy) const {
    pyb::dict d;
    const pyb::object m = copy ? pyb::object(mask.attr("copy")()) : pyb::object(mask);
    auto put = [&](const char* key, const pyb::array& a) {
      d[key] = copy ? pyb::object(a.attr("copy")()) : pyb::object(a);
      d[pyb::str(std::string("_") + key)] = m;
    };
    put("scene", scene);
    put("seed", seed);
    put("index", index);
    put("env", env);
    put("peds", peds);
    put("coop", coop);
    put("success", success);
    put("collision", collision);
    put("timeout", timeout);
    put("broken", broken);
    put("steps", steps);
    put("psv_steps", psv_steps);
    put("wall_contacts", wall_contacts);
    put("random_actions", random_actions);
    put("clamped_actions", clamped_actions);
    put("path_length_m", path_length_m);
    put("geodesic_m", geodesic_m);
    put("min_ped_dist_m", min_ped_dist_m);
    put("replans", replans);
    put("discovery_replans", discovery_replans);
    for (const auto& [name, a] : social) put(name.c_str(), a);
    return d;
  }
  pyb::array_t<bool> mask, success, collision, timeout, broken, coop;
  pyb::array_t<int32_t> steps, psv_steps, wall_contacts, random_actions, clamped_actions, peds, env,
      replans, discovery_replans;
  pyb::array_t<double> path_length_m, geodesic_m, min_ped_dist_m;
  pyb::array_t<uint64_t> seed, index;
  pyb::array scene;
  // The guidelines' metrics (envs/social_metrics.h), in episodes.csv's order.
  std::vector<std::pair<std::string, pyb::array_t<double>>> social;
};

class PyBatchEnv {
 public:
  PyBatchEnv(const std::string& config, const std::vector<std::string>& overrides, int num_envs,
             int threads, const std::vector<std::string>& maps, bool copy, bool auto_reset,
             const std::string& policy_sensor, const std::string& policy)
      : config_(LoadWorldConfig(config, overrides, policy_sensor, policy)),
        maps_(maps),
        copy_(copy),
        auto_reset_(auto_reset) {
    if (num_envs < 1)
      throw ConfigError("VectorEnv: num_envs must be at least 1, got " + std::to_string(num_envs));
    if (threads < 0)
      throw ConfigError("VectorEnv: threads must be 0 (all cores) or more, got " +
                        std::to_string(threads));
    if (threads > 0) config_.env.threads = threads;
    num_envs_ = num_envs;
    Build();
  }

  // Starts an episode in every env (those of `mask` when given). A seed rebuilds the batch on
  // that seed, so the episode schedule starts over: the same seed gives the same episodes.
  pyb::tuple Reset(std::optional<uint64_t> seed, std::optional<pyb::array_t<bool>> mask) {
    CheckOpen();
    if (seed && (*seed != config_.env.seed || used_)) {
      config_.env.seed = *seed;
      Build();
    }
    {
      pyb::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      if (mask) {
        if (mask->ndim() != 1 || mask->shape(0) != num_envs_)
          throw UsageError("reset: options['reset_mask'] must be a bool array of length " +
                           std::to_string(num_envs_));
        if (!was_reset_) throw UsageError("reset: a reset_mask needs a full reset() first");
        for (int e = 0; e < num_envs_; ++e)
          if (mask->at(e)) env_->ResetEnv(e, env_->ScheduledKey(e));
      } else {
        env_->Reset();
      }
    }
    was_reset_ = used_ = true;
    return pyb::make_tuple(Obs(obs_), pyb::dict());
  }

  pyb::tuple Step(const pyb::object& actions) {
    CheckOpen();
    if (!was_reset_) throw UsageError("step: call reset() before the first step()");
    SetActions(actions);
    {
      pyb::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      env_->Step();
    }
    ++batch_steps_;
    pyb::dict infos;
    const auto& finished = env_->finished();
    if (!finished.empty()) {
      if (final_dirty_) final_info_->Clear();
      for (const EpisodeRecord& r : finished) final_info_->Set(r, SceneName(r.scene));
      final_dirty_ = true;
      const pyb::object mask =
          copy_ ? pyb::object(final_info_->mask.attr("copy")()) : pyb::object(final_info_->mask);
      infos["final_obs"] = Obs(final_obs_);
      infos["_final_obs"] = mask;
      infos["final_info"] = final_info_->Dict(copy_);
      infos["_final_info"] = mask;
    }
    return pyb::make_tuple(Obs(obs_), Copy(rewards_), Copy(terminated_), Copy(truncated_), infos);
  }

  // The actions `socnav rollout --policy random|straight` would take now (engine/policies.h).
  pyb::array TrivialActions(const std::string& policy, uint64_t seed) {
    CheckOpen();
    if (!was_reset_) throw UsageError("trivial_actions: call reset() first");
    ActTrivial(ParseTrivialPolicy(policy), *env_, seed, 0);
    pyb::array_t<float> out({ssize_t(num_envs_), ssize_t(2)});
    std::memcpy(out.mutable_data(), env_->actions(), sizeof(float) * 2 * num_envs_);
    return out;
  }

  // global.map_knowledge observed: env's belief of its map, uint8[height, width] (row = cell y)
  // with 0 unknown, 1 seen free, 2 seen occupied; None with full knowledge.
  pyb::object Belief(int e) {
    CheckOpen();
    if (!was_reset_) throw UsageError("belief: call reset() first");
    if (e < 0 || e >= num_envs_)
      throw UsageError("belief: env " + std::to_string(e) + " is not in 0.." +
                       std::to_string(num_envs_ - 1));
    std::lock_guard<std::mutex> lock(mu_);
    const MapBelief* b = env_->belief(e);
    if (!b) return pyb::none();
    pyb::array_t<uint8_t> codes({ssize_t(b->height()), ssize_t(b->width())});
    uint8_t* out = codes.mutable_data();
    for (int i = 0; i < b->width() * b->height(); ++i) out[i] = b->code(i);
    return std::move(codes);
  }

  void Close() {
    std::lock_guard<std::mutex> lock(mu_);
    env_.reset();  // views still hold it; it goes with the last of them
    owner_ = pyb::object();
    obs_ = final_obs_ = pyb::dict();
    final_info_.reset();
    closed_ = true;
  }

  bool closed() const { return closed_; }
  int num_envs() const { return num_envs_; }
  int vector_size() const { return Env().vector_size(); }
  int map_cells() const { return Env().map_cells(); }
  uint64_t seed() const { return config_.env.seed; }
  std::vector<std::string> scene_names() const { return Env().scene_names(); }
  int64_t batch_steps() const { return batch_steps_; }
  int64_t broken_resets() const { return Env().broken_resets(); }
  std::string config_yaml() const { return ConfigToYaml(config_); }
  std::string sensor_yaml() const { return ConfigToYaml(config_.sensor); }
  int threads() const { return config_.env.threads; }

 private:
  const BatchEnv& Env() const {
    if (!env_) throw UsageError("VectorEnv: the env is closed");
    return *env_;
  }
  void CheckOpen() const { Env(); }

  void Build() {
    std::shared_ptr<BatchEnv> env;
    {
      pyb::gil_scoped_release release;
      env = maps_.empty() ? std::make_shared<BatchEnv>(config_, num_envs_)
                          : std::make_shared<BatchEnv>(config_, num_envs_, maps_);
    }
    env->set_auto_reset(auto_reset_);
    std::lock_guard<std::mutex> lock(mu_);
    env_ = env;
    owner_ = pyb::capsule(new std::shared_ptr<BatchEnv>(env),
                          [](void* p) { delete static_cast<std::shared_ptr<BatchEnv>*>(p); });
    const ssize_t n = num_envs_, v = env->vector_size(), c = env->map_cells();
    auto obs = [&](const float* vec, const uint8_t* local, const uint8_t* ped) {
      pyb::dict d;
      d["vector"] = View(vec, {n, v}, owner_);
      d["local_map"] = View(local, {n, c, c}, owner_);
      d["ped_map"] = View(ped, {n, c, c}, owner_);
      return d;
    };
    obs_ = obs(env->vector_obs(), env->local_maps(), env->ped_maps());
    final_obs_ = obs(env->final_vector_obs(), env->final_local_maps(), env->final_ped_maps());
    rewards_ = View(env->rewards(), {n}, owner_);
    terminated_ = View(env->terminated(), {n}, owner_, "?");
    truncated_ = View(env->truncated(), {n}, owner_, "?");
    final_info_ = std::make_unique<FinalInfo>(num_envs_);
    final_dirty_ = false;
    scene_names_.clear();
    for (const auto& s : env->scene_names()) scene_names_.emplace(s, pyb::str(s));
    was_reset_ = used_ = false;
  }

  void SetActions(const pyb::object& actions) {
    pyb::array a = pyb::array::ensure(actions);
    if (!a) {
      PyErr_Clear();
      throw UsageError("step: actions must be an array of shape (" + std::to_string(num_envs_) +
                       ", 2)");
    }
    if (a.dtype().kind() != 'f')
      throw UsageError("step: actions must be floating point (float32 or float64), got dtype " +
                       std::string(pyb::str(a.dtype())));
    if (a.ndim() != 2 || a.shape(0) != num_envs_ || a.shape(1) != 2) {
      std::string shape;
      for (ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
      throw UsageError("step: actions must have shape (" + std::to_string(num_envs_) +
                       ", 2), got (" + shape + (a.ndim() == 1 ? ",)" : ")"));
    }
    const auto f = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(a);
    std::memcpy(env_->actions(), f.data(), sizeof(float) * 2 * num_envs_);
  }

  pyb::dict Obs(const pyb::dict& views) const {
    pyb::dict d;
    for (auto item : views)
      d[item.first] = copy_ ? pyb::object(item.second.attr("copy")())
                            : pyb::reinterpret_borrow<pyb::object>(item.second);
    return d;
  }
  // One Python string per scene, made once.
  pyb::object SceneName(const std::string& scene) {
    auto it = scene_names_.find(scene);
    if (it == scene_names_.end()) it = scene_names_.emplace(scene, pyb::str(scene)).first;
    return it->second;
  }
  pyb::object Copy(const pyb::array& a) const {
    return copy_ ? pyb::object(a.attr("copy")()) : pyb::object(a);
  }

  WorldConfig config_;
  std::vector<std::string> maps_;
  bool copy_ = false, auto_reset_ = true;
  int num_envs_ = 0;
  std::shared_ptr<BatchEnv> env_;
  std::mutex mu_;
  pyb::object owner_;
  pyb::dict obs_, final_obs_;
  pyb::array rewards_, terminated_, truncated_;
  std::unique_ptr<FinalInfo> final_info_;
  std::unordered_map<std::string, pyb::object> scene_names_;
  int64_t batch_steps_ = 0;
  bool final_dirty_ = false, was_reset_ = false, used_ = false, closed_ = false;
};

pyb::tuple LoadMapPy(const std::string& spec, const std::string& maps_dir) {
  OccupancyGrid grid;
  {
    pyb::gil_scoped_release release;
    grid = LoadMap(spec, ResolveMapsDir(maps_dir));
  }
  pyb::array_t<uint8_t> cells({ssize_t(grid.height()), ssize_t(grid.width())});
  std::memcpy(cells.mutable_data(), grid.cells().data(), grid.cells().size());
  int64_t counts[3] = {0, 0, 0};
  for (Cell c : grid.cells()) ++counts[int(c)];
  pyb::dict meta;
  meta["spec"] = spec;
  meta["width"] = grid.width();
  meta["height"] = grid.height();
  meta["resolution_m"] = grid.resolution();
  meta["origin"] = pyb::make_tuple(grid.origin().x, grid.origin().y, grid.origin().yaw);
  meta["free"] = counts[int(Cell::kFree)];
  meta["occupied"] = counts[int(Cell::kOccupied)];
  meta["unknown"] = counts[int(Cell::kUnknown)];
  return pyb::make_tuple(cells, meta);
}

}  // namespace
}  // namespace socnav::py

PYBIND11_MODULE(_core, m) {
  namespace pyb = pybind11;
  using socnav::py::PyBatchEnv;
  m.doc() = "socnav's batched environment (use socnav.VectorEnv)";
  socnav::py::DefineCommon(m);
  pyb::class_<PyBatchEnv>(m, "BatchEnv")
      .def(pyb::init<const std::string&, const std::vector<std::string>&, int, int,
                     const std::vector<std::string>&, bool, bool, const std::string&,
                     const std::string&>(),
           pyb::arg("config"), pyb::arg("overrides"), pyb::arg("num_envs"), pyb::arg("threads"),
           pyb::arg("maps"), pyb::arg("copy"), pyb::arg("auto_reset"),
           pyb::arg("policy_sensor") = "", pyb::arg("policy") = "")
      .def("reset", &PyBatchEnv::Reset, pyb::arg("seed") = pyb::none(),
           pyb::arg("mask") = pyb::none())
      .def("step", &PyBatchEnv::Step, pyb::arg("actions"))
      .def("trivial_actions", &PyBatchEnv::TrivialActions, pyb::arg("policy"), pyb::arg("seed") = 0)
      .def("belief", &PyBatchEnv::Belief, pyb::arg("env"))
      .def("close", &PyBatchEnv::Close)
      .def_property_readonly("closed", &PyBatchEnv::closed)
      .def_property_readonly("num_envs", &PyBatchEnv::num_envs)
      .def_property_readonly("vector_size", &PyBatchEnv::vector_size)
      .def_property_readonly("map_cells", &PyBatchEnv::map_cells)
      .def_property_readonly("seed", &PyBatchEnv::seed)
      .def_property_readonly("threads", &PyBatchEnv::threads)
      .def_property_readonly("scene_names", &PyBatchEnv::scene_names)
      .def_property_readonly("batch_steps", &PyBatchEnv::batch_steps)
      .def_property_readonly("broken_resets", &PyBatchEnv::broken_resets)
      .def_property_readonly("config_yaml", &PyBatchEnv::config_yaml)
      .def_property_readonly("sensor_yaml", &PyBatchEnv::sensor_yaml);
  m.def("load_map", &socnav::py::LoadMapPy, pyb::arg("spec"), pyb::arg("maps_dir") = "");
}
