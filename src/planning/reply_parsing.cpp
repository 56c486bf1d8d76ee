#include "planning/reply_parsing.hpp"

#include <cctype>

#include "vireskill/core/encoding.hpp"

namespace vireskill::planning_detail {
namespace {

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string_view> lines_of(std::string_view text) {
  std::vector<std::string_view> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto nl = text.find('\n', pos);
    const auto end = nl == std::string_view::npos ? text.size() : nl;
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    out.push_back(line);
    if (nl == std::string_view::npos) break;
    pos = nl + 1;
  }
  return out;
}

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }


// A line that begins the next few-shot example (the model ran past its answer).
bool starts_example(std::string_view line) { return starts_with(line, "# Query:") || starts_with(line, "objects ="); }

Error bad(std::string why, std::string_view reply) {
  return make_error(ErrorCode::bad_response, "the planner reply is not a plan: " + why + ". Reply: \"" +
                                                 excerpt(reply) + "\"");
}

// "1. grasp", "2) grasp", "- grasp", "* grasp" -> "grasp".
std::string_view strip_list_marker(std::string_view s) {
  if (starts_with(s, "- ") || starts_with(s, "* ")) return trim(s.substr(2));
  std::size_t i = 0;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
  if (i > 0 && i + 1 < s.size() && (s[i] == '.' || s[i] == ')') && s[i + 1] == ' ') return trim(s.substr(i + 2));
  return s;
}

// Why `instruction` is not a plan line, or nullopt.
std::optional<std::string> line_problem(std::string_view instruction, const PlanLimits& limits) {
  if (instruction.empty()) return "it is empty";
  if (instruction.size() > limits.max_line_chars)
    return "it is " + std::to_string(instruction.size()) + " characters long (at most " +
           std::to_string(limits.max_line_chars) + ")";
  for (char c : instruction) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) return "it contains a control character";
    if (std::string_view("=(){}[];\"`\\<>").find(c) != std::string_view::npos)
      return std::string("it contains '") + c + "', which belongs to code, not to a plan line";
  }
  bool letter = false;
  for (char c : instruction) letter = letter || std::isalpha(static_cast<unsigned char>(c));
  if (!letter) return "it has no words";
  if (instruction.back() == ':') return "it ends with ':' (prose or code, not a plan line)";
  const std::string l = ascii_lower(instruction);
  for (std::string_view kw : {"import ", "from ", "def ", "class ", "return ", "print ", "lambda ", "while "})
    if (starts_with(l, kw)) return "it is Python code";
  return std::nullopt;
}

}  // namespace

std::string strip_fences(std::string_view reply) {
  const auto open = reply.find("```");
  if (open == std::string_view::npos) return std::string(reply);
  const auto nl = reply.find('\n', open);
  if (nl == std::string_view::npos) return {};
  const std::string_view body = reply.substr(nl + 1);
  std::size_t close = std::string_view::npos;
  if (starts_with(body, "```")) close = 0;
  else if (auto c = body.find("\n```"); c != std::string_view::npos) close = c + 1;
  return std::string(body.substr(0, close));
}

std::string clean_code(std::string_view reply) {
  const std::string body = strip_fences(reply);
  const auto lines = lines_of(body);
  std::size_t first = 0;
  while (first < lines.size() && (trim(lines[first]).empty() || starts_example(lines[first]))) ++first;
  std::size_t last = first;
  while (last < lines.size() && !starts_example(lines[last])) ++last;
  while (last > first && trim(lines[last - 1]).empty()) --last;
  std::string out;
  for (std::size_t i = first; i < last; ++i) {
    std::string_view l = lines[i];
    const auto e = l.find_last_not_of(" \t");
    out += e == std::string_view::npos ? std::string_view{} : l.substr(0, e + 1);
    out += '\n';
  }
  return out;
}

bool has_no_statement(std::string_view code) {
  for (auto line : lines_of(code)) {
    const auto t = trim(line);
    if (!t.empty() && t.front() != '#') return false;
  }
  return true;
}

