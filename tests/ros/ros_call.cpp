// ros_call: calls one of vireskill_ros's RunTask services and prints the
// response as JSON (the ROS tests' client; rosservice would need the
// messages' Python modules).
//
//   ros_call SERVICE TASK_ID [SEED] [ITERATIONS] [BAG_PATH] [INSTRUCTION]
//   ros_call --set SERVICE true|false      (a std_srvs/SetBool service)
#include <ros/ros.h>
#include <std_srvs/SetBool.h>
#include <vireskill_msgs/RunTask.h>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

int main(int argc, char** argv) {
  if (argc < 3) return std::fprintf(stderr, "usage: ros_call SERVICE TASK_ID [SEED] [ITERATIONS] [BAG_PATH] [INSTRUCTION]\n"), 2;
  ros::init(argc, argv, "ros_call", ros::init_options::AnonymousName | ros::init_options::NoRosout);
  ros::NodeHandle nh;
  if (std::string(argv[1]) == "--set") {
    std_srvs::SetBool set;
    set.request.data = std::string(argv[3]) == "true";
    auto c = nh.serviceClient<std_srvs::SetBool>(argv[2]);
    if (!c.waitForExistence(ros::Duration(30.0)) || !c.call(set)) return std::fprintf(stderr, "ros_call: %s failed\n", argv[2]), 1;
    return set.response.success ? 0 : 1;
  }
  auto client = nh.serviceClient<vireskill_msgs::RunTask>(argv[1]);
  if (!client.waitForExistence(ros::Duration(60.0))) return std::fprintf(stderr, "ros_call: no service %s\n", argv[1]), 1;
  vireskill_msgs::RunTask call;
  call.request.task_id = argv[2];
  if (argc > 3) call.request.seed = std::strtoull(argv[3], nullptr, 10);
  if (argc > 4) call.request.iterations = static_cast<std::uint32_t>(std::atoi(argv[4]));
  if (argc > 5) call.request.bag_path = argv[5];
  if (argc > 6) call.request.instruction = argv[6];
  if (!client.call(call)) return std::fprintf(stderr, "ros_call: the call to %s failed\n", argv[1]), 1;
  const auto& r = call.response;
  nlohmann::json out = {{"success", static_cast<bool>(r.success)}, {"error_code", r.error_code}, {"message", r.message}};
  out["result"] = r.result_json.empty() ? nlohmann::json(nullptr) : nlohmann::json::parse(r.result_json);
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
