// The ROS link's parts that need no master: its configuration's JSON form
// (path-precise errors, unknown keys refused, a round trip) and the
// conversion of ROS images into the bridge's camera images.
#include <catch2/catch.hpp>

#include <cstring>

#include "ros/ros_support.hpp"
#include "vireskill/ros/ros_environment.hpp"

using namespace vireskill;

namespace {

sensor_msgs::Image image(const std::string& encoding, int w, int h, int bytes) {
  sensor_msgs::Image m;
  m.width = static_cast<std::uint32_t>(w);
  m.height = static_cast<std::uint32_t>(h);
  m.encoding = encoding;
  m.step = static_cast<std::uint32_t>(w * bytes);
  m.data.assign(static_cast<std::size_t>(w * h * bytes), 0);
  return m;
}

sensor_msgs::CameraInfo info(int w, int h) {
  sensor_msgs::CameraInfo i;
  i.width = static_cast<std::uint32_t>(w);
  i.height = static_cast<std::uint32_t>(h);
  i.K = {50, 0, 1.5, 0, 60, 1.0, 0, 0, 1};
  return i;
}

}  // namespace

TEST_CASE("ros config: defaults round-trip through the JSON form", "[ros]") {
  vireskill::ros::RosEnvironmentConfig c;
  c.link.cameras.push_back({.name = "wrist"});
  c.link.gripper_joints = {"a", "b"};
  c.bridge.arm = std::make_shared<const RobotModel>(RobotModel::panda());
  c.bridge.object_names = {"bowl"};
  auto back = vireskill::ros::ros_environment_config_from_json(vireskill::ros::to_json(c));
  REQUIRE(back);
  CHECK(back->link.cameras.size() == 2);
  CHECK(back->link.cameras[1].name == "wrist");
  CHECK(back->link.gripper_joints == c.link.gripper_joints);
  CHECK(back->bridge.arm);
  CHECK(back->bridge.object_names == c.bridge.object_names);
  CHECK(vireskill::ros::to_json(*back) == vireskill::ros::to_json(c));
}

TEST_CASE("ros config: bad documents are refused with the offending path", "[ros]") {
  using vireskill::ros::ros_environment_config_from_json;
  auto unknown = ros_environment_config_from_json(R"({"link": {"camera": []}})");
  REQUIRE(!unknown);
  CHECK(unknown.error().message.find("$.link.camera") != std::string::npos);
  CHECK(unknown.error().message.find("unknown key") != std::string::npos);
  auto range = ros_environment_config_from_json(R"({"bridge": {"max_data_age": -1}})");
  REQUIRE(!range);
  CHECK(range.error().message.find("$.bridge.max_data_age") != std::string::npos);
  auto arm = ros_environment_config_from_json(R"({"bridge": {"arm": "ur5"}})");
  REQUIRE(!arm);
  CHECK(arm.error().message.find("$.bridge.arm") != std::string::npos);
  CHECK(ros_environment_config_from_json("{not json").error().code == ErrorCode::parse_error);
  auto twice = ros_environment_config_from_json(R"({"link": {"cameras": [{"name": "a"}, {"name": "a"}]}})");
  REQUIRE(!twice);
  CHECK(twice.error().message.find("twice") != std::string::npos);
  auto still = ros_environment_config_from_json(R"({"link": {"trajectory_action": "", "tool_target_topic": ""}})");
  REQUIRE(!still);
  CHECK(still.error().message.find("nothing can move the robot") != std::string::npos);
}

TEST_CASE("ros images: colour, depth and masks become one camera image", "[ros]") {
  auto rgb = image("bgr8", 4, 2, 3);
  rgb.data[0] = 10, rgb.data[1] = 20, rgb.data[2] = 30;  // pixel (0, 0) in BGR
  auto depth = image("32FC1", 4, 2, 4);
  const float metres = 0.75f, none = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&depth.data[0], &metres, 4);
  std::memcpy(&depth.data[4], &none, 4);
  auto masks = image("mono8", 4, 2, 1);
  masks.data[5] = 2;
  auto im = vireskill::ros::camera_image("front", rgb, depth, masks, info(4, 2));
  REQUIRE(im);
  CHECK(im->rgb[0] == 30);
  CHECK(im->rgb[2] == 10);
  CHECK(im->depth_mm[0] == 750);
  CHECK(im->depth_mm[1] == 0);
  CHECK(im->segments[5] == 2);
  CHECK(im->intrinsics.fx == 50);
  CHECK(im->intrinsics.cy == 1.0);

  SECTION("16UC1 depth is millimetres") {
    auto mm = image("16UC1", 4, 2, 2);
    const std::uint16_t v = 1234;
    std::memcpy(&mm.data[2], &v, 2);
    auto im16 = vireskill::ros::camera_image("front", rgb, mm, masks, info(4, 2));
    REQUIRE(im16);
    CHECK(im16->depth_mm[1] == 1234);
  }
  SECTION("what does not fit is a parse_error naming the camera") {
    auto small = image("mono8", 2, 2, 1);
    auto e = vireskill::ros::camera_image("front", rgb, depth, small, info(4, 2));
    REQUIRE(!e);
    CHECK(e.error().code == ErrorCode::parse_error);
    CHECK(e.error().message.find("'front'") != std::string::npos);
    CHECK(!vireskill::ros::camera_image("front", rgb, depth, masks, info(8, 2)));
    auto yuv = image("yuv422", 4, 2, 2);
    CHECK(vireskill::ros::camera_image("front", yuv, depth, masks, info(4, 2)).error().message.find("yuv422") != std::string::npos);
    auto truncated = rgb;
    truncated.data.resize(5);
    CHECK(!vireskill::ros::camera_image("front", truncated, depth, masks, info(4, 2)));
  }
}

TEST_CASE("ros controller results map onto waypoint outcomes", "[ros]") {
  using S = actionlib::SimpleClientGoalState;
  using vireskill::ros::motion_outcome;
  CHECK(motion_outcome(S::SUCCEEDED, "", 0, "", "/a")->outcome == WaypointOutcome::reached);
  CHECK(motion_outcome(S::ABORTED, "", -4, "contact", "/a")->outcome == WaypointOutcome::collided);
  CHECK(motion_outcome(S::ABORTED, "", -5, "", "/a")->outcome == WaypointOutcome::stalled);
  auto rejected = motion_outcome(S::REJECTED, "bad joints", -2, "", "/arm");
  REQUIRE(!rejected);
  CHECK(rejected.error().message.find("/arm") != std::string::npos);
}
