// The BDDL reader: an s-expression scanner that keeps each token's line and
// column, then the problem's sections read from the tree.
#include "vireskill/sim/bddl.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "vireskill/core/encoding.hpp"

namespace vireskill::sim {

namespace {

struct Node {
  bool is_list = false;
  std::string atom;  ///< lower-cased
  std::string raw;   ///< as written (the language instruction keeps its case)
  std::vector<Node> items;
  BddlLocation at;
};

/// Thrown inside the reader only; parse_bddl turns it into a parse_error.
struct BddlFailure {
  BddlLocation at;
  std::string what;
};

[[noreturn]] void fail(BddlLocation at, std::string what) { throw BddlFailure{at, std::move(what)}; }

constexpr int kMaxDepth = 64;        // nesting (hostile input must not exhaust the stack)
constexpr std::size_t kMaxBytes = 4 << 20;

class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text) {}

  Node document() {
    skip();
    if (pos_ >= text_.size()) fail(here(), "empty document: expected '(define (problem ...) ...)'");
    Node root = node(0);
    skip();
    if (pos_ < text_.size()) fail(here(), "text after the closing parenthesis of the document");
    return root;
  }

 private:
  BddlLocation here() const { return {line_, column_}; }
  void advance() {
    if (text_[pos_] == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    ++pos_;
  }
  void skip() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ';') {
        while (pos_ < text_.size() && text_[pos_] != '\n') advance();
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        advance();
      } else {
        break;
      }
    }
  }
  Node node(int depth) {
    if (depth > kMaxDepth) fail(here(), "nested more than " + std::to_string(kMaxDepth) + " levels deep");
    Node n;
    n.at = here();
    if (text_[pos_] == ')') fail(here(), "unexpected ')'");
    if (text_[pos_] == '(') {
      n.is_list = true;
      advance();
      for (;;) {
        skip();
        if (pos_ >= text_.size()) fail(n.at, "this '(' is never closed");
        if (text_[pos_] == ')') {
          advance();
          return n;
        }
        n.items.push_back(node(depth + 1));
      }
    }
    while (pos_ < text_.size() && text_[pos_] != '(' && text_[pos_] != ')' && text_[pos_] != ';' &&
           !std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      const unsigned char c = static_cast<unsigned char>(text_[pos_]);
      if (c < 0x20) fail(here(), "control character in a name");
      n.raw.push_back(static_cast<char>(c));
      advance();
    }
    n.atom = ascii_lower(n.raw);
    return n;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 1, column_ = 1;
};

const Node& atom_at(const Node& list, std::size_t i, const char* what) {
  if (i >= list.items.size()) fail(list.at, std::string("expected ") + what);
  const Node& n = list.items[i];
  if (n.is_list) fail(n.at, std::string("expected ") + what + ", found a list");
  return n;
}

double number(const Node& n, const char* what) {
  if (n.is_list) fail(n.at, std::string("expected a number (") + what + "), found a list");
  double v = 0;
  const char* b = n.raw.data();
  const char* e = b + n.raw.size();
  auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e || !std::isfinite(v)) fail(n.at, std::string("'") + n.raw + "' is not a number (" + what + ")");
  return v;
}

/// `(:ranges ((x0 y0 x1 y1) ...))` / `(:yaw_rotation ((a b)))`: the list of number tuples of a region attribute.
std::vector<std::vector<double>> tuples(const Node& attr, std::size_t arity, const char* what) {
  if (attr.items.size() != 2 || !attr.items[1].is_list) fail(attr.at, std::string("expected (") + attr.items[0].atom + " (...))");
  std::vector<std::vector<double>> out;
  for (const Node& t : attr.items[1].items) {
    if (!t.is_list || t.items.size() != arity)
      fail(t.at, std::string("expected ") + std::to_string(arity) + " numbers (" + what + ")");
    std::vector<double> v;
    for (const Node& x : t.items) v.push_back(number(x, what));
    out.push_back(std::move(v));
  }
  return out;
}

