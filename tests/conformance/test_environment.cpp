#include "conformance/environment_suite.hpp"
#include "vireskill/testing/fake_environment.hpp"

using namespace vireskill;
using vireskill::testing::FakeEnvironment;
using vireskill::testing::FakeSceneConfig;

TEST_CASE("Environment conformance: FakeEnvironment", "[conformance][environment]") {
  FakeSceneConfig cfg;
  cfg.objects = {{"red block", {{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, true},
                 {"plate", {{-0.2, -0.2, 0.0}, {-0.05, -0.05, 0.01}}, false}};
  cfg.position_jitter = 0.03;
  FakeEnvironment env(cfg);
  conformance::check_environment_contract(env, Task{"t", "put the red block on the plate", "test", "test", {}});
}
