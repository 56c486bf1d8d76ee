#pragma once
// EmbeddingCache: persistent storage of text embeddings, keyed by
// (embedder name, text). The Retriever uses it so a memory of 100k skills is
// not re-embedded every time a process starts. Every vector is stored with
// the name and dimension of the embedder that made it; a lookup under one
// embedder never returns another embedder's vector.
//
// Threading: implementations must be safe to call from several threads.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

class VIRESKILL_EXPORT EmbeddingCache : public Interface {
 public:
  /// One entry per text: the stored vector, or nullopt when this embedder
  /// has none for it. invalid_argument for an empty embedder name or a
  /// dimension < 1; version_mismatch when a vector is stored under
  /// `embedder` with a dimension other than `dimension` (two embedders share
  /// a name: refuse rather than mix them).
  Result<std::vector<std::optional<Embedding>>> load_embeddings(const std::string& embedder, int dimension,
                                                                std::span<const std::string> texts);
  /// Stores vectors (texts.size() == vectors.size(), every vector of length
  /// `dimension`; invalid_argument otherwise). Replaces existing entries.
  Result<void> save_embeddings(const std::string& embedder, int dimension, std::span<const std::string> texts,
                               std::span<const Embedding> vectors);
  /// Names of the embedders that have vectors stored, sorted.
  virtual Result<std::vector<std::string>> embedders() = 0;

 protected:
  // What an implementation provides; the public methods check the arguments first.
  virtual Result<std::vector<std::optional<Embedding>>> do_load_embeddings(const std::string& embedder, int dimension,
                                                                           std::span<const std::string> texts) = 0;
  virtual Result<void> do_save_embeddings(const std::string& embedder, int dimension,
                                          std::span<const std::string> texts, std::span<const Embedding> vectors) = 0;
};

}  // namespace vireskill