BddlRegion region_of(const Node& r) {
  if (!r.is_list || r.items.empty() || r.items[0].is_list) fail(r.at, "expected a region: (name (:target ...) ...)");
  BddlRegion out;
  out.name = r.items[0].atom;
  out.at = r.at;
  for (std::size_t i = 1; i < r.items.size(); ++i) {
    const Node& a = r.items[i];
    if (!a.is_list || a.items.empty() || a.items[0].is_list) fail(a.at, "expected a region attribute such as (:target name)");
    const std::string& key = a.items[0].atom;
    if (key == ":target") {
      if (a.items.size() != 2) fail(a.at, "expected (:target name)");
      out.target = atom_at(a, 1, "a target name").atom;
    } else if (key == ":ranges") {
      for (auto& v : tuples(a, 4, "x_min y_min x_max y_max")) {
        if (v[0] > v[2] || v[1] > v[3]) fail(a.at, "a range's minimum exceeds its maximum");
        out.ranges.push_back({v[0], v[1], v[2], v[3]});
      }
    } else if (key == ":yaw_rotation") {
      for (auto& v : tuples(a, 2, "yaw_min yaw_max")) out.yaw_rotation = {v[0], v[1]};
    } else if (key == ":rgba") {
      if (a.items.size() != 2 || !a.items[1].is_list || a.items[1].items.size() != 4) fail(a.at, "expected (:rgba (r g b a))");
      std::array<double, 4> c{};
      for (std::size_t k = 0; k < 4; ++k) c[k] = number(a.items[1].items[k], "rgba");
      out.rgba = c;
    } else {
      fail(a.at, "unknown region attribute '" + a.items[0].raw + "' (known: :target, :ranges, :yaw_rotation, :rgba)");
    }
  }
  if (out.target.empty()) fail(r.at, "region '" + out.name + "' has no (:target ...)");
  return out;
}

/// `a b - category c - other`: names typed by the category after each '-'.
std::vector<BddlThing> typed_list(const Node& section, const char* what) {
  std::vector<BddlThing> out;
  std::vector<const Node*> pending;
  for (std::size_t i = 1; i < section.items.size(); ++i) {
    const Node& n = section.items[i];
    if (n.is_list) fail(n.at, std::string("expected ") + what + " names and '- category'");
    if (n.atom == "-") {
      if (pending.empty()) fail(n.at, "'-' with no name before it");
      const Node& cat = atom_at(section, ++i, "a category after '-'");
      if (cat.atom == "-") fail(cat.at, "expected a category after '-'");
      for (const Node* p : pending) out.push_back({p->atom, cat.atom, p->at});
      pending.clear();
    } else {
      pending.push_back(&n);
    }
  }
  if (!pending.empty()) fail(pending.front()->at, std::string("'") + pending.front()->raw + "' has no category ('- category')");
  return out;
}

BddlPredicate predicate_of(const Node& n) {
  if (!n.is_list || n.items.empty() || n.items[0].is_list) fail(n.at, "expected a predicate such as (On a b)");
  BddlPredicate p;
  p.name = n.items[0].atom;
  p.at = n.at;
  const auto& known = bddl_predicates();
  if (std::find(known.begin(), known.end(), p.name) == known.end()) {
    std::string all;
    for (const auto& k : known) all += (all.empty() ? "" : ", ") + k;
    fail(n.items[0].at, "unknown predicate '" + n.items[0].raw + "' (known: " + all + ")");
  }
  for (std::size_t i = 1; i < n.items.size(); ++i) p.args.push_back(atom_at(n, i, "a name").atom);
  return p;
}

BddlCondition condition_of(const Node& n, int depth) {
  if (depth > kMaxDepth) fail(n.at, "goal nested too deeply");
  if (!n.is_list || n.items.empty() || n.items[0].is_list) fail(n.at, "expected a goal: (And ...), (Or ...), (Not ...) or a predicate");
  BddlCondition c;
  c.at = n.at;
  const std::string& head = n.items[0].atom;
  if (head == "and" || head == "or" || head == "not") {
    c.kind = head == "and" ? BddlCondition::Kind::all : head == "or" ? BddlCondition::Kind::any : BddlCondition::Kind::negation;
    for (std::size_t i = 1; i < n.items.size(); ++i) c.children.push_back(condition_of(n.items[i], depth + 1));
    if (c.kind == BddlCondition::Kind::negation && c.children.size() != 1) fail(n.at, "(Not ...) takes exactly one goal");
    return c;
  }
  c.kind = BddlCondition::Kind::predicate;
  c.predicate = predicate_of(n);
  return c;
}

/// Every name a predicate uses must be a fixture, an object or a region
/// whose target exists.
void check_name(const BddlProblem& p, const std::string& a, BddlLocation at, const std::string& where) {
  if (p.thing(a)) return;
  const BddlRegion* r = p.region(a);
  if (!r) fail(at, "'" + a + "' in " + where + " is neither a fixture, an object nor a region (<target>_<region>)");
  if (!p.thing(r->target))
    fail(at, "'" + a + "' in " + where + " is a region of '" + r->target + "' (line " + std::to_string(r->at.line) +
                 "), which is neither a fixture nor an object");
}
void check_names(const BddlProblem& p, const BddlPredicate& pred) {
  for (const auto& a : pred.args) check_name(p, a, pred.at, "(" + pred.name + " ...)");
}
void check_names(const BddlProblem& p, const BddlCondition& c) {
  if (c.kind == BddlCondition::Kind::predicate) return check_names(p, c.predicate);
  for (const auto& child : c.children) check_names(p, child);
}

