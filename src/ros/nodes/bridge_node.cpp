// vireskill_ros: train, evaluate and replay tasks on a ROS robot (docs/ros.md).
//
// Services (vireskill_msgs/RunTask), one run at a time:
//   ~train     Algorithm 1 on the task (rounds x iterations from the config)
//   ~evaluate  the stored skill replayed `iterations` (or the config's trials) times, no model calls
//   ~replay    the stored skill once, no model calls
// Topics: ~steps (std_msgs/String JSON: each motion as it starts), ~diagnoses
// (std_msgs/String JSON: each training iteration's outcome and diagnosis),
// ~frames (sensor_msgs/Image: the newest camera frame after each motion).
// With bag_path set, a run's messages on those topics are also written to a rosbag.
//
//   vireskill_ros [--config FILE] [--store LOCATOR] [--strategy NAME]
// The configuration (docs/ros.md; vireskill_sim_ros --print-config writes
// one) comes from FILE, else from the parameter /vireskill/node_config
// (which vireskill_sim_ros sets for its world); --store and --strategy
// override its "store" and "strategy".
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/String.h>
#include <vireskill_msgs/RunTask.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "ros/nodes/node_common.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/loop/strategy_stack.hpp"
#include "vireskill/loop/trainer.hpp"

namespace vr = vireskill::ros;
using namespace vireskill;
using nlohmann::json;

namespace {

extern "C" char** environ;

/// `rosbag record` of the node's topics while a run lasts (Debian's rosbag
/// C++ API needs ROS 2's pluginlib; the recorder is ROS 1's own tool).
class BagRecorder {
 public:
  static Result<std::unique_ptr<BagRecorder>> start(const std::string& path, const std::vector<::ros::Publisher*>& topics) {
    std::vector<std::string> args{"rosbag", "record", "--quiet", "-O", path};
    for (auto* t : topics) args.push_back(t->getTopic());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawnp(&pid, "rosbag", nullptr, nullptr, argv.data(), environ) != 0)
      return make_error(ErrorCode::io_error, "cannot start `rosbag record` (is ROS's rosbag installed?)");
    auto rec = std::unique_ptr<BagRecorder>(new BagRecorder(pid));
    // Recording starts once the recorder listens: wait for it on every topic.
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(10.0);
    for (auto* t : topics)
      while (t->getNumSubscribers() == 0) {
        if (::ros::WallTime::now() > deadline) return make_error(ErrorCode::io_error, "`rosbag record` did not subscribe within 10 s");
        ::ros::WallDuration(0.02).sleep();
      }
    return rec;
  }
  ~BagRecorder() {
    kill(pid_, SIGINT);  // rosbag closes the bag on SIGINT
    int status = 0;
    waitpid(pid_, &status, 0);
  }

 private:
  explicit BagRecorder(pid_t pid) : pid_(pid) {}
  pid_t pid_;
};

/// Where a run's messages go: the node's topics (and a bag recording them).
struct Outlet {
  ::ros::Publisher steps, diagnoses, frames;
  std::unique_ptr<BagRecorder> bag;
  std::string ns;

  void text(::ros::Publisher& pub, const json& j) {
    std_msgs::String m;
    m.data = j.dump();
    pub.publish(m);
  }
  void frame(const Frame& f) {
    sensor_msgs::Image m;
    m.header.stamp = ::ros::Time::now();
    m.width = static_cast<std::uint32_t>(f.width);
    m.height = static_cast<std::uint32_t>(f.height);
    m.encoding = "rgb8";
    m.step = m.width * 3;
    m.data = f.rgb;
    frames.publish(m);
  }
};

/// The node's world seen by the loop: the ROS environment, with each motion
/// and its last frame published as it happens. Not owning.
class PublishingEnvironment final : public Environment {
 public:
  PublishingEnvironment(Environment& env, Outlet& out) : env_(env), out_(out) {}
  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override {
    task_ = task.id;
    return env_.reset(task, seed);
  }
  std::vector<std::string> object_names() const override { return env_.object_names(); }
  Aabb workspace() const override { return env_.workspace(); }
  Result<ObjectObservation> detect(std::string_view name) override { return env_.detect(name); }
  PointCloud scene_points() override { return env_.scene_points(); }
  EndEffectorState end_effector() const override { return env_.end_effector(); }
  Result<FollowReport> follow(const Trajectory& trajectory, int step_index) override {
    out_.text(out_.steps, {{"task", task_}, {"step", step_index}, {"waypoints", trajectory.size()}});
    auto report = env_.follow(trajectory, step_index);
    if (env_.frame_count() > 0) {
      const auto frames = env_.frames();
      out_.frame(frames.back());
    }
    return report;
  }
  std::vector<Frame> frames() const override { return env_.frames(); }
  std::size_t frame_count() const override { return env_.frame_count(); }
  bool success() override { return env_.success(); }
  std::optional<Sensors> sensors() const override { return env_.sensors(); }
  std::optional<ArmReading> arm_reading() const override { return env_.arm_reading(); }
  void set_frame_recording(bool wanted) override { env_.set_frame_recording(wanted); }

