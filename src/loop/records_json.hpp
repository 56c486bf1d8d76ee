#pragma once
// Private: JSON forms of loop records (journal lines and reports).

#include <nlohmann/json.hpp>

#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/trainer.hpp"

namespace vireskill::loop::detail {

nlohmann::json to_value(const IterationRecord& r);
Result<IterationRecord> record_from_value(const nlohmann::json& j);
nlohmann::json to_value(const SnapshotScore& s);
Result<SnapshotScore> score_from_value(const nlohmann::json& j);

}  // namespace vireskill::loop::detail
