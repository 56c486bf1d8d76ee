// Lexer and parser for the LMP subset (Python's grammar, cut down), plus the
// validation that turns everything outside the subset into a code_error with
// a hint. Recursion depth is bounded by Budgets::max_nesting_depth, and every
// AST node records its depth, so a 100 000-term `1+1+...` cannot overflow the
// evaluator's stack later.

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <unordered_map>

#include "lmp/internal.hpp"

namespace vireskill::lmp {
namespace {

enum class Tok : std::uint8_t { name, integer, real, string, op, newline, indent, dedent, end };

struct Token {
  Tok kind = Tok::end;
  int line = 1, column = 1;
  std::string text;        // name / op / decoded string / raw f-string body
  std::int64_t int_value = 0;
  double real_value = 0;
  bool is_fstring = false;
  int body_column = 0;     // column where an f-string's body starts
};

bool is_ident_start(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool is_ident_char(char c) { return is_ident_start(c) || (c >= '0' && c <= '9'); }

class Lexer {
 public:
  Lexer(std::string_view src, int line_offset = 0, int column_offset = 0, bool expression_mode = false)
      : src_(src), line_(1 + line_offset), line_start_col_offset_(column_offset), expression_mode_(expression_mode) {}

  std::vector<Token> run() {
    std::vector<Token> out;
    indents_.push_back(0);
    bool at_line_start = !expression_mode_;
    while (true) {
      if (at_line_start) {
        at_line_start = false;
        if (!handle_indent(out)) break;
      }
      skip_spaces();
      if (pos_ >= src_.size()) break;
      const char c = src_[pos_];
      if (c == '#') {
        while (pos_ < src_.size() && src_[pos_] != '\n') ++pos_;
        continue;
      }
      if (c == '\\') {
        // Explicit line continuation: backslash-newline joins lines.
        if (pos_ + 1 < src_.size() && src_[pos_ + 1] == '\n') {
          pos_ += 2;
          new_line();
          continue;
        }
        if (pos_ + 2 < src_.size() && src_[pos_ + 1] == '\r' && src_[pos_ + 2] == '\n') {
          pos_ += 3;
          new_line();
          continue;
        }
        fail_at(line_, col(), "unexpected character '\\' (a backslash is only allowed at the end of a line)");
      }
      if (c == '\n' || c == '\r') {
        if (c == '\r' && pos_ + 1 < src_.size() && src_[pos_ + 1] == '\n') ++pos_;
        ++pos_;
        if (brackets_.empty() && !expression_mode_) {
          if (!out.empty() && out.back().kind != Tok::newline && out.back().kind != Tok::indent &&
              out.back().kind != Tok::dedent)
            push(out, Tok::newline, "", line_, col());
          new_line();
          at_line_start = true;
        } else {
          new_line();
        }
        continue;
      }
      lex_token(out);
    }
    if (!brackets_.empty())
      fail_at(brackets_.back().line, brackets_.back().column,
              std::string("'") + brackets_.back().ch + "' was never closed");
    if (!out.empty() && out.back().kind != Tok::newline && out.back().kind != Tok::dedent && !expression_mode_)
      push(out, Tok::newline, "", line_, col());
    while (indents_.size() > 1) {
      indents_.pop_back();
      push(out, Tok::dedent, "", line_, col());
    }
    push(out, Tok::end, "", line_, col());
    return out;
  }

 private:
  struct Bracket {
    char ch;
    int line, column;
  };
  std::string_view src_;
  std::size_t pos_ = 0;
  std::size_t line_begin_ = 0;
  int line_;
  int line_start_col_offset_;
  bool expression_mode_;
  std::vector<int> indents_;
  std::vector<Bracket> brackets_;

  int col() const { return static_cast<int>(pos_ - line_begin_) + 1 + line_start_col_offset_; }
  void new_line() {
    ++line_;
    line_begin_ = pos_;
    line_start_col_offset_ = 0;
  }
  static void push(std::vector<Token>& out, Tok k, std::string text, int line, int column) {
    Token t;
    t.kind = k;
    t.text = std::move(text);
    t.line = line;
    t.column = column;
    out.push_back(std::move(t));
  }
  void skip_spaces() {
    while (pos_ < src_.size() && (src_[pos_] == ' ' || src_[pos_] == '\t' || src_[pos_] == '\f')) ++pos_;
  }

  // Returns false at end of input.
  bool handle_indent(std::vector<Token>& out) {
    while (true) {
      int width = 0;
      while (pos_ < src_.size() && (src_[pos_] == ' ' || src_[pos_] == '\t' || src_[pos_] == '\f')) {
        if (src_[pos_] == '\t') width = (width / 8 + 1) * 8;
        else if (src_[pos_] == ' ') ++width;
        ++pos_;
      }
      if (pos_ >= src_.size()) return false;
      const char c = src_[pos_];
      if (c == '#') {  // comment-only line: no indentation meaning
        while (pos_ < src_.size() && src_[pos_] != '\n') ++pos_;
      }
      if (pos_ < src_.size() && (src_[pos_] == '\n' || src_[pos_] == '\r')) {
        if (src_[pos_] == '\r' && pos_ + 1 < src_.size() && src_[pos_ + 1] == '\n') ++pos_;
        ++pos_;
        new_line();
        continue;
      }
      if (pos_ >= src_.size()) return false;
      if (width > indents_.back()) {
        if (out.empty() || out.back().kind != Tok::newline || !opens_block_)
          fail_at(line_, col(), "unexpected indent. Hint: only the body of an if/elif/else/for is indented");
        indents_.push_back(width);
        push(out, Tok::indent, "", line_, col());
      } else {
        while (width < indents_.back()) {
          indents_.pop_back();
          push(out, Tok::dedent, "", line_, col());
        }
        if (width != indents_.back())
          fail_at(line_, col(), "unindent does not match any outer indentation level");
      }
      opens_block_ = false;
      return true;
    }
  }
  bool opens_block_ = false;  // the last logical line ended with ':'

  void lex_token(std::vector<Token>& out) {
    const char c = src_[pos_];
    const int start_col = col();
    // String prefixes: f, r, fr, rf (any case). b/u are refused.
    if (is_ident_start(c)) {
      std::size_t end = pos_;
      while (end < src_.size() && is_ident_char(src_[end])) ++end;
      std::string_view word = src_.substr(pos_, end - pos_);
      if (end < src_.size() && (src_[end] == '\'' || src_[end] == '"') && word.size() <= 2) {
        std::string lower;
        for (char ch : word) lower.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(ch))));
        if (lower == "f" || lower == "r" || lower == "fr" || lower == "rf" || lower == "u") {
          pos_ = end;
          lex_string(out, lower.find('f') != std::string::npos, lower.find('r') != std::string::npos, start_col);
          return;
        }
        if (lower.find('b') != std::string::npos)
          fail_at(line_, start_col, "bytes literals are not supported. Hint: use a normal string");
      }
      pos_ = end;
      push(out, Tok::name, std::string(word), line_, start_col);
      opens_block_ = false;
      return;
    }
    if ((c >= '0' && c <= '9') || (c == '.' && pos_ + 1 < src_.size() && src_[pos_ + 1] >= '0' && src_[pos_ + 1] <= '9')) {
      lex_number(out, start_col);
      opens_block_ = false;
      return;
    }
    if (c == '\'' || c == '"') {
      lex_string(out, false, false, start_col);
      opens_block_ = false;
      return;
    }
    static constexpr std::string_view three[] = {"**=", "//=", "...", ">>=", "<<="};
    static constexpr std::string_view two[] = {"**", "//", "==", "!=", "<=", ">=", "+=", "-=", "*=", "/=", "%=",
                                               "->", ":=", "<<", ">>", "&=", "|=", "^=", "@="};
    std::string op;
    for (auto t : three)
      if (src_.substr(pos_, 3) == t) op = t;
    if (op.empty())
      for (auto t : two)
        if (src_.substr(pos_, 2) == t) op = t;
    if (op.empty()) {
      if (std::strchr("+-*/%<>=()[]{},:.;@&|^~!", c) == nullptr || c == '\0') {
        std::string shown = (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) >= 127)
                                ? "non-ASCII or control character"
                                : std::string("character '") + c + "'";
        fail_at(line_, start_col, "unexpected " + shown + " outside a string");
      }
      op = std::string(1, c);
    }
    pos_ += op.size();
    if (op == "(" || op == "[" || op == "{") {
      if (brackets_.size() >= 200) fail_at(line_, start_col, "brackets nested too deeply");
      brackets_.push_back({op[0], line_, start_col});
    } else if (op == ")" || op == "]" || op == "}") {
      const char want = op == ")" ? '(' : op == "]" ? '[' : '{';
      if (brackets_.empty() || brackets_.back().ch != want)
        fail_at(line_, start_col, "unmatched '" + op + "'");
      brackets_.pop_back();
    }
    opens_block_ = (op == ":" && brackets_.empty());
    push(out, Tok::op, op, line_, start_col);
  }

  void lex_number(std::vector<Token>& out, int start_col) {
    std::size_t end = pos_;
    std::string digits;
    bool is_real = false;
    int base = 10;
    if (src_[end] == '0' && end + 1 < src_.size() && std::strchr("xXoObB", src_[end + 1]) && src_[end + 1] != '\0') {
      const char b = static_cast<char>(std::tolower(static_cast<unsigned char>(src_[end + 1])));
      base = b == 'x' ? 16 : b == 'o' ? 8 : 2;
      end += 2;
      while (end < src_.size() && (std::isxdigit(static_cast<unsigned char>(src_[end])) || src_[end] == '_')) {
        if (src_[end] != '_') digits.push_back(src_[end]);
        ++end;
      }
    } else {
      auto take_digits = [&] {
        while (end < src_.size() && ((src_[end] >= '0' && src_[end] <= '9') || src_[end] == '_')) {
          if (src_[end] != '_') digits.push_back(src_[end]);
          ++end;
        }
      };
      take_digits();
      if (end < src_.size() && src_[end] == '.') {
        is_real = true;
        digits.push_back('.');
        ++end;
        take_digits();
      }
      if (end < src_.size() && (src_[end] == 'e' || src_[end] == 'E')) {
        std::size_t e = end + 1;
        if (e < src_.size() && (src_[e] == '+' || src_[e] == '-')) ++e;
        if (e < src_.size() && src_[e] >= '0' && src_[e] <= '9') {
          is_real = true;
          digits.append(src_.substr(end, e - end));
          end = e;
          take_digits();
        }
      }
    }
    if (end < src_.size() && (src_[end] == 'j' || src_[end] == 'J'))
      fail_at(line_, start_col, "complex numbers are not supported");
    if (end < src_.size() && is_ident_char(src_[end]))
      fail_at(line_, start_col, "invalid number literal");
    pos_ = end;
    Token t;
    t.line = line_;
    t.column = start_col;
    if (is_real) {
      t.kind = Tok::real;
      char* stop = nullptr;
      t.real_value = std::strtod(digits.c_str(), &stop);
    } else {
      t.kind = Tok::integer;
      if (digits.empty()) fail_at(line_, start_col, "invalid number literal");
      std::int64_t v = 0;
      auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v, base);
      if (ec != std::errc() || p != digits.data() + digits.size())
        fail_at(line_, start_col, "integer literal is too large (integers are 64-bit)");
      t.int_value = v;
    }
    out.push_back(std::move(t));
  }

  void lex_string(std::vector<Token>& out, bool is_f, bool is_raw, int start_col) {
    const char q = src_[pos_];
    const bool triple = src_.substr(pos_, 3) == std::string(3, q);
    const int start_line = line_;
    pos_ += triple ? 3 : 1;
    const int body_col = col();
    std::string raw;
    while (true) {
      if (pos_ >= src_.size())
        fail_at(start_line, start_col, "unterminated string literal");
      const char c = src_[pos_];
      if (triple) {
        if (src_.substr(pos_, 3) == std::string(3, q)) {
          pos_ += 3;
          break;
        }
      } else if (c == q) {
        ++pos_;
        break;
      }
      if (c == '\n') {
        if (!triple) fail_at(start_line, start_col, "unterminated string literal (strings end on the same line)");
        raw.push_back(c);
        ++pos_;
        new_line();
        continue;
      }
      if (c == '\\' && pos_ + 1 < src_.size()) {
        raw.push_back(c);
        raw.push_back(src_[pos_ + 1]);
        if (src_[pos_ + 1] == '\n') {
          pos_ += 2;
          new_line();
          continue;
        }
        pos_ += 2;
        continue;
      }
      raw.push_back(c);
      ++pos_;
    }
    Token t;
    t.kind = Tok::string;
    t.line = start_line;
    t.column = start_col;
    t.is_fstring = is_f;
    t.body_column = body_col;
    if (is_f) {
      t.text = std::move(raw);  // decoded by the parser, part by part
      if (is_raw) t.int_value = 1;
    } else {
      t.text = is_raw ? std::move(raw) : decode_escapes(raw, start_line, start_col);
    }
    out.push_back(std::move(t));
  }

 public:
  static std::string decode_escapes(std::string_view raw, int line, int column) {
    std::string s;
    s.reserve(raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] != '\\' || i + 1 >= raw.size()) {
        s.push_back(raw[i]);
        continue;
      }
      const char e = raw[++i];
      switch (e) {
        case 'n': s.push_back('\n'); break;
        case 't': s.push_back('\t'); break;
        case 'r': s.push_back('\r'); break;
        case '0': s.push_back('\0'); break;
        case '\\': s.push_back('\\'); break;
        case '\'': s.push_back('\''); break;
        case '"': s.push_back('"'); break;
        case '\n': break;
        case 'x': {
          if (i + 2 >= raw.size()) fail_at(line, column, "truncated \\x escape");
          int v = 0;
          auto [p, ec] = std::from_chars(raw.data() + i + 1, raw.data() + i + 3, v, 16);
          if (ec != std::errc() || p != raw.data() + i + 3) fail_at(line, column, "invalid \\x escape");
          s.push_back(static_cast<char>(v));
          i += 2;
          break;
        }
        default:
          s.push_back('\\');
          s.push_back(e);
      }
    }
    return s;
  }
};