Result<Plan> parse_plan_reply(std::string_view reply, const PlanLimits& limits, bool truncated) {
  const std::string body = strip_fences(reply);
  Plan plan;
  enum class Form { unknown, composer, bare } form = Form::unknown;
  bool done = false;
  int number = 0;
  for (auto raw : lines_of(body)) {
    ++number;
    const std::string_view line = trim(raw);
    if (line.empty()) continue;
    if (line.front() == '#') {
      const std::string l = ascii_lower(line);
      if (starts_with(l, "# done") || l == "#done") {
        done = true;
        break;
      }
      if (starts_with(line, "# Query:") && !plan.steps.empty()) break;  // the model began another example
      continue;                                                        // a comment (or an echoed query)
    }
    if (starts_with(line, "objects =")) {
      if (!plan.steps.empty()) break;
      continue;
    }
    if (plan.steps.empty() && line.back() == ':' && !starts_with(line, "composer(")) continue;  // "Here is the plan:"
    std::string_view instruction;
    Form this_form = Form::bare;
    if (starts_with(line, "composer(")) {
      this_form = Form::composer;
      std::string_view inner = line.substr(9);
      if (inner.empty() || inner.back() != ')')
        return bad("line " + std::to_string(number) + " ('" + excerpt(line, 80) + "') does not end with ')'", reply);
      inner = trim(inner.substr(0, inner.size() - 1));
      if (inner.size() < 2 || (inner.front() != '"' && inner.front() != '\'') || inner.back() != inner.front() ||
          inner.substr(1, inner.size() - 2).find(inner.front()) != std::string_view::npos)
        return bad("line " + std::to_string(number) + " ('" + excerpt(line, 80) +
                       "') must be composer(\"<subtask>\") with one quoted string",
                   reply);
      instruction = trim(inner.substr(1, inner.size() - 2));
    } else {
      instruction = strip_list_marker(line);
    }
    if (form != Form::unknown && form != this_form)
      return bad("line " + std::to_string(number) + " ('" + excerpt(line, 80) +
                     "') mixes bare lines with composer(\"...\") lines",
                 reply);
    form = this_form;
    while (!instruction.empty() && instruction.back() == '.') instruction = trim(instruction.substr(0, instruction.size() - 1));
    if (auto why = line_problem(instruction, limits))
      return bad("line " + std::to_string(number) + " ('" + excerpt(line, 80) + "') is not a plan line: " + *why,
                 reply);
    plan.steps.push_back(Step{std::string(instruction)});
    if (static_cast<int>(plan.steps.size()) > limits.max_lines)
      return bad("it has more than " + std::to_string(limits.max_lines) + " plan lines", reply);
  }
  if (truncated && !done) return bad("it was cut off at the token limit before '# done'", reply);
  if (plan.steps.empty()) return bad("it has no plan lines", reply);
  return plan;
}

std::string excerpt(std::string_view text, std::size_t n) {
  std::string out;
  for (char c : text) {
    if (out.size() >= n) {
      out += "...";
      break;
    }
    out += (c == '\n' || c == '\r' || c == '\t') ? ' ' : c;
  }
  return out;
}

std::string python_list(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) out += ", ";
    out += '\'';
    for (char c : one_line(names[i])) {
      if (c == '\\' || c == '\'') out += '\\';
      out += c;
    }
    out += '\'';
  }
  return out + "]";
}

std::string one_line(std::string_view text) {
  std::string out;
  for (char c : text) out += (c == '\n' || c == '\r' || c == '\t') ? ' ' : c;
  std::string_view t = trim(out);
  while (!t.empty() && t.back() == '.') t = trim(t.substr(0, t.size() - 1));
  return std::string(t);
}

std::string composer_call(std::string_view instruction) {
  std::string out = "composer(\"";
  for (char c : one_line(instruction)) {
    if (c == '\\' || c == '"') out += '\\';
    out += c;
  }
  return out + "\")";
}

std::string as_comment(std::string_view text) {
  std::string out;
  for (auto line : lines_of(text)) {
    if (!out.empty()) out += '\n';
    out += "# ";
    out += trim(line);
  }
  return out;
}

}  // namespace vireskill::planning_detail
