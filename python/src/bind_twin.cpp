// slowfeat.TwinEnv, slowfeat.TwinVecEnv and the configuration functions: the twin of
// host_sim (sim::Env, sim::VecEnv, sim::EpisodeSource) in the Gymnasium API shape, with
// configurations as the JSON-compatible dicts of the configuration files.
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.h"
#include "py_json.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/sim/config_files.h"
#include "slowfeat/sim/config_json.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"
#include "slowfeat/sim/episode_source.h"
#include "slowfeat/sim/vec_env.h"

namespace sf {
namespace py_bind {

namespace {

py::object config_to_python(const sim::Config& c) { return json_to_python(sim::config_to_json_value(c)); }

sim::Config config_from_python(const py::handle& value, const std::string& what) {
  return sim::config_from_json_value(python_to_json(value, what), what);
}

py::list configs_to_python(const std::vector<sim::Config>& configs) {
  py::list out;
  for (const sim::Config& c : configs) out.append(config_to_python(c));
  return out;
}

// The `configs` argument of the environments: None (fresh sampled configurations), the path
// of a configuration file, or a sequence of configuration dicts; all of `task`.
std::vector<sim::Config> configs_argument(const py::handle& configs, sim::Task task, const std::string& who) {
  if (configs.is_none()) return {};
  const py::module_ os = py::module_::import("os");
  if (py::isinstance<py::str>(configs) || py::isinstance(configs, os.attr("PathLike"))) {
    const std::string path = py::str(os.attr("fspath")(configs)).cast<std::string>();
    sim::Task file_task;
    std::vector<sim::Config> out = sim::load_configs(path, &file_task);
    if (file_task != task)
      throw py::value_error(who + ": " + path + " holds " + sim::task_name(file_task) + " configurations, task is " +
                            sim::task_name(task));
    if (out.empty()) throw py::value_error(who + ": " + path + " holds no configurations");
    return out;
  }
  if (py::isinstance<py::dict>(configs) || !py::isinstance<py::sequence>(configs))
    throw py::type_error(who + ": configs must be None, a configuration file path or a sequence of configuration dicts");
  std::vector<sim::Config> out;
  size_t i = 0;
  for (const py::handle item : configs) {
    out.push_back(config_from_python(item, "configs[" + std::to_string(i) + "]"));
    ++i;
  }
  if (out.empty()) throw py::value_error(who + ": configs is empty (pass None for fresh sampled configurations)");
  return out;
}

// Keys of the info dict, created once (the dict is rebuilt every step).
struct InfoKeys {
  py::str step{"step"}, episode{"episode"}, tip{"tip"}, goal{"goal"}, obstacle{"obstacle"},
      obstacle_angle{"obstacle_angle"}, joints{"joints"}, d_tip_goal{"d_tip_goal"},
      d_tip_obstacle{"d_tip_obstacle"}, clearance{"clearance"}, path_blocked{"path_blocked"},
      distractors{"distractors"};
};
const InfoKeys& info_keys() {
  static const InfoKeys* keys = new InfoKeys();  // lives as long as the interpreter: never freed
  return *keys;
}

py::tuple pair(sim::Vec2 p) { return py::make_tuple(p.x, p.y); }

py::dict info_dict(const sim::Info& info, uint64_t episode) {
  const InfoKeys& k = info_keys();
  py::dict d;
  d[k.step] = info.step;
  d[k.episode] = episode;
  d[k.tip] = pair(info.tip);
  d[k.goal] = pair(info.goal);
  d[k.obstacle] = pair(info.obstacle);
  d[k.obstacle_angle] = info.obstacle_angle;
  d[k.joints] = py::make_tuple(info.joints[0], info.joints[1], info.joints[2], info.joints[3], info.joints[4],
                               info.joints[5]);
  d[k.d_tip_goal] = info.d_tip_goal;
  d[k.d_tip_obstacle] = info.d_tip_obstacle;
  d[k.clearance] = info.clearance;
  d[k.path_blocked] = info.path_blocked;
  d[k.distractors] = py::make_tuple(pair(info.distractors[0]), pair(info.distractors[1]), pair(info.distractors[2]));
  return d;
}

py::array frame_copy(const uint8_t* frame, size_t count) {
  std::vector<py::ssize_t> shape{sim::kFrameSize, sim::kFrameSize, sim::kFrameChannels};
  if (count != 1) shape.insert(shape.begin(), static_cast<py::ssize_t>(count));
  py::array_t<uint8_t> a(shape);
  std::memcpy(a.mutable_data(), frame, count * sim::kFrameBytes);
  return std::move(a);
}

class TwinEnv {
 public:
  TwinEnv(const std::string& task, const py::object& configs, uint64_t seed)
      : task_(sim::parse_task(task, "task")), source_(task_, configs_argument(configs, task_, "TwinEnv"), seed) {}