// Hints for statements and keywords outside the subset.
struct KeywordHint {
  std::string_view word;
  std::string_view message;
};
constexpr KeywordHint kRefusedKeywords[] = {
    {"import", "'import' is not allowed: every function you may use is already available (np too)"},
    {"from", "'from ... import' is not allowed: every function you may use is already available"},
    {"def", "defining functions with 'def' is not allowed. Hint: write the steps inline, or use a for loop"},
    {"class", "'class' is not allowed. Hint: use dicts, lists and tuples for data"},
    {"lambda", "'lambda' is not allowed. Hint: compute the value inline"},
    {"with", "'with' is not allowed: there are no files or resources to manage"},
    {"try", "'try/except' is not allowed. Hint: check the condition with if/else instead"},
    {"except", "'try/except' is not allowed. Hint: check the condition with if/else instead"},
    {"finally", "'try/finally' is not allowed"},
    {"raise", "'raise' is not allowed. Hint: set ret_val and let the program end"},
    {"global", "'global' is not allowed: all variables are already global"},
    {"nonlocal", "'nonlocal' is not allowed"},
    {"while", "'while' loops are not allowed. Hint: use 'for i in range(n):' with an explicit bound"},
    {"del", "'del' is not allowed. Hint: assign None or build a new list"},
    {"assert", "'assert' is not allowed. Hint: use if/else"},
    {"return", "'return' is not allowed (there are no functions). Hint: assign the result to ret_val"},
    {"yield", "'yield' is not allowed"},
    {"async", "'async' is not allowed"},
    {"await", "'await' is not allowed"},
    {"match", ""},  // soft keyword: only refused when used as a statement with ':' (handled as a name otherwise)
};