 private:
  Environment& env_;
  Outlet& out_;
  std::string task_;
};

json error_json(const Error& e) { return {{"code", std::string(to_string(e.code))}, {"message", e.message}}; }

class BridgeNode {
 public:
  BridgeNode(vr::NodeConfig config, std::unique_ptr<Environment> env, std::shared_ptr<vr::RosLink> link,
             std::unique_ptr<loop::StrategyStack> stack)
      : config_(std::move(config)), env_(std::move(env)), link_(std::move(link)), stack_(std::move(stack)), priv_("~") {
    out_.steps = priv_.advertise<std_msgs::String>("steps", 16);
    out_.diagnoses = priv_.advertise<std_msgs::String>("diagnoses", 16, true);
    out_.frames = priv_.advertise<sensor_msgs::Image>("frames", 4);
    services_.push_back(priv_.advertiseService("train", &BridgeNode::on_train, this));
    services_.push_back(priv_.advertiseService("evaluate", &BridgeNode::on_evaluate, this));
    services_.push_back(priv_.advertiseService("replay", &BridgeNode::on_replay, this));
  }

 private:
  using Req = vireskill_msgs::RunTask::Request;
  using Res = vireskill_msgs::RunTask::Response;

  /// The task the request names, its instruction asked of the reset service when not given.
  Result<Task> task_of(const Req& req) {
    if (req.task_id.empty()) return make_error(ErrorCode::invalid_argument, "task_id is empty");
    Task task;
    task.id = req.task_id;
    task.description = req.instruction;
    if (task.description.empty()) {
      auto d = link_->describe(req.task_id);
      if (!d) return d.error();
      task.description = *d;
    }
    return task;
  }

  static bool failed(Res& res, const Error& e) {
    res.success = false;
    res.error_code = std::string(to_string(e.code));
    res.message = e.message;
    log(LogLevel::warning, "vireskill_ros", e.describe());
    return true;  // the service answered: the failure is in the response
  }

  /// Opens the request's bag (closed when the run ends).
  Result<void> open_bag(const Req& req) {
    out_.bag.reset();
    if (req.bag_path.empty()) return {};
    auto rec = BagRecorder::start(req.bag_path, {&out_.steps, &out_.diagnoses, &out_.frames});
    if (!rec) return rec.error();
    out_.bag = std::move(*rec);
    return {};
  }

  bool on_train(Req& req, Res& res) {
    auto task = task_of(req);
    if (!task) return failed(res, task.error());
    if (auto ok = open_bag(req); !ok) return failed(res, ok.error());
    loop::TrainerOptions o;
    o.rounds = config_.rounds;
    o.iterations_per_round = req.iterations > 0 ? static_cast<int>(req.iterations) : config_.iterations;
    o.seed = req.seed;
    o.on_iteration = [&](const loop::IterationRecord& r) {
      json j = {{"task", r.task}, {"iteration", r.iteration}, {"success", r.success}, {"action", std::string(loop::to_string(r.action))}};
      if (r.diagnosis) j["diagnosis"] = json::parse(to_json(*r.diagnosis));
      if (r.error) j["error"] = error_json(*r.error);
      out_.text(out_.diagnoses, j);
    };
    loop::Trainer trainer(components(), stack_->strategy, o);
    auto result = trainer.run({*task});
    out_.bag.reset();
    if (!result) return failed(res, result.error());
    json records = json::array();
    bool any = false;
    for (const auto& r : result->records) {
      json j = {{"iteration", r.iteration}, {"seed", r.seed}, {"success", r.success}, {"action", std::string(loop::to_string(r.action))},
                {"model_calls", r.model_calls()}, {"planner_calls", r.planner_calls}, {"stored_version", r.stored_version}};
      if (r.diagnosis) j["diagnosis"] = std::string(to_string(r.diagnosis->kind)) + ": " + r.diagnosis->explanation;
      if (r.error) j["error"] = error_json(*r.error);
      any |= r.success;
      records.push_back(j);
    }
    res.success = true;
    res.message = any ? "trained; a skill is stored" : "trained; no rollout succeeded";
    res.result_json = json{{"task", task->id}, {"records", records}}.dump();
    return true;
  }

