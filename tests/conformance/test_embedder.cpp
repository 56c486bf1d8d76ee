// Embedder conformance: one vector per text, of dimension(), deterministic,
// unit length for non-empty text; the base class rejects an empty batch.
#include <catch2/catch.hpp>
#include <cmath>

#include "vireskill/models/lexical_embedder.hpp"

using namespace vireskill;

namespace {
struct LexicalEmbedderFixture {
  std::unique_ptr<Embedder> make() { return std::move(LexicalEmbedder::create()).value(); }
};
using EmbedderFixtures = std::tuple<LexicalEmbedderFixture>;
}  // namespace

TEMPLATE_LIST_TEST_CASE("Embedder: shape, determinism and empty batches", "[conformance][embedder]", EmbedderFixtures) {
  TestType fx;
  auto e = fx.make();
  REQUIRE(e);
  CHECK(e->dimension() > 0);
  CHECK_FALSE(e->name().empty());
  const std::vector<std::string> texts{"grasp the blue cup", "open gripper", "grasp the blue cup"};
  auto v = e->embed(texts);
  REQUIRE(v.ok());
  REQUIRE(v->size() == 3);
  for (const auto& x : *v) {
    REQUIRE(static_cast<int>(x.size()) == e->dimension());
    double n = 0;
    for (float f : x) n += static_cast<double>(f) * f;
    CHECK(std::sqrt(n) == Approx(1.0).epsilon(1e-4));
  }
  CHECK((*v)[0] == (*v)[2]);
  CHECK((*v)[0] != (*v)[1]);
  CHECK(e->embed(std::span<const std::string>{}).error().code == ErrorCode::invalid_argument);
}