std::string_view refused_keyword(std::string_view word) {
  for (const auto& k : kRefusedKeywords)
    if (k.word == word && !k.message.empty()) return k.message;
  return {};
}

bool is_reserved(std::string_view w) {
  static constexpr std::string_view words[] = {"if", "elif", "else", "for", "in", "not", "and", "or", "is",
                                               "True", "False", "None", "break", "continue", "pass"};
  for (auto x : words)
    if (x == w) return true;
  return !refused_keyword(w).empty();
}

class Parser {
 public:
  Parser(std::vector<Token> tokens, Program& program, const Budgets& budgets, int depth_base = 0)
      : toks_(std::move(tokens)), program_(program), max_depth_(budgets.max_nesting_depth), budgets_(budgets),
        depth_(depth_base) {}

  Block parse_file() {
    Block body;
    while (peek().kind != Tok::end) {
      if (peek().kind == Tok::newline) {
        ++pos_;
        continue;
      }
      if (peek().kind == Tok::indent) fail_here("unexpected indent");
      parse_statement(body);
    }
    return body;
  }

  ExprPtr parse_fstring_expression() {
    auto e = parse_testlist();
    if (peek().kind != Tok::end) fail_here("unexpected '" + peek().text + "' in f-string expression");
    return e;
  }

 private:
  std::vector<Token> toks_;
  std::size_t pos_ = 0;
  Program& program_;
  int max_depth_;
  const Budgets& budgets_;
  int depth_ = 0;
  int loop_depth_ = 0;

  struct DepthGuard {
    Parser& p;
    explicit DepthGuard(Parser& parser) : p(parser) {
      if (++p.depth_ > p.max_depth_)
        p.fail_here("code is nested too deeply (more than " + std::to_string(p.max_depth_) +
                    " levels). Hint: split the expression into several assignments");
    }
    ~DepthGuard() { --p.depth_; }
  };

  const Token& peek(std::size_t ahead = 0) const { return toks_[std::min(pos_ + ahead, toks_.size() - 1)]; }
  const Token& next() { return toks_[std::min(pos_++, toks_.size() - 1)]; }
  bool at_op(std::string_view op) const { return peek().kind == Tok::op && peek().text == op; }
  bool at_name(std::string_view w) const { return peek().kind == Tok::name && peek().text == w; }
  bool accept_op(std::string_view op) {
    if (!at_op(op)) return false;
    ++pos_;
    return true;
  }
  [[noreturn]] void fail_here(std::string msg) const { fail_at(peek().line, peek().column, std::move(msg)); }
  void expect_op(std::string_view op, std::string_view context) {
    if (!accept_op(op)) fail_here("expected '" + std::string(op) + "' " + std::string(context) + ", found " + describe(peek()));
  }
  static std::string describe(const Token& t) {
    switch (t.kind) {
      case Tok::newline: return "end of line";
      case Tok::indent: return "an indented block";
      case Tok::dedent: return "end of block";
      case Tok::end: return "end of program";
      case Tok::string: return "a string";
      case Tok::integer:
      case Tok::real: return "a number";
      default: return "'" + t.text + "'";
    }
  }

