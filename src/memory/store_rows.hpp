#pragma once
// What the SQL stores (SQLite, PostgreSQL) share: a skill as the columns they
// keep, decoded back with typed errors, and embeddings as float32 bytes.
#include <cstddef>
#include <map>
#include <new>
#include <span>
#include <string>

#include "memory/sql_driver.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/task.hpp"

namespace vireskill::memory_detail {

/// A skill's stored columns (compact JSON, invalid UTF-8 replaced).
struct SkillColumns {
  std::string plan_json, code_json, provenance_json, content_hash;
};
SkillColumns skill_columns(const Skill& skill);

/// A skill from its stored columns; corrupt_data naming the task when a
/// column is not valid JSON or does not decode.
Result<Skill> skill_from_columns(const std::string& task_id, const std::string& description,
                                 const std::string& plan_json, const std::string& code_json,
                                 const std::string& provenance_json);

/// A metadata map stored as a JSON object of strings (corrupt_data otherwise).
Result<std::map<std::string, std::string>> metadata_from_json(const TaskId& task, const std::string& json_text);
std::string metadata_to_json(const std::map<std::string, std::string>& metadata);

/// The EmbeddingCache argument checks every store makes (invalid_argument).
Result<void> check_embedder(const std::string& embedder, int dimension);
Result<void> check_vectors(const std::string& embedder, int dimension, std::span<const std::string> texts,
                           std::span<const Embedding> vectors);
/// version_mismatch: vectors stored under `embedder` have another dimension.
Error stored_dimension_differs(const std::string& embedder, long long stored, int wanted, bool saving);

/// A plain SQL identifier: letters, digits, '_', at most 63 bytes, not
/// starting with a digit (PostgreSQL schema names; safe to quote into SQL).
bool is_plain_identifier(const std::string& s);

/// A store's work `f` with the SqlError it throws (a driver's or the core's)
/// and any other exception turned into an Error value; a corrupt_data error
/// names `location` (the database path or the PostgreSQL memory). The
/// caller holds the store's lock, if it has one yet.
template <class F>
auto store_call(const char* store, const std::string& location, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const SqlError& e) {
    // A damaged row names the task; say which memory it is in (a report reads several).
    if (e.error.code == ErrorCode::corrupt_data && e.error.message.find(location) == std::string::npos)
      return make_error(e.error.code, e.error.message + " (in " + location + ")");
    return e.error;
  } catch (const std::bad_alloc&) {
    return make_error(ErrorCode::internal, std::string("out of memory in the ") + store);
  } catch (const std::exception& e) {
    return make_error(ErrorCode::internal, std::string(store) + ": " + e.what());
  }
}

/// Vectors as float32 little-endian bytes, on every platform.
std::string pack_vector(const Embedding& v);
Embedding unpack_vector(const void* data, std::size_t dimension);

}  // namespace vireskill::memory_detail