  /// The stored skill's rollouts with seeds seed, seed + 1, ...: replay only, no model call.
  bool replay(Req& req, Res& res, int trials) {
    auto task = task_of(req);
    if (!task) return failed(res, task.error());
    auto skill = stack_->store->get(task->id);
    if (!skill) return failed(res, skill.error());
    if (!*skill) return failed(res, Error{ErrorCode::not_found, "no stored skill for task '" + task->id + "' (train it first)"});
    if (auto ok = open_bag(req); !ok) return failed(res, ok.error());
    PublishingEnvironment env(*env_, out_);
    json rollouts = json::array();
    int successes = 0, calls = 0;
    for (int k = 0; k < trials; ++k) {
      ExecOptions run;
      run.seed = req.seed + static_cast<std::uint64_t>(k);
      const auto t0 = std::chrono::steady_clock::now();
      auto rollout = stack_->executor->run(**skill, *task, env, run);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!rollout) {
        out_.bag.reset();
        return failed(res, rollout.error());
      }
      successes += rollout->success;
      calls += rollout->model_calls();
      json j = {{"seed", run.seed}, {"success", rollout->success}, {"model_calls", rollout->model_calls()},
                {"steps", rollout->steps.size()}, {"seconds", seconds}};
      if (!rollout->errors.empty()) j["error"] = error_json(rollout->errors.back());
      rollouts.push_back(j);
    }
    out_.bag.reset();
    res.success = true;
    res.message = std::to_string(successes) + " of " + std::to_string(trials) + " succeeded";
    res.result_json = json{{"task", task->id}, {"successes", successes}, {"trials", trials}, {"model_calls", calls},
                           {"skill", (*skill)->content_hash()}, {"rollouts", rollouts}}
                          .dump();
    return true;
  }
  bool on_evaluate(Req& req, Res& res) { return replay(req, res, req.iterations > 0 ? static_cast<int>(req.iterations) : config_.trials); }
  bool on_replay(Req& req, Res& res) { return replay(req, res, 1); }

  loop::LoopComponents components() {
    loop::LoopComponents c;
    c.planner = stack_->planner.get();
    c.executor = stack_->executor.get();
    c.store = stack_->store.get();
    c.make_environment = [this]() -> Result<std::unique_ptr<Environment>> {
      return std::unique_ptr<Environment>(std::make_unique<PublishingEnvironment>(*env_, out_));
    };
    return c;
  }

  vr::NodeConfig config_;
  std::unique_ptr<Environment> env_;
  std::shared_ptr<vr::RosLink> link_;
  std::unique_ptr<loop::StrategyStack> stack_;
  ::ros::NodeHandle priv_;
  Outlet out_;
  std::vector<::ros::ServiceServer> services_;
};

int fail(const Error& e) {
  std::fprintf(stderr, "vireskill_ros: %s\n", e.describe().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  ::ros::init(argc, argv, "vireskill_ros");
  bool help = false;
  vr::argument(argc, argv, "--help", &help);
  if (help) return std::printf("usage: vireskill_ros [--config FILE] [--store LOCATOR] [--strategy NAME]   (docs/ros.md)\n"), 0;
  const std::string path = vr::argument(argc, argv, "--config");
  Result<std::string> text = std::string();
  if (!path.empty()) {
    text = vr::read_text_file(path);
  } else {
    // Set by whoever describes the robot (vireskill_sim_ros for its world, or a launch file).
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(30.0);
    while (!::ros::param::get("/vireskill/node_config", *text) && ::ros::WallTime::now() < deadline) ::ros::WallDuration(0.2).sleep();
    if (text->empty())
      text = make_error(ErrorCode::not_found, "no --config and no parameter /vireskill/node_config (docs/ros.md)");
  }
  if (!text) return fail(text.error());
  auto config = vr::node_config_from_json(*text);
  if (!config) return fail(config.error());
  if (const std::string store = vr::argument(argc, argv, "--store"); !store.empty()) config->store = store;
  if (const std::string strategy = vr::argument(argc, argv, "--strategy"); !strategy.empty()) config->strategy = strategy;
  std::shared_ptr<vr::RosLink> link;
  auto env = vr::make_ros_environment(config->environment, &link);
  if (!env) return fail(env.error());
  loop::StrategyStackOptions so;
  so.strategy = config->strategy;
  so.executor = config->executor;
  so.executor.arm = config->environment.bridge.arm;
  if (config->store.rfind("postgresql://", 0) == 0) {
    so.store = config->store;
    so.database = "vireskill_ros.db";
  } else {
    so.database = config->store;
  }
  auto stack = loop::make_strategy_stack(so);
  if (!stack) return fail(stack.error());
  BridgeNode node(std::move(*config), std::move(*env), std::move(link), std::move(*stack));
  log(LogLevel::info, "vireskill_ros", "ready: ~train, ~evaluate, ~replay");
  ::ros::spin();  // one service call at a time; the link receives on its own thread
  return 0;
}