  ExprPtr node(ExprKind k, const Token& at) {
    auto e = std::make_unique<Expr>();
    e->kind = k;
    e->line = at.line;
    e->column = at.column;
    return e;
  }
  // Record the node's depth from its children; refuse trees deeper than the budget
  // allows (left-deep chains like 1+1+1+... are built iteratively but evaluated recursively).
  ExprPtr finish(ExprPtr e) {
    int d = 0;
    for (auto& c : e->children) d = std::max(d, c->depth);
    for (auto& p : e->parts)
      if (p.expr) d = std::max(d, p.expr->depth);
    e->depth = d + 1;
    if (e->depth > 4 * max_depth_)
      fail_at(e->line, e->column,
              "expression is too long or nested too deeply. Hint: split it into several assignments");
    return e;
  }

  int slot_for(const std::string& name) {
    for (std::size_t i = 0; i < program_.slot_names.size(); ++i)
      if (program_.slot_names[i] == name) return static_cast<int>(i);
    program_.slot_names.push_back(name);
    program_.slot_assigned.push_back(false);
    program_.slot_read.push_back(false);
    program_.first_use.push_back({});
    return static_cast<int>(program_.slot_names.size() - 1);
  }

  void check_identifier(const Token& t) {
    if (t.text.size() >= 2 && t.text[0] == '_' && t.text[1] == '_')
      fail_at(t.line, t.column,
              "names starting with '__' (like '" + t.text + "') are not allowed in LMP programs");
    if (auto hint = refused_keyword(t.text); !hint.empty()) fail_at(t.line, t.column, std::string(hint));
  }

  // ---------------------------------------------------------------- statements

  void parse_statement(Block& out) {
    const Token& t = peek();
    if (t.kind == Tok::name) {
      if (t.text == "if") return out.push_back(parse_if());
      if (t.text == "for") return out.push_back(parse_for());
      if (t.text == "elif" || t.text == "else")
        fail_here("'" + t.text + "' without a matching 'if'");
      if (auto hint = refused_keyword(t.text); !hint.empty()) fail_here(std::string(hint));
    }
    parse_simple_line(out);
  }

  void parse_simple_line(Block& out) {
    while (true) {
      out.push_back(parse_small());
      if (accept_op(";")) {
        if (peek().kind == Tok::newline || peek().kind == Tok::end) break;
        continue;
      }
      break;
    }
    if (peek().kind == Tok::newline) {
      ++pos_;
      return;
    }
    if (peek().kind == Tok::end || peek().kind == Tok::dedent) return;
    fail_here("unexpected " + describe(peek()) + " after a complete statement. Hint: put one statement per line");
  }

  StmtPtr stmt(StmtKind k, const Token& at) {
    auto s = std::make_unique<Stmt>();
    s->kind = k;
    s->line = at.line;
    s->column = at.column;
    return s;
  }

  StmtPtr parse_small() {
    const Token at = peek();
    if (at.kind == Tok::name) {
      if (at.text == "pass") {
        ++pos_;
        return stmt(StmtKind::pass, at);
      }
      if (at.text == "break" || at.text == "continue") {
        ++pos_;
        if (loop_depth_ == 0) fail_at(at.line, at.column, "'" + at.text + "' outside a for loop");
        return stmt(at.text == "break" ? StmtKind::break_ : StmtKind::continue_, at);
      }
      if (auto hint = refused_keyword(at.text); !hint.empty()) fail_here(std::string(hint));
      if (at.text == "if" || at.text == "for" || at.text == "elif" || at.text == "else")
        fail_here("'" + at.text + "' must start its own line");
    }
    if (peek().kind == Tok::indent) fail_here("unexpected indent");
    ExprPtr first = parse_testlist(true);
    if (at_op("=")) {
      auto s = stmt(StmtKind::assign, at);
      std::vector<ExprPtr> chain;
      chain.push_back(std::move(first));
      while (accept_op("=")) chain.push_back(parse_testlist(true));
      s->value = std::move(chain.back());
      chain.pop_back();
      for (auto& target : chain) {
        mark_target(*target, false);
        s->targets.push_back(std::move(target));
      }
      return s;
    }
    static constexpr std::pair<std::string_view, Op> aug[] = {
        {"+=", Op::add}, {"-=", Op::sub}, {"*=", Op::mul}, {"/=", Op::div},
        {"//=", Op::floordiv}, {"%=", Op::mod}, {"**=", Op::pow}};
    for (auto [text, op] : aug) {
      if (at_op(text)) {
        ++pos_;
        auto s = stmt(StmtKind::augassign, at);
        s->op = op;
        if (first->kind != ExprKind::name && first->kind != ExprKind::subscript)
          fail_at(first->line, first->column, "augmented assignment needs a single name or subscript on the left");
        mark_target(*first, true);
        s->targets.push_back(std::move(first));
        s->value = parse_testlist();
        return s;
      }
    }
    for (std::string_view bad : {">>=", "<<=", "&=", "|=", "^=", "@="})
      if (at_op(bad)) fail_here("operator '" + std::string(bad) + "' is not supported");
    if (at_op(":")) fail_here("variable annotations ('x: int = ...') are not supported. Hint: write 'x = ...'");
    auto s = stmt(StmtKind::expr, at);
    s->value = std::move(first);
    return s;
  }

