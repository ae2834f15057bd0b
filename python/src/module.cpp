// priorlab._priorlab: the C++ side of the Python package (python/priorlab/). It loads the
// host's plugin registry and exposes environments of any loaded plugin, and the demonstration
// file reader; priorlab/env.py wraps an environment in the Gymnasium API.
//
// Observations: each reset and step writes straight into a new numpy array (the one copy the
// environment makes anyway), so an array handed to Python stays valid after the next step and
// nothing is copied twice. The GIL is released while the environment steps.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/json_util.h"
#include "core/plugin_registry.h"
#include "priorlab/demo_file.h"
#include "priorlab/environment.h"

namespace py = pybind11;
using priorlab::json;

namespace {

// Plugins' warnings and errors go to stderr, as the host's tools print them.
struct StderrLog : priorlab::Log {
  void write(priorlab::LogLevel level, const std::string& source, const std::string& message) override {
    if (level >= priorlab::LogLevel::warning)
      std::fprintf(stderr, "%s: %s\n", source.c_str(), message.c_str());
  }
};

// The process's registry. Never destroyed: unloading a plugin library while Python still holds
// one of its environments (at interpreter exit, in any order) would run code that is gone.
priorlab::PluginRegistry* registry = nullptr;
std::mutex registry_mutex;

priorlab::PluginRegistry& loaded_registry() {
  if (!registry)
    throw std::runtime_error("priorlab: no plugins loaded (call priorlab._priorlab.load_plugins)");
  return *registry;
}

std::vector<std::string> load_plugins(const std::vector<std::string>& folders) {
  std::lock_guard<std::mutex> lock(registry_mutex);
  if (!registry) registry = new priorlab::PluginRegistry();
  registry->load_directories(folders);
  return registry->errors();
}

py::list components() {
  py::list out;
  for (const auto* c : loaded_registry().components()) {
    py::dict d;
    d["kind"] = priorlab::to_string(c->kind);
    d["name"] = c->name;
    d["description"] = c->description;
    d["library"] = c->library;
    d["library_version"] = c->library_version;
    d["schema"] = c->schema.document().dump();
    out.append(d);
  }
  return out;
}

py::dtype numpy_dtype(priorlab::DType type) {
  return type == priorlab::DType::uint8 ? py::dtype::of<std::uint8_t>() : py::dtype::of<float>();
}

py::dict dynamics_dict(const priorlab::Dynamics& d) {
  py::dict out;
  out["valid"] = d.valid;
  out["speed"] = d.speed;
  out["accel"] = d.accel;
  out["jerk"] = d.jerk;
  out["yaw_rate"] = d.yaw_rate;
  out["curvature"] = d.curvature;
  return out;
}

py::dict vehicle_dict(const priorlab::VehicleState& v) {
  py::dict out;
  out["id"] = v.id;
  out["x"] = v.x;
  out["y"] = v.y;
  out["heading"] = v.heading;
  out["speed"] = v.speed;
  out["length"] = v.length;
  out["width"] = v.width;
  out["lane"] = v.lane;
  out["lane_index"] = v.lane_index;
  out["road"] = v.road;
  return out;
}

// One environment of a loaded plugin.
class NativeEnv {
 public:
  NativeEnv(const std::string& name, const std::string& config_json) {
    json block = config_json.empty() ? json::object() : json::parse(config_json);
    if (!block.is_object()) throw priorlab::UserError("config: expected a JSON object");
    block["name"] = name;
    static StderrLog log;
    priorlab::Context ctx;
    ctx.log = &log;
    ctx.factory = &loaded_registry();
    env_ =
        loaded_registry().create_as<priorlab::Environment>(priorlab::ComponentKind::environment, block, ctx);
    resolved_ = loaded_registry().resolve(priorlab::ComponentKind::environment, block, &problems_).as_block();
  }
  ~NativeEnv() { close(); }

  py::dict spec() const {
    const priorlab::EnvSpec& s = env_->spec();
    py::dict d;
    d["name"] = s.name;
    d["obs_shape"] = s.obs_shape;
    d["obs_dtype"] = priorlab::to_string(s.obs_dtype);
    d["action_dim"] = s.action_dim;
    d["action_low"] = s.action_low;
    d["action_high"] = s.action_high;
    d["action_names"] = s.action_names;
    d["max_episode_steps"] = s.max_episode_steps;
    d["step_seconds"] = s.step_seconds;
    d["train_flows"] = s.train_flows;
    d["test_flows"] = s.test_flows;
    d["config"] = resolved_.dump();
    return d;
  }

  py::array reset(std::uint64_t seed, const std::string& split, int flow) {
    if (split != "train" && split != "test")
      throw priorlab::UserError("split: '" + split + "' is not train or test");
    priorlab::ResetOptions options;
    options.seed = seed;
    options.split = split == "test" ? priorlab::Split::test : priorlab::Split::train;
    options.flow = flow;
    py::array obs = new_obs();
    void* out = obs.mutable_data();
    {
      py::gil_scoped_release release;
      env_->reset(options, out);
    }
    return obs;
  }

  py::tuple step(py::array_t<float, py::array::c_style | py::array::forcecast> action) {
    const int dim = env_->spec().action_dim;
    if (action.size() != dim)
      throw priorlab::UserError("action: expected " + std::to_string(dim) + " values, got " +
                                std::to_string(action.size()));
    py::array obs = new_obs();
    void* out = obs.mutable_data();
    const float* a = action.data();
    priorlab::StepResult r;
    {
      py::gil_scoped_release release;
      r = env_->step(a, out);
    }
    return py::make_tuple(obs, r.reward, r.terminated, r.truncated, priorlab::to_string(r.outcome),
                          dynamics_dict(r.dynamics));
  }