  py::tuple reset(std::optional<uint64_t> seed, const py::object& options) {
    const ExclusiveUse use(busy_, "TwinEnv.reset");
    // Options are read before anything changes: a bad one leaves the environment as it was.
    std::optional<sim::Config> chosen;
    if (!options.is_none()) {
      if (!py::isinstance<py::dict>(options)) throw py::type_error("TwinEnv.reset: options must be a dict or None");
      for (const auto& kv : py::reinterpret_borrow<py::dict>(options)) {
        const std::string key = py::str(kv.first).cast<std::string>();
        if (chosen) throw py::value_error("TwinEnv.reset: give one of options 'config' and 'config_index'");
        if (key == "config") {
          chosen = config_from_python(kv.second, "options['config']");
          if (chosen->task != task_)
            throw py::value_error(std::string("TwinEnv.reset: options['config'] is a ") + sim::task_name(chosen->task) +
                                  " configuration, the environment's task is " + sim::task_name(task_));
        } else if (key == "config_index") {
          const std::vector<sim::Config>& list = source_.configs();
          if (list.empty())
            throw py::value_error("TwinEnv.reset: options['config_index'] needs an environment made with configs");
          const int64_t i = kv.second.cast<int64_t>();
          if (i < 0 || static_cast<uint64_t>(i) >= list.size())
            throw py::index_error("TwinEnv.reset: options['config_index'] = " + std::to_string(i) + " outside 0.." +
                                  std::to_string(list.size() - 1));
          chosen = list[static_cast<size_t>(i)];
        } else {
          throw py::value_error("TwinEnv.reset: unknown option '" + key + "' (known: config, config_index)");
        }
      }
    }
    if (seed) source_.restart(*seed);
    sim::Episode e = source_.next();
    if (chosen) e.config = *chosen;
    {
      const py::gil_scoped_release nogil;
      env_.reset(e.config, e.seed);
    }
    episode_ = e;
    return py::make_tuple(frame_copy(env_.frame().data(), 1), info_dict(env_.info(), e.index));
  }

  py::tuple step(int action) {
    const ExclusiveUse use(busy_, "TwinEnv.step");
    double reward = 0;
    bool terminated = false, truncated = false;
    {
      const py::gil_scoped_release nogil;
      const sim::StepResult r = env_.step(action);
      reward = r.reward;
      terminated = r.terminated;
      truncated = r.truncated;
    }
    return py::make_tuple(frame_copy(env_.frame().data(), 1), reward, terminated, truncated,
                          info_dict(env_.info(), episode_->index));
  }

  py::array render() const {
    if (!episode_) throw std::logic_error("TwinEnv.render: call reset() first");
    return frame_copy(env_.frame().data(), 1);
  }

  std::string task() const { return sim::task_name(task_); }
  uint64_t seed() const { return source_.seed(); }
  py::object episode() const { return episode_ ? py::object(py::int_(episode_->index)) : py::object(py::none()); }
  py::object episode_seed() const { return episode_ ? py::object(py::int_(episode_->seed)) : py::object(py::none()); }
  py::object config() const { return episode_ ? config_to_python(episode_->config) : py::none(); }
  py::object configs() const {
    return source_.configs().empty() ? py::object(py::none()) : py::object(configs_to_python(source_.configs()));
  }