  // Validate an assignment target and record the names it binds.
  void mark_target(Expr& e, bool also_read) {
    switch (e.kind) {
      case ExprKind::name:
        program_.slot_assigned[static_cast<std::size_t>(e.slot)] = true;
        if (!also_read) {
          // A pure store is not a read: undo the read recorded while parsing it.
          unread_.push_back(e.slot);
        }
        return;
      case ExprKind::tuple:
      case ExprKind::list:
        if (also_read) fail_at(e.line, e.column, "augmented assignment to a tuple is not allowed");
        for (auto& c : e.children) mark_target(*c, false);
        return;
      case ExprKind::subscript:
        return;
      case ExprKind::attribute:
        fail_at(e.line, e.column,
                "assigning to an attribute ('" + e.text + "') is not allowed. Hint: use a variable or a dict");
      case ExprKind::call:
        fail_at(e.line, e.column, "cannot assign to a function call. Hint: did you mean '=='?");
      default:
        fail_at(e.line, e.column, "cannot assign to this expression. Hint: the left side of '=' must be a name, "
                                  "a subscript like m[x, y, z], or a tuple of names");
    }
  }

 public:
  std::vector<int> unread_;  // names whose only "read" so far was as a store target
 private:

  Block parse_block() {
    expect_op(":", "to start the block");
    DepthGuard guard(*this);
    Block body;
    if (peek().kind != Tok::newline) {  // `if x: y = 1` on one line
      parse_simple_line(body);
      return body;
    }
    ++pos_;
    if (peek().kind != Tok::indent) fail_here("expected an indented block");
    ++pos_;
    while (peek().kind != Tok::dedent && peek().kind != Tok::end) {
      if (peek().kind == Tok::newline) {
        ++pos_;
        continue;
      }
      parse_statement(body);
    }
    if (peek().kind == Tok::dedent) ++pos_;
    return body;
  }

  StmtPtr parse_if() {
    auto s = stmt(StmtKind::if_, next());
    s->conditions.push_back(parse_test());
    s->bodies.push_back(parse_block());
    while (at_name("elif")) {
      ++pos_;
      s->conditions.push_back(parse_test());
      s->bodies.push_back(parse_block());
    }
    if (at_name("else")) {
      ++pos_;
      s->bodies.push_back(parse_block());
    }
    return s;
  }

  StmtPtr parse_for() {
    auto s = stmt(StmtKind::for_, next());
    ExprPtr target = parse_target_list();
    mark_target(*target, false);
    if (!at_name("in")) fail_here("expected 'in' in the for statement, found " + describe(peek()));
    ++pos_;
    s->value = parse_testlist();
    s->targets.push_back(std::move(target));
    ++loop_depth_;
    s->bodies.push_back(parse_block());
    --loop_depth_;
    if (at_name("else")) fail_here("'for ... else' is not supported. Hint: use a flag variable");
    return s;
  }

  // for-loop targets: names and (nested) tuples of names, parsed without 'in'.
  ExprPtr parse_target_list() {
    const Token at = peek();
    std::vector<ExprPtr> items;
    bool comma = false;
    while (true) {
      items.push_back(parse_or_bitwise_free());
      if (!accept_op(",")) break;
      comma = true;
      if (at_name("in")) break;
    }
    if (!comma) return std::move(items.front());
    auto t = node(ExprKind::tuple, at);
    t->children = std::move(items);
    return finish(std::move(t));
  }
  ExprPtr parse_or_bitwise_free() { return parse_arith(); }

  // ---------------------------------------------------------------- expressions

  ExprPtr parse_testlist(bool allow_star_error = false) {
    (void)allow_star_error;
    const Token at = peek();
    if (at_op("*")) fail_here("starred expressions ('*x') are not supported");
    ExprPtr first = parse_test();
    if (!at_op(",")) return first;
    auto t = node(ExprKind::tuple, at);
    t->children.push_back(std::move(first));
    while (accept_op(",")) {
      if (ends_testlist()) break;
      if (at_op("*")) fail_here("starred expressions ('*x') are not supported");
      t->children.push_back(parse_test());
    }
    return finish(std::move(t));
  }
  bool ends_testlist() const {
    const Token& t = peek();
    if (t.kind == Tok::newline || t.kind == Tok::end || t.kind == Tok::dedent) return true;
    return t.kind == Tok::op && (t.text == "=" || t.text == ")" || t.text == "]" || t.text == "}" || t.text == ";" ||
                                 t.text == ":" || (t.text.size() == 2 && t.text[1] == '=' && t.text != "==" &&
                                                   t.text != "!=" && t.text != "<=" && t.text != ">="));
  }

  ExprPtr parse_test() {
    DepthGuard guard(*this);
    if (at_name("lambda")) fail_here(std::string(refused_keyword("lambda")));
    const Token at = peek();
    ExprPtr value = parse_or();
    if (at_op(":=")) fail_here("the walrus operator ':=' is not supported. Hint: assign on its own line");
    if (!at_name("if")) return value;
    ++pos_;
    auto e = node(ExprKind::ifexp, at);
    ExprPtr cond = parse_or();
    if (!at_name("else")) fail_here("conditional expression needs 'else', found " + describe(peek()));
    ++pos_;
    ExprPtr other = parse_test();
    e->children.push_back(std::move(cond));
    e->children.push_back(std::move(value));
    e->children.push_back(std::move(other));
    return finish(std::move(e));
  }

  ExprPtr parse_or() {
    const Token at = peek();
    ExprPtr left = parse_and();
    while (at_name("or")) {
      ++pos_;
      auto e = node(ExprKind::boolop, at);
      e->op = Op::or_;
      e->children.push_back(std::move(left));
      e->children.push_back(parse_and());
      left = finish(std::move(e));
    }
    return left;
  }
  ExprPtr parse_and() {
    const Token at = peek();
    ExprPtr left = parse_not();
    while (at_name("and")) {
      ++pos_;
      auto e = node(ExprKind::boolop, at);
      e->op = Op::and_;
      e->children.push_back(std::move(left));
      e->children.push_back(parse_not());
      left = finish(std::move(e));
    }
    return left;
  }
  ExprPtr parse_not() {
    if (at_name("not")) {
      DepthGuard guard(*this);
      const Token at = next();
      auto e = node(ExprKind::unary, at);
      e->op = Op::not_;
      e->children.push_back(parse_not());
      return finish(std::move(e));
    }
    return parse_comparison();
  }

