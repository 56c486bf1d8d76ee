#include "vireskill/loop/journal.hpp"

#include "core/json_internal.hpp"
#include "loop/journal_file.hpp"
#include "loop/records_json.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill::loop {
namespace {
using nlohmann::json;

/// Calls `each(line_json, where)` for every non-empty line of `text`. A
/// partial last line (a kill mid-write: no newline at the end and not JSON)
/// is dropped; any other line that is not a JSON object of `schema` fails.
template <class F>
Result<void> for_each_line(std::string_view text, const std::string& source, const char* schema, F&& each) {
  std::size_t begin = 0;
  int number = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    const bool last = end == std::string_view::npos;
    const std::string_view line = text.substr(begin, last ? std::string_view::npos : end - begin);
    begin = last ? text.size() : end + 1;
    ++number;
    if (line.empty()) continue;
    const std::string where = source + ":" + std::to_string(number) + ": ";
    auto j = json_detail::parse(line);
    if (!j) {
      if (last) {
        log(LogLevel::warning, "loop.journal", where + "ignoring a partial last journal line");
        break;
      }
      return make_error(ErrorCode::parse_error, where + j.error().message);
    }
    if (!j->is_object() || !j->contains("schema") || !(*j)["schema"].is_string() ||
        (*j)["schema"].get<std::string>() != schema)
      return make_error(ErrorCode::parse_error, where + "not a " + std::string(schema) + " line");
    try {
      if (auto r = each(*j, where); !r) return r;
    } catch (const std::exception& e) {  // a field of the wrong JSON type
      return make_error(ErrorCode::parse_error, where + e.what());
    }
  }
  return ok();
}

}  // namespace

Result<std::vector<TrainingJournalEntry>> parse_training_journal(std::string_view text, const std::string& source) {
  std::vector<TrainingJournalEntry> out;
  std::map<TaskId, int> last_iteration;
  auto r = for_each_line(text, source, kTrainingJournalSchema, [&](const json& j, const std::string& where) -> Result<void> {
    TrainingJournalEntry e;
    e.strategy = j.at("strategy").get<std::string>();
    auto rec = detail::record_from_value(j.at("record"));
    if (!rec) return make_error(ErrorCode::parse_error, where + rec.error().message);
    e.record = std::move(*rec);
    if (e.record.task.empty() || e.record.iteration < 1)
      return make_error(ErrorCode::parse_error, where + "a record needs a task id and an iteration >= 1");
    auto [it, first] = last_iteration.emplace(e.record.task, e.record.iteration);
    if (!first) {
      if (e.record.iteration != it->second + 1)
        return make_error(ErrorCode::corrupt_data,
                          where + "iterations of task '" + e.record.task + "' are not consecutive");
      it->second = e.record.iteration;
    }
    if (j.contains("next_skill") && !j["next_skill"].is_null()) {
      auto s = json_detail::skill_from_value(j["next_skill"]);
      if (!s) return make_error(ErrorCode::parse_error, where + s.error().message);
      e.next_skill = std::move(*s);
    }
    e.next_from_memory = j.contains("next_from_memory") ? j["next_from_memory"].get<bool>() : e.record.from_memory;
    out.push_back(std::move(e));
    return ok();
  });
  if (!r) return r.error();
  return out;
}

Result<std::vector<EvaluationJournalEntry>> parse_evaluation_journal(std::string_view text, const std::string& source) {
  std::vector<EvaluationJournalEntry> out;
  auto r = for_each_line(text, source, kEvaluationJournalSchema, [&](const json& j, const std::string& where) -> Result<void> {
    EvaluationJournalEntry e;
    e.seed = j.at("seed").get<std::uint64_t>();
    e.trials = j.at("trials").get<int>();
    e.reuse_identical_versions = j.at("reuse").get<bool>();
    auto s = detail::score_from_value(j.at("score"));
    if (!s) return make_error(ErrorCode::parse_error, where + s.error().message);
    e.score = std::move(*s);
    out.push_back(std::move(e));
    return ok();
  });
  if (!r) return r.error();
  return out;
}

namespace detail {

Result<void> JournalAppender::open(const std::filesystem::path& path) {
  if (path.empty()) return ok();
  out_.open(path, std::ios::app | std::ios::binary);
  if (!out_) return make_error(ErrorCode::io_error, "cannot open the journal '" + path.string() + "' for appending");
  return ok();
}

Result<void> JournalAppender::append(const json& line) {
  if (!out_.is_open()) return ok();
  const std::string text = json_detail::dump(line) + '\n';
  std::lock_guard lock(mutex_);
  out_.write(text.data(), static_cast<std::streamsize>(text.size()));
  out_.flush();
  if (!out_) return make_error(ErrorCode::io_error, "writing the journal failed");
  return ok();
}

Result<std::string> read_journal_text(const std::filesystem::path& path) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return std::string();
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "cannot read the journal '" + path.string() + "'");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return make_error(ErrorCode::io_error, "reading the journal '" + path.string() + "' failed");
  return text;
}

}  // namespace detail
}  // namespace vireskill::loop