  py::dict scene() const {
    const priorlab::Scene& s = env_->scene();
    py::dict d;
    d["time"] = s.time;
    d["ego"] = vehicle_dict(s.ego);
    py::list others;
    for (const auto& v : s.others) others.append(vehicle_dict(v));
    d["others"] = others;
    d["state"] = s.state;
    // The task's own part (Scene::facts, Scene::lists and Scene::names), by the environment's keys.
    d["facts"] = s.facts;
    d["lists"] = s.lists;
    d["names"] = s.names;
    return d;
  }

  py::object render_top_view(int width, int height) const {
    py::array_t<std::uint8_t> rgb({height, width, 3});
    std::uint8_t* out = rgb.mutable_data();
    bool drawn;
    {
      py::gil_scoped_release release;
      drawn = env_->render_top_view(width, height, out);
    }
    if (!drawn) return py::none();
    return std::move(rgb);
  }

  std::map<std::string, double> profile() const { return env_->profile(); }
  void reset_profile() { env_->reset_profile(); }

  void close() {
    if (env_ && !closed_) env_->close();
    closed_ = true;
  }

 private:
  py::array new_obs() const {
    const priorlab::EnvSpec& s = env_->spec();
    std::vector<py::ssize_t> shape(s.obs_shape.begin(), s.obs_shape.end());
    return py::array(numpy_dtype(s.obs_dtype), shape);
  }

  std::shared_ptr<priorlab::Environment> env_;
  json resolved_;
  std::vector<priorlab::SchemaError> problems_;
  bool closed_ = false;
};

// A demonstration file as numpy arrays: {"info": {...}, "episodes": [{attrs, "obs", "actions", "rewards",
// "dones", "rewards_recomputed"}]} (a format 1 file's rewards recomputed: demo_file.h).
py::dict read_demos(const std::string& path, bool with_obs) {
  priorlab::DemoReader reader(path);
  const priorlab::DemoFileInfo& info = reader.info();
  py::dict d;
  py::dict meta;
  meta["format_version"] = info.format_version;
  meta["env"] = info.env;
  meta["demonstrator"] = info.demonstrator;
  meta["style"] = info.style;
  meta["obs_dtype"] = priorlab::to_string(info.obs_dtype);
  meta["obs_shape"] = info.obs_shape;
  meta["action_low"] = info.action_low;
  meta["action_high"] = info.action_high;
  meta["action_names"] = info.action_names;
  meta["attempts"] = info.attempts;
  meta["episodes"] = info.episodes;
  d["info"] = meta;
  py::list episodes;
  for (int i = 0; i < info.episodes; ++i) {
    priorlab::DemoEpisode e = with_obs ? reader.episode(i) : reader.episode_header(i);
    py::dict ep;
    ep["index"] = i;
    ep["scenario"] = e.scenario;
    ep["style"] = e.style;
    ep["flow"] = e.flow;
    ep["seed"] = e.seed;
    ep["success"] = e.success;
    ep["length"] = e.length;
    if (with_obs) {
      std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(e.length)};
      for (auto s : info.obs_shape) shape.push_back(static_cast<py::ssize_t>(s));
      py::array obs(numpy_dtype(info.obs_dtype), shape);
      std::memcpy(obs.mutable_data(), e.obs.data(), e.obs.size());
      ep["obs"] = obs;
      py::array_t<float> actions(
          {static_cast<py::ssize_t>(e.length), static_cast<py::ssize_t>(info.action_dim())});
      std::memcpy(actions.mutable_data(), e.actions.data(), e.actions.size() * sizeof(float));
      ep["actions"] = actions;
      py::array_t<float> rewards(static_cast<py::ssize_t>(e.length));
      std::memcpy(rewards.mutable_data(), e.rewards.data(), e.rewards.size() * sizeof(float));
      ep["rewards"] = rewards;
      py::array_t<std::uint8_t> dones(static_cast<py::ssize_t>(e.length));
      std::memcpy(dones.mutable_data(), e.dones.data(), e.dones.size());
      ep["dones"] = dones;
      ep["rewards_recomputed"] = e.rewards_recomputed;
    }
    episodes.append(ep);
  }
  d["episodes"] = episodes;
  return d;
}

}  // namespace

PYBIND11_MODULE(_priorlab, m) {
  m.doc() = "priorlab's C++ side: plugin environments and demonstration files (use the priorlab package)";
  // The host's one-line errors (UserError: bad config, unknown component) become ValueError.
  py::register_exception<priorlab::UserError>(m, "UserError", PyExc_ValueError);
  m.def("load_plugins", &load_plugins, py::arg("folders"),
        "Loads every plugin library in these folders; returns the load errors so far");
  m.def("components", &components,
        "The loaded components: kind, name, description, library, library_version, schema (JSON)");
  m.def(
      "read_demos", &read_demos, py::arg("path"), py::arg("with_obs") = true,
      "A demonstration file: its attributes and each episode's (with obs and actions unless with_obs=False)");
  py::class_<NativeEnv>(m, "NativeEnv")
      .def(py::init<const std::string&, const std::string&>(), py::arg("name"), py::arg("config_json") = "")
      .def("spec", &NativeEnv::spec)
      .def("reset", &NativeEnv::reset, py::arg("seed"), py::arg("split") = "train", py::arg("flow") = -1)
      .def("step", &NativeEnv::step, py::arg("action"))
      .def("scene", &NativeEnv::scene)
      .def("render_top_view", &NativeEnv::render_top_view, py::arg("width"), py::arg("height"))
      .def("profile", &NativeEnv::profile)
      .def("reset_profile", &NativeEnv::reset_profile)
      .def("close", &NativeEnv::close);
}