  bool compare_op(Op& op) {
    const Token& t = peek();
    if (t.kind == Tok::op) {
      static constexpr std::pair<std::string_view, Op> ops[] = {{"<", Op::lt},  {"<=", Op::le}, {">", Op::gt},
                                                                {">=", Op::ge}, {"==", Op::eq}, {"!=", Op::ne}};
      for (auto [s, o] : ops)
        if (t.text == s) {
          ++pos_;
          op = o;
          return true;
        }
      return false;
    }
    if (t.kind != Tok::name) return false;
    if (t.text == "in") {
      ++pos_;
      op = Op::in;
      return true;
    }
    if (t.text == "not" && peek(1).kind == Tok::name && peek(1).text == "in") {
      pos_ += 2;
      op = Op::not_in;
      return true;
    }
    if (t.text == "is") {
      ++pos_;
      if (at_name("not")) {
        ++pos_;
        op = Op::is_not;
      } else {
        op = Op::is;
      }
      return true;
    }
    return false;
  }

  ExprPtr parse_comparison() {
    const Token at = peek();
    ExprPtr first = parse_bitwise();
    Op op{};
    if (!compare_op(op)) return first;
    auto e = node(ExprKind::compare, at);
    e->children.push_back(std::move(first));
    do {
      e->ops.push_back(op);
      e->children.push_back(parse_bitwise());
    } while (compare_op(op));
    return finish(std::move(e));
  }

  ExprPtr parse_bitwise() {
    ExprPtr e = parse_arith();
    for (std::string_view bad : {"|", "&", "^", "<<", ">>"})
      if (at_op(bad))
        fail_here("bitwise operator '" + std::string(bad) + "' is not supported. Hint: use 'and'/'or' for logic");
    return e;
  }

  ExprPtr parse_arith() {
    const Token at = peek();
    ExprPtr left = parse_term();
    while (at_op("+") || at_op("-")) {
      const Token& t = next();
      auto e = node(ExprKind::binary, t);
      e->op = t.text == "+" ? Op::add : Op::sub;
      e->children.push_back(std::move(left));
      e->children.push_back(parse_term());
      left = finish(std::move(e));
    }
    (void)at;
    return left;
  }
  ExprPtr parse_term() {
    ExprPtr left = parse_factor();
    while (at_op("*") || at_op("/") || at_op("//") || at_op("%") || at_op("@")) {
      const Token& t = next();
      if (t.text == "@") fail_at(t.line, t.column, "the '@' operator is not supported. Hint: use np.dot(a, b)");
      auto e = node(ExprKind::binary, t);
      e->op = t.text == "*" ? Op::mul : t.text == "/" ? Op::div : t.text == "//" ? Op::floordiv : Op::mod;
      e->children.push_back(std::move(left));
      e->children.push_back(parse_factor());
      left = finish(std::move(e));
    }
    return left;
  }
  ExprPtr parse_factor() {
    if (at_op("-") || at_op("+")) {
      DepthGuard guard(*this);
      const Token& t = next();
      auto e = node(ExprKind::unary, t);
      e->op = t.text == "-" ? Op::neg : Op::pos;
      e->children.push_back(parse_factor());
      return finish(std::move(e));
    }
    if (at_op("~")) fail_here("the '~' operator is not supported");
    return parse_power();
  }
  ExprPtr parse_power() {
    ExprPtr base = parse_primary();
    if (at_op("**")) {
      DepthGuard guard(*this);
      const Token& t = next();
      auto e = node(ExprKind::binary, t);
      e->op = Op::pow;
      e->children.push_back(std::move(base));
      e->children.push_back(parse_factor());
      return finish(std::move(e));
    }
    return base;
  }

  ExprPtr parse_primary() {
    ExprPtr e = parse_atom();
    while (true) {
      if (at_op("(")) {
        const Token& t = next();
        auto call = node(ExprKind::call, t);
        call->line = e->line;
        call->column = e->column;
        call->children.push_back(std::move(e));
        parse_call_args(*call);
        e = finish(std::move(call));
      } else if (at_op("[")) {
        const Token& t = next();
        auto sub = node(ExprKind::subscript, t);
        sub->children.push_back(std::move(e));
        sub->children.push_back(parse_subscript_list());
        expect_op("]", "to close the subscript");
        e = finish(std::move(sub));
      } else if (at_op(".")) {
        ++pos_;
        const Token& name = peek();
        if (name.kind != Tok::name) fail_here("expected an attribute name after '.'");
        ++pos_;
        if (!name.text.empty() && name.text[0] == '_')
          fail_at(name.line, name.column,
                  "attribute names starting with '_' (like '" + name.text +
                      "') are not accessible in LMP programs. Hint: use only the documented attributes");
        auto attr = node(ExprKind::attribute, name);
        attr->text = name.text;
        attr->children.push_back(std::move(e));
        e = finish(std::move(attr));
      } else {
        return e;
      }
    }
  }

  void parse_call_args(Expr& call) {
    DepthGuard guard(*this);
    bool seen_keyword = false;
    while (!at_op(")")) {
      if (at_op("*") || at_op("**")) fail_here("'*args' and '**kwargs' in calls are not supported");
      if (peek().kind == Tok::name && peek(1).kind == Tok::op && peek(1).text == "=") {
        const Token& name = next();
        ++pos_;
        check_identifier(name);
        for (auto& k : call.keywords)
          if (k == name.text) fail_at(name.line, name.column, "keyword argument '" + name.text + "' repeated");
        call.keywords.push_back(name.text);
        call.children.push_back(parse_test());
        seen_keyword = true;
      } else {
        if (seen_keyword) fail_here("a positional argument cannot follow a keyword argument");
        call.children.push_back(parse_test());
        if (at_name("for"))
          fail_here("generator expressions are not supported. Hint: build a list with a for loop first");
      }
      if (!accept_op(",")) break;
    }
    expect_op(")", "to close the call");
  }

