#pragma once
// Private: cleaning model replies (code fences, echoed prompt lines) and
// reading plan lines out of them, and rendering values into prompts.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/plan.hpp"

namespace vireskill::planning_detail {

/// The content of the first ``` fenced block (the language tag line
/// dropped; an unclosed fence runs to the end), or the whole text when there
/// is no fence.
std::string strip_fences(std::string_view reply);

/// A generated program: fences stripped, leading echoes of the prompt's
/// `# Query:` / `objects =` lines dropped, cut where the model started the
/// next example, trailing blank lines removed, one final newline.
std::string clean_code(std::string_view reply);

/// True when `code` has no statement (only blank lines and comments).
bool has_no_statement(std::string_view code);

struct PlanLimits {
  int max_lines = 30;
  std::size_t max_line_chars = 200;
};

/// Plan lines from a planner / repair reply: `composer("...")` lines or bare
/// lines (not both), comments skipped, stopping at `# done`. bad_response
/// naming the offending line, with an excerpt of the reply, otherwise.
/// `truncated` (finish_reason "length") without `# done` is bad_response too.
Result<Plan> parse_plan_reply(std::string_view reply, const PlanLimits& limits, bool truncated);

/// At most `n` characters of `text` on one line, for error messages.
std::string excerpt(std::string_view text, std::size_t n = 300);

/// `['red block', 'basket']`, quoted the way Python prints a list of str.
std::string python_list(const std::vector<std::string>& names);

/// Text for one prompt line: newlines become spaces, surrounding blanks and
/// trailing periods removed (the template adds its own '.').
std::string one_line(std::string_view text);

/// `composer("grasp the cup")`, escaping quotes and backslashes.
std::string composer_call(std::string_view instruction);

/// Every line of `text` as a `# ` comment line (no trailing newline).
std::string as_comment(std::string_view text);

}  // namespace vireskill::planning_detail
