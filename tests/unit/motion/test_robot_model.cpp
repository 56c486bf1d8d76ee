// RobotModel: the Panda's forward kinematics against the published chain
// written independently (Craig's modified Denavit-Hartenberg parameters), the
// Jacobian against finite differences, IK round trips on random reachable
// poses, unreachable and bad targets, self-collision, and URDF loading with
// its errors.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "vireskill/motion/robot_model.hpp"

using namespace vireskill;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The Panda's TCP from its modified DH table (panda.md), computed without the
// library: T = prod_i RotX(alpha_i) TransX(a_i) RotZ(q_i) TransZ(d_i), then the
// flange (d = 0.107), the hand's -45 degrees about z and the TCP 0.1034 beyond.
Eigen::Isometry3d panda_dh(const Eigen::VectorXd& q) {
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    t = t * Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX()) * Eigen::Translation3d(a[i], 0, 0) *
        Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, d[i]);
  }
  return t * Eigen::Translation3d(0, 0, 0.107) * Eigen::AngleAxisd(-kPi / 4, Eigen::Vector3d::UnitZ()) *
         Eigen::Translation3d(0, 0, 0.1034);
}

Eigen::VectorXd random_configuration(const RobotModel& m, std::mt19937_64& rng) {
  Eigen::VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i)
    q[i] = std::uniform_real_distribution<double>(m.lower_limits()[i], m.upper_limits()[i])(rng);
  return q;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.angularDistance(b); }

}  // namespace

TEST_CASE("robot model: the Panda's forward kinematics match its published chain", "[motion][robot]") {
  const RobotModel panda = RobotModel::panda();
  REQUIRE(panda.dof() == 7);
  CHECK(panda.joint_names().front() == "joint1");

  // All joints at zero (hand-computed): the flange 0.088 in front of the
  // base at 0.333 + 0.316 + 0.384 - 0.107 = 0.926, the TCP 0.1034 below it,
  // pointing straight down.
  const Pose zero = panda.forward(Eigen::VectorXd::Zero(7));
  CHECK(zero.position.x() == Approx(0.088).margin(1e-9));
  CHECK(zero.position.y() == Approx(0.0).margin(1e-9));
  CHECK(zero.position.z() == Approx(0.926 - 0.1034).margin(1e-9));
  CHECK((zero.orientation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, 0, -1)).norm() < 1e-9);

  std::mt19937_64 rng(7);
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd q = random_configuration(panda, rng);
    const Eigen::Isometry3d want = panda_dh(q);
    const Pose got = panda.forward(q);
    CHECK((got.position - want.translation()).norm() < 1e-9);
    CHECK(angle_between(got.orientation, Eigen::Quaterniond(want.linear())) < 1e-9);
  }
  // LIBERO's start: the hand in front of the base, 25 cm above it, pointing down.
  const Pose home = panda.forward(panda.home());
  CHECK(home.position.x() > 0.3);
  CHECK(std::abs(home.position.z() - 0.254) < 0.005);
  CHECK(std::abs(home.position.y()) < 1e-6);
  CHECK((home.orientation * Eigen::Vector3d::UnitZ()).z() < -0.99);
}

TEST_CASE("robot model: the Jacobian is the derivative of forward kinematics", "[motion][robot]") {
  const RobotModel panda = RobotModel::panda();
  std::mt19937_64 rng(11);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random_configuration(panda, rng);
    const auto j = panda.jacobian(q);
    const Pose p0 = panda.forward(q);
    for (int c = 0; c < 7; ++c) {
      Eigen::VectorXd dq = q;
      const double h = 1e-7;
      dq[c] += h;
      const Pose p1 = panda.forward(dq);
      const Eigen::Vector3d linear = (p1.position - p0.position) / h;
      const Eigen::AngleAxisd turn(p1.orientation * p0.orientation.conjugate());
      const Eigen::Vector3d angular = turn.axis() * turn.angle() / h;
      CHECK((linear - j.block<3, 1>(0, c)).norm() < 1e-5);
      CHECK((angular - j.block<3, 1>(3, c)).norm() < 1e-5);
    }
  }
}