  ExprPtr parse_subscript_list() {
    const Token at = peek();
    ExprPtr first = parse_subscript_item();
    if (!at_op(",")) return first;
    auto t = node(ExprKind::tuple, at);
    t->children.push_back(std::move(first));
    while (accept_op(",")) {
      if (at_op("]")) break;
      t->children.push_back(parse_subscript_item());
    }
    return finish(std::move(t));
  }
  ExprPtr parse_subscript_item() {
    const Token at = peek();
    ExprPtr start;
    if (!at_op(":")) {
      start = parse_test();
      if (!at_op(":")) return start;
    }
    auto s = node(ExprKind::slice, at);
    auto none = [&] {
      auto c = node(ExprKind::constant, at);
      return c;
    };
    ++pos_;  // ':'
    ExprPtr stop, step;
    if (!at_op(":") && !at_op(",") && !at_op("]")) stop = parse_test();
    if (accept_op(":")) {
      if (!at_op(",") && !at_op("]")) step = parse_test();
    }
    s->children.push_back(start ? std::move(start) : none());
    s->children.push_back(stop ? std::move(stop) : none());
    s->children.push_back(step ? std::move(step) : none());
    return finish(std::move(s));
  }

  ExprPtr parse_atom() {
    DepthGuard guard(*this);
    const Token& t = peek();
    switch (t.kind) {
      case Tok::integer: {
        auto e = node(ExprKind::constant, t);
        e->constant = Value(t.int_value);
        ++pos_;
        return e;
      }
      case Tok::real: {
        auto e = node(ExprKind::constant, t);
        e->constant = Value(t.real_value);
        ++pos_;
        return e;
      }
      case Tok::string: return parse_strings();
      case Tok::name: {
        const Token name = next();
        if (name.text == "True" || name.text == "False" || name.text == "None") {
          auto e = node(ExprKind::constant, name);
          if (name.text != "None") e->constant = Value(name.text == "True");
          return e;
        }
        if (is_reserved(name.text) || name.text == "elif" || name.text == "else")
          fail_at(name.line, name.column, "unexpected keyword '" + name.text + "'");
        check_identifier(name);
        auto e = node(ExprKind::name, name);
        e->text = name.text;
        e->slot = slot_for(name.text);
        auto& use = program_.first_use[static_cast<std::size_t>(e->slot)];
        if (!program_.slot_read[static_cast<std::size_t>(e->slot)]) use = {name.line, name.column};
        program_.slot_read[static_cast<std::size_t>(e->slot)] = true;
        reads_.push_back({e->slot, name.line, name.column});
        return e;
      }
      case Tok::op: {
        if (t.text == "(") {
          const Token open = next();
          if (accept_op(")")) {
            auto e = node(ExprKind::tuple, open);
            return e;
          }
          ExprPtr inner = parse_testlist();
          if (at_name("for"))
            fail_here("generator expressions are not supported. Hint: build a list with a for loop");
          expect_op(")", "to close '('");
          return inner;
        }
        if (t.text == "[") {
          const Token open = next();
          auto e = node(ExprKind::list, open);
          while (!at_op("]")) {
            if (at_op("*")) fail_here("starred expressions ('*x') are not supported");
            e->children.push_back(parse_test());
            if (at_name("for"))
              fail_here("list comprehensions are not supported. Hint: start with an empty list and append in a for loop");
            if (!accept_op(",")) break;
          }
          expect_op("]", "to close the list");
          return finish(std::move(e));
        }
        if (t.text == "{") {
          const Token open = next();
          auto e = node(ExprKind::dict, open);
          while (!at_op("}")) {
            if (at_op("**")) fail_here("'**' in dict literals is not supported");
            e->children.push_back(parse_test());
            if (at_name("for")) fail_here("dict/set comprehensions are not supported. Hint: use a for loop");
            if (!at_op(":")) fail_here("set literals are not supported. Hint: use a list");
            ++pos_;
            e->children.push_back(parse_test());
            if (!accept_op(",")) break;
          }
          expect_op("}", "to close the dict");
          return finish(std::move(e));
        }
        if (t.text == "...") fail_here("'...' is not supported");
        fail_here("unexpected '" + t.text + "'");
      }
      default: fail_here("unexpected " + describe(t));
    }
  }

  // Adjacent string literals concatenate; any f-string among them makes the
  // whole an f-string.
  ExprPtr parse_strings() {
    const Token first = peek();
    auto e = node(ExprKind::fstring, first);
    bool any_f = false;
    std::size_t total = 0;
    while (peek().kind == Tok::string) {
      const Token t = next();
      total += t.text.size();
      if (t.is_fstring) {
        any_f = true;
        parse_fstring_body(t, e->parts);
      } else {
        if (!e->parts.empty() && !e->parts.back().expr) e->parts.back().literal += t.text;
        else e->parts.push_back(FStringPart{t.text, nullptr, 0, {}});
      }
    }
    (void)total;
    if (!any_f) {
      auto c = node(ExprKind::constant, first);
      c->constant = Value(e->parts.empty() ? std::string() : std::move(e->parts.front().literal));
      return c;
    }
    return finish(std::move(e));
  }