 private:
  sim::Task task_;
  sim::EpisodeSource source_;
  sim::Env env_;
  std::optional<sim::Episode> episode_;
  std::atomic<bool> busy_{false};
};

// One output of the batch: a name, its numpy dtype and shape, and where it lives.
struct BatchField {
  const char* name;
  py::dtype dtype;
  std::vector<py::ssize_t> shape;
  const void* data;
};

std::vector<BatchField> batch_fields(const sim::VecBatch& b, size_t n) {
  const auto s = static_cast<py::ssize_t>(n);
  const py::dtype f8 = py::dtype::of<double>(), boolean("?");
  return {
      {"obs", py::dtype::of<uint8_t>(), {s, sim::kFrameSize, sim::kFrameSize, sim::kFrameChannels}, b.frames.data()},
      {"reward", f8, {s}, b.reward.data()},
      {"terminated", boolean, {s}, b.terminated.data()},
      {"truncated", boolean, {s}, b.truncated.data()},
      {"step", py::dtype::of<int32_t>(), {s}, b.step.data()},
      {"episode", py::dtype::of<int64_t>(), {s}, b.episode.data()},
      {"tip", f8, {s, 2}, b.tip.data()},
      {"goal", f8, {s, 2}, b.goal.data()},
      {"obstacle", f8, {s, 2}, b.obstacle.data()},
      {"obstacle_angle", f8, {s}, b.obstacle_angle.data()},
      {"joints", f8, {s, 6}, b.joints.data()},
      {"d_tip_goal", f8, {s}, b.d_tip_goal.data()},
      {"d_tip_obstacle", f8, {s}, b.d_tip_obstacle.data()},
      {"clearance", f8, {s}, b.clearance.data()},
      {"path_blocked", boolean, {s}, b.path_blocked.data()},
      {"distractors", f8, {s, sim::kNumDistractors, 2}, b.distractors.data()},
  };
}
constexpr size_t kFirstInfoField = 4;  // obs, reward, terminated, truncated come first

class TwinVecEnv {
 public:
  TwinVecEnv(size_t n, const std::string& task, const py::object& configs, uint64_t seed, uint32_t threads, bool copy)
      : copy_(copy) {
    if (n < 1) throw py::value_error("TwinVecEnv: num_envs must be at least 1");
    if (threads < 1) throw py::value_error("TwinVecEnv: threads must be at least 1");
    const sim::Task t = sim::parse_task(task, "task");
    if (threads > 1) pool_ = std::make_unique<host::ThreadPool>(threads);
    vec_ = std::make_shared<sim::VecEnv>(n, sim::EpisodeSource(t, configs_argument(configs, t, "TwinVecEnv"), seed),
                                         pool_.get());
    // The batch never moves: its views are made once, kept alive by a capsule that shares
    // the VecEnv (so a view may outlive this object without dangling).
    auto* keep = new std::shared_ptr<sim::VecEnv>(vec_);
    const py::capsule owner(keep, [](void* p) { delete static_cast<std::shared_ptr<sim::VecEnv>*>(p); });
    for (const BatchField& f : batch_fields(vec_->batch(), n)) {
      py::array view(f.dtype, f.shape, {}, f.data, owner);
      view.attr("setflags")(py::arg("write") = false);
      views_.push_back(view);
      names_.emplace_back(f.name);
    }
  }

  py::tuple reset(std::optional<uint64_t> seed, const py::object& options) {
    check_open();
    if (!options.is_none() && !(py::isinstance<py::dict>(options) && py::len(options) == 0))
      throw py::value_error("TwinVecEnv.reset: options are not supported (give None)");
    const ExclusiveUse use(busy_, "TwinVecEnv.reset");
    {
      const py::gil_scoped_release nogil;
      if (seed) {
        vec_->reset(*seed);
      } else {
        vec_->reset();
      }
    }
    started_ = true;
    return py::make_tuple(output(0), infos());
  }

  py::tuple step(const py::handle& actions) {
    check_open();
    const size_t n = vec_->size();
    if (!py::isinstance<py::array>(actions) && !py::isinstance<py::sequence>(actions))
      throw py::type_error("TwinVecEnv.step: actions must be an array of " + std::to_string(n) + " integers");
    const py::array a = py::array::ensure(actions);
    if (!a || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
      throw py::type_error("TwinVecEnv.step: actions must be integers, got " + (a ? describe(a) : std::string("?")));
    if (a.ndim() != 1 || static_cast<size_t>(a.shape(0)) != n)
      throw py::value_error("TwinVecEnv.step: expected " + std::to_string(n) + " actions, got " + describe(a));
    const py::array_t<int64_t, py::array::forcecast> values(a);
    actions_.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const int64_t v = values.at(static_cast<py::ssize_t>(i));
      if (v < 0 || v >= sim::kNumActions)
        throw py::value_error("TwinVecEnv.step: action " + std::to_string(v) + " of environment " + std::to_string(i) +
                              " outside 0..8");
      actions_[i] = static_cast<int>(v);
    }
    const ExclusiveUse use(busy_, "TwinVecEnv.step");
    {
      const py::gil_scoped_release nogil;
      vec_->step(actions_.data());
    }
    return py::make_tuple(output(0), output(1), output(2), output(3), infos());
  }

