// socnav._learner: a trained SAC checkpoint as a batch policy (wrapped by socnav.Policy), and
// `evaluate` with the sac:/sac-sample: local planners registered. The only extension that links
// torch; `import socnav` does not load it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>

#include "core/error.h"
#include "learner/replay.h"
#include "learner/sac.h"
#include "learner/sac_planner.h"
#include "learner/train.h"
#include "python/src/common.h"

namespace socnav::py {
namespace {
namespace pyb = pybind11;
using pyb::ssize_t;

void ApplyThreadsOnce(int threads) {
  static std::once_flag once;
  std::call_once(once, [threads] { ApplyTorchThreads(threads); });
}

class PyPolicy {
 public:
  PyPolicy(const std::string& checkpoint, bool sample, uint64_t seed, const std::string& device,
           int threads)
      : name_((sample ? "sac-sample:" : "sac:") + checkpoint), sample_(sample) {
    ApplyThreadsOnce(threads);
    pyb::gil_scoped_release release;
    policy_ = SacPolicy::FromCheckpoint(checkpoint, device);
    policy_->set_noise(seed, 0);
  }

  // As `sac:` does on its first batch: the env's observation must be the checkpoint's.
  void Check(int map_cells, int vector_size, const std::string& sensor_yaml) const {
    const std::string diff =
        ObservationMismatch(policy_->spec(), ObsSpec(map_cells, vector_size, sensor_yaml));
    if (!diff.empty())
      throw ConfigError(
          name_ + ": the checkpoint was trained on another observation (" + diff +
          "); build the env with VectorEnv(policy=...) or pass the sensor.* settings it was "
          "trained with");
  }

  pyb::array_t<float> Act(const pyb::dict& obs, std::optional<bool> sample) {
    const ObsSpec& spec = policy_->spec();
    const auto vector = Field<float>(obs, "vector", {spec.vector_size});
    const ssize_t n = vector.shape(0);
    const auto local = Field<uint8_t>(obs, "local_map", {spec.map_cells, spec.map_cells}, n);
    const auto ped = Field<uint8_t>(obs, "ped_map", {spec.map_cells, spec.map_cells}, n);
    pyb::array_t<float> actions({n, ssize_t(2)});
    ObsView view;
    view.local_maps = local.data();
    view.ped_maps = ped.data();
    view.vector_obs = vector.data();
    float* out = actions.mutable_data();
    const bool deterministic = !sample.value_or(sample_);
    {
      pyb::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      if (n > 0) policy_->Act(view, int(n), deterministic, out);
    }
    return actions;
  }

  pyb::tuple Spec() const {
    const ObsSpec& s = policy_->spec();
    return pyb::make_tuple(s.map_cells, s.vector_size, s.sensor);
  }
  std::string encoder() const { return policy_->config().encoder; }
  std::string name() const { return name_; }

 private:
  // obs[key] as a C-contiguous [n, row...] array of T (converted when it is another float or
  // integer type of the same kind); UsageError naming the key otherwise.
  template <class T>
  static pyb::array_t<T, pyb::array::c_style> Field(const pyb::dict& obs, const char* key,
                                                    std::vector<int> row, ssize_t n = -1) {
    std::string want = "(" + (n < 0 ? std::string("N") : std::to_string(n));
    for (int r : row) want += ", " + std::to_string(r);
    want += ")";
    if (!obs.contains(key))
      throw UsageError(std::string("Policy: the observation has no '") + key + "'");
    pyb::array a = pyb::array::ensure(obs[key]);
    if (!a) {
      PyErr_Clear();
      throw UsageError(std::string("Policy: obs['") + key + "'] is not an array");
    }
    const char kind = a.dtype().kind();
    const bool ok_kind = std::is_floating_point_v<T> ? kind == 'f' : (kind == 'u' || kind == 'i');
    bool ok_shape = a.ndim() == ssize_t(row.size()) + 1 && (n < 0 || a.shape(0) == n);
    for (size_t i = 0; ok_shape && i < row.size(); ++i) ok_shape = a.shape(i + 1) == row[i];
    if (!ok_kind || !ok_shape) {
      std::string got = "(";
      for (ssize_t i = 0; i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
      got += a.ndim() == 1 ? ",)" : ")";
      throw UsageError(std::string("Policy: obs['") + key + "'] must be " +
                       (std::is_floating_point_v<T> ? "float32" : "uint8") + " of shape " + want +
                       " for this checkpoint, got " + std::string(pyb::str(a.dtype())) + " " + got);
    }
    return pyb::array_t<T, pyb::array::c_style | pyb::array::forcecast>::ensure(a);
  }

  std::string name_;
  bool sample_ = false;
  std::unique_ptr<SacPolicy> policy_;
  std::mutex mu_;
};

}  // namespace
}  // namespace socnav::py

PYBIND11_MODULE(_learner, m) {
  namespace pyb = pybind11;
  using socnav::py::PyPolicy;
  m.doc() = "socnav's SAC policy (use socnav.Policy); links libtorch";
  socnav::py::DefineCommon(m);
  socnav::RegisterSacLocalPolicy();
  pyb::class_<PyPolicy>(m, "Policy")
      .def(pyb::init<const std::string&, bool, uint64_t, const std::string&, int>(),
           pyb::arg("checkpoint"), pyb::arg("sample") = false, pyb::arg("seed") = 0,
           pyb::arg("device") = "", pyb::arg("threads") = 1)
      .def("check", &PyPolicy::Check, pyb::arg("map_cells"), pyb::arg("vector_size"),
           pyb::arg("sensor_yaml"))
      .def("act", &PyPolicy::Act, pyb::arg("obs"), pyb::arg("sample") = pyb::none())
      .def_property_readonly("spec", &PyPolicy::Spec)
      .def_property_readonly("encoder", &PyPolicy::encoder)
      .def_property_readonly("name", &PyPolicy::name);
}
