// LexicalEmbedder: hashed word uni/bigrams + character trigrams, signed, L2-normalised.
#include "vireskill/models/lexical_embedder.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "vireskill/core/encoding.hpp"

namespace vireskill {
namespace {


// A final avalanche step: FNV's low bits are weak for short keys, and the
// bucket index and the sign are both taken from the hash.
std::uint64_t mix(std::uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return h;
}

// ASCII-only lower-casing and word splitting: bytes >= 0x80 (UTF-8) are kept
// as word characters, so non-English words still hash consistently.
std::vector<std::string> words_of(std::string_view text) {
  std::vector<std::string> words;
  std::string cur;
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    const bool word_char = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c >= 0x80;
    if (c >= 'A' && c <= 'Z') {
      cur.push_back(static_cast<char>(c - 'A' + 'a'));
    } else if (word_char) {
      cur.push_back(ch);
    } else if (!cur.empty()) {
      words.push_back(std::move(cur));
      cur.clear();
    }
  }
  if (!cur.empty()) words.push_back(std::move(cur));
  return words;
}

void add_feature(Embedding& v, std::uint64_t seed, std::string_view feature, float weight) {
  const std::uint64_t h = mix(fnv1a64(feature, seed));
  const auto bucket = static_cast<std::size_t>(h % v.size());
  v[bucket] += (h >> 63) ? weight : -weight;  // signed hashing: collisions cancel on average
}

}  // namespace

Result<std::unique_ptr<LexicalEmbedder>> LexicalEmbedder::create(const LexicalEmbedderOptions& o) {
  if (o.dimension < 16 || o.dimension > 65536)
    return make_error(ErrorCode::invalid_argument,
                      "lexical embedder dimension must be in 16..65536, got " + std::to_string(o.dimension));
  for (float w : {o.unigram_weight, o.bigram_weight, o.char_trigram_weight})
    if (!std::isfinite(w) || w < 0.0f)
      return make_error(ErrorCode::invalid_argument, "lexical embedder weights must be finite and >= 0");
  if (o.unigram_weight == 0.0f && o.bigram_weight == 0.0f && o.char_trigram_weight == 0.0f)
    return make_error(ErrorCode::invalid_argument, "lexical embedder needs at least one non-zero weight");
  return std::unique_ptr<LexicalEmbedder>(new LexicalEmbedder(o));
}

std::string LexicalEmbedder::name() const {
  char buf[128];
  std::snprintf(buf, sizeof buf, "lexical-v1:d=%d,u=%g,b=%g,c=%g", options_.dimension,
                static_cast<double>(options_.unigram_weight), static_cast<double>(options_.bigram_weight),
                static_cast<double>(options_.char_trigram_weight));
  return buf;
}

Embedding LexicalEmbedder::embed_one(std::string_view text) const {
  Embedding v(static_cast<std::size_t>(options_.dimension), 0.0f);
  const auto words = words_of(text);
  // Distinct seeds per feature family so "ab" the word and "ab" the trigram differ.
  const std::uint64_t uni_seed = fnv1a64("u:");
  const std::uint64_t bi_seed = fnv1a64("b:");
  const std::uint64_t tri_seed = fnv1a64("c:");
  std::string scratch;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (options_.unigram_weight > 0.0f) add_feature(v, uni_seed, words[i], options_.unigram_weight);
    if (options_.bigram_weight > 0.0f && i + 1 < words.size()) {
      scratch = words[i];
      scratch.push_back(' ');
      scratch += words[i + 1];
      add_feature(v, bi_seed, scratch, options_.bigram_weight);
    }
    if (options_.char_trigram_weight > 0.0f) {
      scratch = "#" + words[i] + "#";
      for (std::size_t k = 0; k + 3 <= scratch.size(); ++k)
        add_feature(v, tri_seed, std::string_view(scratch).substr(k, 3), options_.char_trigram_weight);
    }
  }
  double norm2 = 0.0;
  for (float x : v) norm2 += static_cast<double>(x) * x;
  if (norm2 > 0.0) {
    const float inv = static_cast<float>(1.0 / std::sqrt(norm2));
    for (float& x : v) x *= inv;
  }
  return v;
}

Result<std::vector<Embedding>> LexicalEmbedder::do_embed(std::span<const std::string> texts) {
  std::vector<Embedding> out;
  out.reserve(texts.size());
  for (const auto& t : texts) out.push_back(embed_one(t));
  return out;
}

}  // namespace vireskill