  py::array render() const {
    check_open();
    return frame_copy(vec_->batch().frames.data(), vec_->size());
  }

  void close() {
    closed_ = true;
    pool_.reset();
  }

  size_t num_envs() const { return vec_->size(); }
  uint32_t threads() const { return pool_ ? pool_->workers() : 1; }
  bool copy() const { return copy_; }
  std::string task() const { return sim::task_name(vec_->source().task()); }
  uint64_t seed() const { return vec_->source().seed(); }
  py::object configs() const {
    const auto& list = vec_->source().configs();
    return list.empty() ? py::object(py::none()) : py::object(configs_to_python(list));
  }
  py::object config(size_t i) const {
    if (i >= vec_->size()) throw py::index_error("TwinVecEnv.config: environment " + std::to_string(i) + " of " +
                                                 std::to_string(vec_->size()));
    if (!started_) throw std::logic_error("TwinVecEnv.config: call reset() first");
    return config_to_python(vec_->env(i).config());
  }

 private:
  void check_open() const {
    if (closed_) throw std::logic_error("TwinVecEnv: the environment is closed");
  }
  // Field i: the env's own buffer (read-only view) or a fresh copy of it.
  py::object output(size_t i) const {
    if (!copy_) return views_[i];
    const py::array& v = views_[i];
    py::array out(v.dtype(), std::vector<py::ssize_t>(v.shape(), v.shape() + v.ndim()));
    std::memcpy(out.mutable_data(), v.data(), static_cast<size_t>(v.nbytes()));
    return std::move(out);
  }
  py::dict infos() const {
    py::dict d;
    for (size_t i = kFirstInfoField; i < views_.size(); ++i) d[names_[i]] = output(i);
    return d;
  }

