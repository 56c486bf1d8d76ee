#pragma once
// LexicalEmbedder: a text embedder that needs no model weights.
//
// Features: lower-cased word unigrams, word bigrams and character trigrams of
// every word (with word-boundary marks), each hashed (FNV-1a, 64 bit) into a
// fixed number of buckets with a hash-derived sign, weighted, then the vector
// is L2-normalised. Deterministic across runs, platforms and threads. It is
// the default embedder for skill retrieval: plan lines such as "grasp the
// blue cup" and "grasp the red cup" come out close, "open gripper" far.
//
// A text with no letters or digits embeds to the zero vector (cosine 0 with
// everything) rather than failing, so one odd plan line cannot fail a batch.

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

struct LexicalEmbedderOptions {
  int dimension = 256;               ///< number of hash buckets; 16..65536
  float unigram_weight = 1.0f;       ///< weight of each word
  float bigram_weight = 1.0f;        ///< weight of each pair of adjacent words (word order)
  float char_trigram_weight = 0.5f;  ///< weight of each character trigram (robust to inflection: cup/cups)
};

class VIRESKILL_EXPORT LexicalEmbedder final : public Embedder {
 public:
  /// invalid_argument for a dimension outside 16..65536, or a weight that is
  /// negative or not finite, or all weights zero.
  static Result<std::unique_ptr<LexicalEmbedder>> create(const LexicalEmbedderOptions& options = {});

  /// "lexical-v1:d=256,u=1,b=1,c=0.5": every option is part of the name, so
  /// vectors made with different settings are never mixed in a store.
  [[nodiscard]] std::string name() const override;
  [[nodiscard]] int dimension() const override { return options_.dimension; }
  [[nodiscard]] const LexicalEmbedderOptions& options() const noexcept { return options_; }

  /// The embedding of one text (never fails; see the header comment).
  [[nodiscard]] Embedding embed_one(std::string_view text) const;

 protected:
  Result<std::vector<Embedding>> do_embed(std::span<const std::string> texts) override;

 private:
  explicit LexicalEmbedder(const LexicalEmbedderOptions& options) : options_(options) {}
  LexicalEmbedderOptions options_;
};

}  // namespace vireskill