TEST_CASE("robot model: IK solves random reachable poses within the limits", "[motion][robot]") {
  const RobotModel panda = RobotModel::panda();
  std::mt19937_64 rng(2026);
  int solved = 0;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd q = random_configuration(panda, rng);
    const Pose target = panda.forward(q);
    IkOptions o;
    o.seed = static_cast<std::uint64_t>(k);
    auto s = panda.inverse(target, panda.home(), o);
    if (!s) {
      CHECK(s.error().code == ErrorCode::out_of_workspace);
      continue;
    }
    ++solved;
    REQUIRE(panda.within_limits(*s));
    const Pose got = panda.forward(*s);
    CHECK((got.position - target.position).norm() <= 1e-3);
    CHECK(angle_between(got.orientation, target.orientation) <= 1e-2);
  }
  INFO("solved " << solved << " of " << n);
  CHECK(solved >= 990);

  // Position only: the orientation is left free.
  IkOptions position_only;
  position_only.orientation = false;
  Pose p = panda.forward(panda.home());
  p.position += Eigen::Vector3d(0.05, 0.1, -0.1);
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX()));
  auto s = panda.inverse(p, panda.home(), position_only);
  REQUIRE(s.ok());
  CHECK((panda.forward(*s).position - p.position).norm() <= 1e-3);
}

TEST_CASE("robot model: unreachable and bad IK targets are refused", "[motion][robot]") {
  const RobotModel panda = RobotModel::panda();
  Pose far;
  far.position = {2.0, 0.0, 0.5};
  IkOptions quick;
  quick.restarts = 2;
  auto r = panda.inverse(far, panda.home(), quick);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::out_of_workspace);
  CHECK_THAT(r.error().message, Catch::StartsWith("unreachable: robot 'panda'") && Catch::Contains("(2, 0, 0.5) m"));

  Pose nan = far;
  nan.position.x() = std::nan("");
  CHECK(panda.inverse(nan, panda.home()).error().code == ErrorCode::invalid_argument);
  CHECK(panda.inverse(far, Eigen::VectorXd::Zero(3)).error().code == ErrorCode::invalid_argument);

  Eigen::VectorXd q = panda.home();
  q[3] = 0.5;  // joint4 only bends one way
  auto c = panda.check(q);
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == ErrorCode::out_of_range);
  CHECK_THAT(c.error().message, Catch::Contains("joint4") && Catch::Contains("[-3.072, -0.0698]"));
  CHECK(panda.check(panda.home()).ok());
}

TEST_CASE("robot model: the Panda's links meet only where the arm folds into itself", "[motion][robot]") {
  const RobotModel panda = RobotModel::panda();
  CHECK_FALSE(panda.self_collision(panda.home()).has_value());
  Eigen::VectorXd upright = Eigen::VectorXd::Zero(7);
  upright[6] = kPi / 4;  // the arm straight up, the hand hanging beside the forearm, fingers across it
  CHECK_FALSE(panda.self_collision(upright).has_value());
  // Poses over a table in front of the arm (what LIBERO asks of it) are free.
  std::mt19937_64 rng(5);
  int free_reaches = 0, reaches = 0;
  for (int k = 0; k < 100; ++k) {
    Pose target = panda.forward(panda.home());
    target.position += Eigen::Vector3d(std::uniform_real_distribution<double>(-0.15, 0.2)(rng),
                                       std::uniform_real_distribution<double>(-0.3, 0.3)(rng),
                                       std::uniform_real_distribution<double>(-0.35, 0.1)(rng));
    auto q = panda.inverse(target, panda.home());
    if (!q) continue;
    ++reaches;
    free_reaches += !panda.self_collision(*q).has_value();
  }
  INFO(free_reaches << " of " << reaches << " table reaches free");
  CHECK(reaches >= 90);
  CHECK(free_reaches >= reaches * 95 / 100);  // IK may fold the wrist back onto the forearm now and then
  // Folded hard at the elbow and wrist, the hand comes back onto the arm.
  Eigen::VectorXd folded(7);
  folded << 0, 0, 0, -3.0, 0, 0.0, 0;
  const auto hit = panda.self_collision(folded);
  REQUIRE(hit.has_value());
  CHECK((hit->first.rfind("link", 0) == 0 || hit->first == "base"));
}

