// LexicalEmbedder: deterministic hashed n-gram embeddings.
#include <catch2/catch.hpp>

#include "support/cosine.hpp"

#include <cmath>

#include "vireskill/models/lexical_embedder.hpp"

using namespace vireskill;

namespace {
using test_support::cosine;
double norm(const Embedding& a) {
  double n = 0;
  for (float x : a) n += double(x) * x;
  return std::sqrt(n);
}
std::unique_ptr<LexicalEmbedder> make(LexicalEmbedderOptions o = {}) {
  auto e = LexicalEmbedder::create(o);
  REQUIRE(e.ok());
  return std::move(e).value();
}
}  // namespace

TEST_CASE("lexical embedder: fixed dimension, unit length, deterministic", "[models][lexical]") {
  auto e = make();
  CHECK(e->dimension() == 256);
  const auto a = e->embed_one("Grasp the blue cup");
  CHECK(a.size() == 256);
  CHECK(norm(a) == Approx(1.0).margin(1e-5));
  CHECK(a == make()->embed_one("Grasp the blue cup"));  // another instance, same vector
  CHECK(a == e->embed_one("grasp   THE blue cup!"));     // case and punctuation do not matter
  const std::vector<std::string> texts = {"open gripper", "grasp the blue cup"};
  auto batch = e->embed(texts);
  REQUIRE(batch.ok());
  CHECK((*batch)[1] == a);
}

TEST_CASE("lexical embedder: similar manipulation lines are closer than unrelated ones", "[models][lexical]") {
  auto e = make();
  const auto cup_blue = e->embed_one("grasp the blue cup");
  const auto cup_red = e->embed_one("grasp the red cup");
  const auto cups = e->embed_one("grasp the blue cups");
  const auto gripper = e->embed_one("open gripper");
  const auto drawer = e->embed_one("push the drawer closed");
  CHECK(cosine(cup_blue, cup_red) > 0.5);
  CHECK(cosine(cup_blue, cups) > 0.7);  // character trigrams see the shared stem
  CHECK(cosine(cup_blue, cup_red) > cosine(cup_blue, gripper) + 0.3);
  CHECK(cosine(cup_blue, drawer) < 0.35);
  // Word order matters through bigrams.
  CHECK(cosine(e->embed_one("cup on plate"), e->embed_one("plate on cup")) < 0.999);
}

TEST_CASE("lexical embedder: texts without words embed to zero", "[models][lexical]") {
  auto e = make();
  CHECK(norm(e->embed_one("")) == 0.0);
  CHECK(norm(e->embed_one(" ... !!")) == 0.0);
  CHECK(norm(e->embed_one("ünïcode wörds")) == Approx(1.0).margin(1e-5));
}

TEST_CASE("lexical embedder: options are validated and named", "[models][lexical]") {
  CHECK(LexicalEmbedder::create({.dimension = 8}).error().code == ErrorCode::invalid_argument);
  CHECK(LexicalEmbedder::create({.dimension = 1 << 20}).error().code == ErrorCode::invalid_argument);
  CHECK(LexicalEmbedder::create({.unigram_weight = -1.0f}).error().code == ErrorCode::invalid_argument);
  CHECK(LexicalEmbedder::create({.unigram_weight = NAN}).error().code == ErrorCode::invalid_argument);
  CHECK(LexicalEmbedder::create({.unigram_weight = 0, .bigram_weight = 0, .char_trigram_weight = 0}).error().code ==
        ErrorCode::invalid_argument);
  auto small = make({.dimension = 64});
  CHECK(small->embed_one("grasp the cup").size() == 64);
  CHECK(small->name() != make()->name());
  CHECK(make({.dimension = 256, .char_trigram_weight = 0.25f})->name() != make()->name());
  CHECK(make()->embed(std::vector<std::string>{}).error().code == ErrorCode::invalid_argument);
}