BddlProblem problem_of(const Node& root, const std::string& source) {
  if (!root.is_list || root.items.empty() || root.items[0].atom != "define")
    fail(root.at, "expected the document to start '(define (problem ...)'");
  BddlProblem p;
  p.source = source;
  std::set<std::string> seen;
  bool has_goal = false;
  BddlLocation interest_at;
  for (std::size_t i = 1; i < root.items.size(); ++i) {
    const Node& s = root.items[i];
    if (!s.is_list || s.items.empty() || s.items[0].is_list) fail(s.at, "expected a section such as (:objects ...)");
    const std::string& key = s.items[0].atom;
    if (!seen.insert(key).second) fail(s.at, "section '" + s.items[0].raw + "' appears twice");
    if (key == "problem") {
      p.problem_class = atom_at(s, 1, "the problem class").atom;
    } else if (key == ":domain") {
      p.domain = atom_at(s, 1, "the domain").atom;
    } else if (key == ":requirements") {
      // accepted and ignored, as LIBERO's reader does
    } else if (key == ":language") {
      for (std::size_t k = 1; k < s.items.size(); ++k)
        p.language += (p.language.empty() ? "" : " ") + atom_at(s, k, "the instruction's words").raw;
    } else if (key == ":regions") {
      for (std::size_t k = 1; k < s.items.size(); ++k) p.regions.push_back(region_of(s.items[k]));
    } else if (key == ":fixtures") {
      p.fixtures = typed_list(s, "fixture");
    } else if (key == ":objects") {
      p.objects = typed_list(s, "object");
    } else if (key == ":obj_of_interest") {
      interest_at = s.at;
      for (std::size_t k = 1; k < s.items.size(); ++k) p.objects_of_interest.push_back(atom_at(s, k, "an object name").atom);
    } else if (key == ":init") {
      for (std::size_t k = 1; k < s.items.size(); ++k) p.init.push_back(predicate_of(s.items[k]));
    } else if (key == ":goal") {
      if (s.items.size() != 2) fail(s.at, "expected (:goal (And ...))");
      p.goal = condition_of(s.items[1], 0);
      has_goal = true;
    } else if (key == ":scene_properties") {
      for (std::size_t k = 1; k < s.items.size(); ++k) {
        const Node& prop = s.items[k];
        if (!prop.is_list || prop.items.size() != 2) fail(prop.at, "expected (:floor style) or (:wall style)");
        p.scene_properties[atom_at(prop, 0, "a property").atom] = atom_at(prop, 1, "a style").atom;
      }
    } else {
      fail(s.items[0].at, "unknown section '" + s.items[0].raw +
                              "' (known: problem, :domain, :requirements, :language, :regions, :fixtures, :objects, "
                              ":obj_of_interest, :init, :goal, :scene_properties)");
    }
  }
  if (p.problem_class.empty()) fail(root.at, "no (problem ...) section");
  if (p.language.empty()) fail(root.at, "no (:language ...) instruction");
  if (!has_goal) fail(root.at, "no (:goal ...) section");
  std::set<std::string> names;
  for (const auto* list : {&p.fixtures, &p.objects})
    for (const auto& t : *list)
      if (!names.insert(t.name).second) fail(t.at, "'" + t.name + "' is declared twice");
  // A region of a target the problem does not declare is kept and listed:
  // LIBERO's own files have such leftovers, and its reader ignores them. Only
  // using one (in :init, :goal or :obj_of_interest) is an error.
  std::set<std::string> keys;
  for (const auto& r : p.regions) {
    if (!p.thing(r.target)) p.dangling_regions.push_back(r.key());
    if (!keys.insert(r.key()).second) fail(r.at, "region '" + r.key() + "' is defined twice");
  }
  for (const auto& o : p.objects_of_interest) check_name(p, o, interest_at, "(:obj_of_interest ...)");
  for (const auto& pred : p.init) check_names(p, pred);
  check_names(p, p.goal);
  return p;
}

}  // namespace

const std::vector<std::string>& bddl_predicates() {
  static const std::vector<std::string> names{"true", "false", "in", "on", "up", "printjointstate",
                                              "open", "close", "turnon", "turnoff"};
  return names;
}

Result<BddlProblem> parse_bddl(std::string_view text, const std::string& source_name) {
  if (text.size() > kMaxBytes)
    return make_error(ErrorCode::parse_error, source_name + ": larger than " + std::to_string(kMaxBytes) + " bytes");
  try {
    Scanner scanner(text);
    return problem_of(scanner.document(), source_name);
  } catch (const BddlFailure& f) {
    return make_error(ErrorCode::parse_error,
                      source_name + ":" + std::to_string(f.at.line) + ":" + std::to_string(f.at.column) + ": " + f.what);
  }
}

Result<BddlProblem> read_bddl_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "cannot read the BDDL file '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_bddl(text.str(), path.string());
}

}  // namespace vireskill::sim