  void parse_fstring_body(const Token& t, std::vector<FStringPart>& parts) {
    const std::string& raw = t.text;
    const bool is_raw = t.int_value == 1;
    std::string literal;
    auto flush = [&] {
      if (literal.empty()) return;
      std::string decoded = is_raw ? literal : Lexer::decode_escapes(literal, t.line, t.column);
      if (!parts.empty() && !parts.back().expr) parts.back().literal += decoded;
      else parts.push_back(FStringPart{std::move(decoded), nullptr, 0, {}});
      literal.clear();
    };
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const char c = raw[i];
      if (c == '{' && i + 1 < raw.size() && raw[i + 1] == '{') {
        literal.push_back('{');
        ++i;
        continue;
      }
      if (c == '}' && i + 1 < raw.size() && raw[i + 1] == '}') {
        literal.push_back('}');
        ++i;
        continue;
      }
      if (c == '}') fail_at(t.line, t.column, "single '}' is not allowed in an f-string. Hint: write '}}'");
      if (c != '{') {
        literal.push_back(c);
        continue;
      }
      flush();
      // Find the end of the expression: a top-level '!', ':' or '}'.
      std::size_t j = i + 1;
      int nest = 0;
      char quote = 0;
      std::size_t expr_end = std::string::npos, conv_pos = std::string::npos, spec_pos = std::string::npos;
      for (; j < raw.size(); ++j) {
        const char d = raw[j];
        if (quote) {
          if (d == quote) quote = 0;
          continue;
        }
        if (d == '\'' || d == '"') {
          quote = d;
          continue;
        }
        if (d == '\\') fail_at(t.line, t.column, "backslashes are not allowed inside f-string expressions");
        if (d == '(' || d == '[' || d == '{') ++nest;
        else if ((d == ')' || d == ']' || d == '}') && nest > 0) --nest;
        else if (nest == 0 && d == '}') {
          if (expr_end == std::string::npos) expr_end = j;
          break;
        } else if (nest == 0 && d == '!' && j + 1 < raw.size() && raw[j + 1] != '=' && expr_end == std::string::npos) {
          expr_end = j;
          conv_pos = j + 1;
        } else if (nest == 0 && d == ':' && spec_pos == std::string::npos) {
          if (expr_end == std::string::npos) expr_end = j;
          spec_pos = j + 1;
        }
      }
      if (j >= raw.size()) fail_at(t.line, t.column, "f-string: expecting '}'");
      FStringPart part;
      std::string_view expr_text(raw.data() + i + 1, expr_end - (i + 1));
      if (expr_text.find_first_not_of(" \t\n") == std::string_view::npos)
        fail_at(t.line, t.column, "f-string: empty expression not allowed");
      if (conv_pos != std::string::npos) {
        const std::size_t conv_end = spec_pos != std::string::npos ? spec_pos - 1 : j;
        std::string_view conv(raw.data() + conv_pos, conv_end - conv_pos);
        if (conv != "r" && conv != "s")
          fail_at(t.line, t.column, "f-string: only the !r and !s conversions are supported");
        part.conversion = conv[0];
      }
      if (spec_pos != std::string::npos) {
        part.spec.assign(raw, spec_pos, j - spec_pos);
        if (part.spec.find_first_of("{}") != std::string::npos)
          fail_at(t.line, t.column, "f-string: nested '{}' in a format spec is not supported");
      }
      // Parse the expression with its own lexer; positions stay in the f-string's line.
      const int col_offset = t.body_column + static_cast<int>(i);
      Lexer lex(expr_text, t.line - 1, col_offset, /*expression_mode=*/true);
      Parser sub(lex.run(), program_, budgets_, depth_ + 1);
      part.expr = sub.parse_fstring_expression();
      for (auto& r : sub.reads_) reads_.push_back(r);
      parts.push_back(std::move(part));
      i = j;
    }
    flush();
  }

 public:
  struct Read {
    int slot, line, column;
  };
  std::vector<Read> reads_;
};

void compute_first_reads(Program& program, const std::vector<Parser::Read>& reads, const std::vector<int>& unread) {
  // A name that appears only as a store target is not a read. Count reads per
  // slot, subtract pure stores, and keep the first remaining read's location.
  std::vector<int> count(program.slot_names.size(), 0);
  for (auto& r : reads) ++count[static_cast<std::size_t>(r.slot)];
  for (int s : unread) --count[static_cast<std::size_t>(s)];
  for (std::size_t i = 0; i < count.size(); ++i) program.slot_read[i] = count[i] > 0;
  // first_use: the first read that is not a store. Stores and reads interleave
  // in source order; we approximate by the first occurrence overall, which is
  // the right position whenever the name is never assigned (the error case).
  std::vector<bool> seen(program.slot_names.size(), false);
  for (auto& r : reads) {
    auto s = static_cast<std::size_t>(r.slot);
    if (!seen[s]) {
      program.first_use[s] = {r.line, r.column};
      seen[s] = true;
    }
  }
}

}  // namespace

[[noreturn]] void fail_at(int line, int column, std::string message) {
  throw Failure{Error{ErrorCode::code_error, std::move(message)}, line, column};
}
[[noreturn]] void fail(std::string message) { fail_at(0, 0, std::move(message)); }

std::string_view Program::source_line(int line) const {
  if (line <= 0) return {};
  std::size_t begin = 0;
  for (int l = 1; l < line; ++l) {
    begin = source.find('\n', begin);
    if (begin == std::string::npos) return {};
    ++begin;
  }
  std::size_t end = source.find('\n', begin);
  if (end == std::string::npos) end = source.size();
  std::string_view s(source.data() + begin, end - begin);
  if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
  return s;
}

std::string located_message(const Program* program, int line, int column, std::string_view message) {
  std::string out;
  if (line > 0) out = "line " + std::to_string(line) + ", column " + std::to_string(column) + ": ";
  out += message;
  if (program && line > 0) {
    std::string_view src = program->source_line(line);
    if (!src.empty()) {
      constexpr std::size_t kMaxShown = 160;  // a repair prompt does not need a 10 kB line
      std::size_t first = 0;
      if (static_cast<std::size_t>(column) > kMaxShown) first = static_cast<std::size_t>(column) - kMaxShown / 2;
      std::string_view shown = src.substr(std::min(first, src.size()), kMaxShown);
      out += "\n    ";
      out += shown;
      if (column > 0) {
        out += "\n    ";
        const std::size_t caret = static_cast<std::size_t>(column - 1) - std::min(first, static_cast<std::size_t>(column - 1));
        for (std::size_t i = 0; i < caret && i < shown.size(); ++i) out.push_back(shown[i] == '\t' ? '\t' : ' ');
        out += "^";
      }
    }
  }
  return out;
}

std::shared_ptr<Program> parse_program(std::string_view source, const Budgets& budgets) {
  static std::atomic<std::uint64_t> next_id{0};
  auto program = std::make_shared<Program>();
  program->id = ++next_id;
  if (source.size() > budgets.max_source_bytes)
    fail_at(1, 1, "program is too long (" + std::to_string(source.size()) + " bytes, the limit is " +
                      std::to_string(budgets.max_source_bytes) + "). Hint: write a shorter program");
  if (source.find('\0') != std::string_view::npos) fail_at(1, 1, "program contains a NUL byte");
  program->source.assign(source);
  Lexer lexer(program->source);
  Parser parser(lexer.run(), *program, budgets);
  program->body = parser.parse_file();
  compute_first_reads(*program, parser.reads_, parser.unread_);
  return program;
}

}  // namespace vireskill::lmp