TEST_CASE("robot model: a URDF of the Panda gives the built-in model's kinematics", "[motion][robot][urdf]") {
  const std::string path = std::string(VIRESKILL_TEST_DATA_DIR) + "/robots/panda_arm.urdf";
  Pose tcp;
  tcp.position.z() = 0.1034;  // beyond the hand frame
  auto loaded = RobotModel::from_urdf_file(path, "panda_link0", "panda_hand", tcp);
  REQUIRE(loaded.ok());
  const RobotModel& m = *loaded;
  CHECK(m.dof() == 7);
  CHECK(m.joint_names()[6] == "panda_joint7");
  CHECK(m.upper_limits()[5] == Approx(3.7525));
  CHECK(m.velocity_limits()[4] == Approx(2.61));
  const RobotModel panda = RobotModel::panda();
  std::mt19937_64 rng(3);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random_configuration(panda, rng);
    CHECK((m.forward(q).position - panda.forward(q).position).norm() < 1e-9);
    CHECK(angle_between(m.forward(q).orientation, panda.forward(q).orientation) < 1e-9);
  }
  // The base's cylinder and the hand's box are collision shapes; the hand's mesh is listed as skipped.
  CHECK(m.base_shapes().size() == 1);
  CHECK(m.joints().back().shapes.size() == 1);  // the hand's box, on link7 through the fixed joint
  REQUIRE(m.notes().size() == 1);
  CHECK_THAT(m.notes()[0], Catch::Contains("panda_hand") && Catch::Contains("mesh"));
  auto ik = m.inverse(m.forward(m.home()), m.home());
  CHECK(ik.ok());
}

TEST_CASE("robot model: bad URDFs are named errors", "[motion][robot][urdf]") {
  const char* arm = R"(<robot name="two">
    <link name="base"/><link name="upper"/><link name="fore"/>
    <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
      <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    <joint name="elbow" type="continuous"><parent link="upper"/><child link="fore"/>
      <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit velocity="2" effort="1"/></joint>
    </robot>)";
  auto ok = RobotModel::from_urdf_string(arm, "base", "fore");
  REQUIRE(ok.ok());
  CHECK(ok->dof() == 2);
  Eigen::VectorXd q(2);
  q << 0.5, 10.0;  // continuous: any angle
  CHECK(ok->check(q).ok());
  CHECK(ok->forward(Eigen::Vector2d(kPi / 2, 0)).position.y() == Approx(0.5));

  auto bad_xml = RobotModel::from_urdf_string("<robot name='x'><link name='a'>", "a", "a", {}, "broken.urdf");
  REQUIRE_FALSE(bad_xml.ok());
  CHECK(bad_xml.error().code == ErrorCode::parse_error);
  CHECK_THAT(bad_xml.error().message, Catch::Contains("broken.urdf"));

  auto no_link = RobotModel::from_urdf_string(arm, "base", "hand", {}, "two.urdf");
  REQUIRE_FALSE(no_link.ok());
  CHECK(no_link.error().code == ErrorCode::not_found);
  CHECK_THAT(no_link.error().message, Catch::Contains("two.urdf") && Catch::Contains("'hand'"));

  auto no_chain = RobotModel::from_urdf_string(arm, "fore", "base", {}, "two.urdf");
  REQUIRE_FALSE(no_chain.ok());
  CHECK(no_chain.error().code == ErrorCode::not_found);
  CHECK_THAT(no_chain.error().message, Catch::Contains("no chain from 'fore' to 'base'"));

  const char* unlimited = R"(<robot name="u"><link name="a"/><link name="b"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>)";
  auto no_limits = RobotModel::from_urdf_string(unlimited, "a", "b", {}, "u.urdf");
  REQUIRE_FALSE(no_limits.ok());
  CHECK(no_limits.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(no_limits.error().message, Catch::Contains("u.urdf"));

  auto missing = RobotModel::from_urdf_file("/nonexistent/robot.urdf", "a", "b");
  CHECK(missing.error().code == ErrorCode::not_found);
}

TEST_CASE("robot model: chains built in code are checked", "[motion][robot]") {
  RobotJoint j;
  j.name = "j";
  j.lower = 1;
  j.upper = -1;
  j.max_velocity = 1;
  auto bad = RobotModel::from_chain("r", {j}, {});
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("joint 'j'") && Catch::Contains("lower <= upper"));
  j.lower = -1;
  j.upper = 1;
  CHECK(RobotModel::from_chain("r", {j, j}, {}).error().message.find("given twice") != std::string::npos);
  j.axis = Eigen::Vector3d::Zero();
  CHECK(RobotModel::from_chain("r", {j}, {}).error().code == ErrorCode::invalid_argument);
  CHECK(RobotModel::from_chain("r", {}, {}).error().code == ErrorCode::invalid_argument);
}
