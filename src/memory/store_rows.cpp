#include "memory/store_rows.hpp"

#include <bit>
#include <cstdint>
#include <cstring>

#include "core/json_internal.hpp"

namespace vireskill::memory_detail {
namespace jd = json_detail;
using jd::dump;
using jd::json;

namespace {

std::uint32_t little_endian(std::uint32_t bits) {
  if constexpr (std::endian::native == std::endian::big)
    bits = (bits >> 24) | ((bits >> 8) & 0xff00u) | ((bits << 8) & 0xff0000u) | (bits << 24);
  return bits;
}
}  // namespace

SkillColumns skill_columns(const Skill& skill) {
  const json doc = jd::to_value(skill);
  return {dump(doc.at("plan")), dump(doc.at("code")), dump(doc.at("provenance")), skill.content_hash()};
}

Result<Skill> skill_from_columns(const std::string& task_id, const std::string& description,
                                 const std::string& plan_json, const std::string& code_json,
                                 const std::string& provenance_json) {
  json doc = {{"task_id", task_id}, {"task_description", description}};
  for (const auto& [name, text] : {std::pair<const char*, const std::string*>{"plan", &plan_json},
                                   {"code", &code_json},
                                   {"provenance", &provenance_json}}) {
    auto j = jd::parse(*text);
    if (!j)
      return make_error(ErrorCode::corrupt_data, std::string("stored ") + name + " of task '" + task_id +
                                                     "' is not valid JSON: " + j.error().message);
    doc[name] = std::move(j).value();
  }
  auto s = jd::skill_from_value(doc);
  if (!s)
    return make_error(ErrorCode::corrupt_data,
                      "stored skill of task '" + task_id + "' does not decode: " + s.error().message);
  return s;
}

Result<std::map<std::string, std::string>> metadata_from_json(const TaskId& task, const std::string& json_text) {
  auto j = jd::parse(json_text);
  if (!j || !j->is_object())
    return make_error(ErrorCode::corrupt_data, "stored metadata of task '" + task + "' is not a JSON object");
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : j->items()) {
    if (!v.is_string())
      return make_error(ErrorCode::corrupt_data, "stored metadata of task '" + task + "' has a non-string value");
    out[k] = v.get<std::string>();
  }
  return out;
}

std::string metadata_to_json(const std::map<std::string, std::string>& metadata) { return dump(json(metadata)); }

bool is_plain_identifier(const std::string& s) {
  if (s.empty() || s.size() > 63 || (s[0] >= '0' && s[0] <= '9')) return false;
  for (const char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

Result<void> check_embedder(const std::string& embedder, int dimension) {
  if (embedder.empty()) return make_error(ErrorCode::invalid_argument, "empty embedder name");
  if (dimension < 1) return make_error(ErrorCode::invalid_argument, "embedding dimension must be >= 1");
  return ok();
}

Result<void> check_vectors(const std::string& embedder, int dimension, std::span<const std::string> texts,
                           std::span<const Embedding> vectors) {
  if (auto r = check_embedder(embedder, dimension); !r) return r;
  if (texts.size() != vectors.size())
    return make_error(ErrorCode::invalid_argument, std::to_string(texts.size()) + " texts but " +
                                                       std::to_string(vectors.size()) + " vectors");
  for (const auto& v : vectors)
    if (static_cast<int>(v.size()) != dimension)
      return make_error(ErrorCode::invalid_argument, "a vector has dimension " + std::to_string(v.size()) +
                                                         ", expected " + std::to_string(dimension));
  return ok();
}

Error stored_dimension_differs(const std::string& embedder, long long stored, int wanted, bool saving) {
  const std::string head = "embeddings stored under '" + embedder + "' have dimension " + std::to_string(stored);
  return make_error(ErrorCode::version_mismatch,
                    saving ? head + "; refusing to add vectors of dimension " + std::to_string(wanted)
                           : head + ", but the embedder now has dimension " + std::to_string(wanted) +
                                 "; two embedders share one name");
}

std::string pack_vector(const Embedding& v) {
  std::string blob(v.size() * 4, '\0');
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::uint32_t bits = little_endian(std::bit_cast<std::uint32_t>(v[i]));
    std::memcpy(blob.data() + 4 * i, &bits, 4);
  }
  return blob;
}

Embedding unpack_vector(const void* data, std::size_t dimension) {
  Embedding v(dimension);
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < dimension; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, p + 4 * i, 4);
    v[i] = std::bit_cast<float>(little_endian(bits));
  }
  return v;
}

}  // namespace vireskill::memory_detail