  bool copy_;
  bool closed_ = false;
  bool started_ = false;
  std::unique_ptr<host::ThreadPool> pool_;
  std::shared_ptr<sim::VecEnv> vec_;
  std::vector<py::array> views_;  // one per batch_fields() entry, in that order
  std::vector<py::str> names_;
  std::vector<int> actions_;
  std::atomic<bool> busy_{false};
};

}  // namespace

void bind_twin(py::module_& m) {
  m.attr("NUM_ACTIONS") = sim::kNumActions;
  m.attr("MAX_STEPS") = sim::kMaxSteps;
  m.attr("FRAME_SHAPE") = py::make_tuple(sim::kFrameSize, sim::kFrameSize, sim::kFrameChannels);

  py::class_<TwinEnv>(m, "TwinEnv", R"(The planar UR10 twin as a Gymnasium-style environment (docs/python.md).

TwinEnv(task="primary", configs=None, seed=0): configs None plays a fresh sampled configuration
every episode, a list of configuration dicts (or a configuration file path) plays them in
turn; episode e uses the seed seed + e, as `slowfeat rollout --seed seed` does.)")
      .def(py::init<const std::string&, const py::object&, uint64_t>(), py::arg("task") = "primary",
           py::arg("configs") = py::none(), py::arg("seed") = 0)
      .def("reset", &TwinEnv::reset, py::arg("seed") = py::none(), py::arg("options") = py::none(),
           "Starts the next episode (episode 0 of `seed` when given) -> (obs, info). options: "
           "{'config': dict} or {'config_index': i} plays that configuration instead.")
      .def("step", &TwinEnv::step, py::arg("action"),
           "One action 0..8 -> (obs, reward, terminated, truncated, info); obs is a new uint8 (64, 64, 3) array.")
      .def("render", &TwinEnv::render, "The current RGB frame (a new uint8 (64, 64, 3) array).")
      .def_property_readonly("task", &TwinEnv::task)
      .def_property_readonly("seed", &TwinEnv::seed, "Seed of episode 0 (the last reset(seed=...) or the constructor's).")
      .def_property_readonly("episode", &TwinEnv::episode, "Index of the current episode (None before reset).")
      .def_property_readonly("episode_seed", &TwinEnv::episode_seed, "Env seed of the current episode.")
      .def_property_readonly("config", &TwinEnv::config, "The current episode's configuration (dict).")
      .def_property_readonly("configs", &TwinEnv::configs, "The configurations played in turn (None: sampled).");

  py::class_<TwinVecEnv>(m, "TwinVecEnv", R"(num_envs twins stepped together in C++ (docs/python.md).

TwinVecEnv(num_envs, task="primary", configs=None, seed=0, threads=1, copy=True): episodes are
handed out in environment order from one schedule, so episode e is TwinEnv's episode e.
Autoreset as Gymnasium's "next step" mode. copy=False returns read-only views of the
environment's own buffers, overwritten by the next step.)")
      .def(py::init<size_t, const std::string&, const py::object&, uint64_t, uint32_t, bool>(), py::arg("num_envs"),
           py::arg("task") = "primary", py::arg("configs") = py::none(), py::arg("seed") = 0, py::arg("threads") = 1,
           py::arg("copy") = true)
      .def("reset", &TwinVecEnv::reset, py::arg("seed") = py::none(), py::arg("options") = py::none(),
           "Every environment starts its next episode -> (obs (n, 64, 64, 3), infos dict of arrays).")
      .def("step", &TwinVecEnv::step, py::arg("actions"),
           "n actions -> (obs, rewards, terminated, truncated, infos), batched numpy arrays.")
      .def("render", &TwinVecEnv::render, "The current frames (a new uint8 (n, 64, 64, 3) array).")
      .def("close", &TwinVecEnv::close, "Stops the worker threads; the environment cannot be used afterwards.")
      .def("config", &TwinVecEnv::config, py::arg("index"), "The configuration environment `index` plays (dict).")
      .def_property_readonly("num_envs", &TwinVecEnv::num_envs)
      .def_property_readonly("threads", &TwinVecEnv::threads)
      .def_property_readonly("copy", &TwinVecEnv::copy)
      .def_property_readonly("task", &TwinVecEnv::task)
      .def_property_readonly("seed", &TwinVecEnv::seed)
      .def_property_readonly("configs", &TwinVecEnv::configs);

  m.def(
      "sample_configs",
      [](const std::string& task, size_t n, uint64_t seed) {
        const sim::Task t = sim::parse_task(task, "task");
        std::vector<sim::Config> configs;
        {
          const py::gil_scoped_release nogil;
          Pcg32 rng(seed);
          configs = sim::sample_configs(t, n, rng);
        }
        return configs_to_python(configs);
      },
      py::arg("task"), py::arg("n"), py::arg("seed"),
      "n configurations from the seeded sampler (alternately blocked and free), as dicts; the same as "
      "`slowfeat render --config-seed seed` draws.");
  m.def(
      "sample_config_sets",
      [](const std::string& task, uint64_t seed, size_t n_train, size_t n_validation, size_t n_test) {
        const sim::Task t = sim::parse_task(task, "task");
        sim::ConfigSets sets;
        {
          const py::gil_scoped_release nogil;
          sets = sim::sample_config_sets(t, seed, n_train, n_validation, n_test);
        }
        py::dict out;
        out["train"] = configs_to_python(sets.train);
        out["validation"] = configs_to_python(sets.validation);
        out["test"] = configs_to_python(sets.test);
        return out;
      },
      py::arg("task"), py::arg("seed"), py::arg("n_train"), py::arg("n_validation") = 100, py::arg("n_test") = 100,
      "Disjoint train / validation / test configuration sets -> {'train': [...], 'validation': [...], 'test': [...]}.");
  m.def(
      "save_configs",
      [](const py::object& path, const std::string& task, const py::object& configs) {
        const sim::Task t = sim::parse_task(task, "task");
        if (configs.is_none() || py::isinstance<py::str>(configs))
          throw py::type_error("save_configs: configs must be a sequence of configuration dicts");
        const std::string p = py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
        sim::save_configs(p, t, configs_argument(configs, t, "save_configs"));
      },
      py::arg("path"), py::arg("task"), py::arg("configs"), "Writes a configuration file (atomically).");
  m.def(
      "load_configs",
      [](const py::object& path) {
        const std::string p = py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
        sim::Task t;
        const std::vector<sim::Config> configs = sim::load_configs(p, &t);
        return py::make_tuple(sim::task_name(t), configs_to_python(configs));
      },
      py::arg("path"), "Reads a configuration file -> (task, configs).");
}

}  // namespace py_bind
}  // namespace sf
