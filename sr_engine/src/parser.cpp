#include "srmpc/sr_engine/parser.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "srmpc/common/error.h"

namespace srmpc::sr {

namespace {

enum class Tok {
  kNumber,
  kIdent,
  kPlus,
  kMinus,
  kStar,
  kSlash,
  kCaret,
  kLParen,
  kRParen,
  kComma,
  kBar,
  kEnd
};

struct Token {
  Tok kind = Tok::kEnd;
  std::size_t pos = 0;  // byte offset of the first character
  std::string text;     // identifier text (kIdent) or the characters of a number
  double value = 0.0;   // kNumber
};

// The error message: what went wrong, the 1-based column, and the text with a caret under it.
[[noreturn]] void Fail(const std::string& text, std::size_t pos, const std::string& what,
                       const std::string& hint = "") {
  std::string line = text, caret;
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  // Keep tabs in the caret line so that the caret stays under the character on a terminal.
  for (std::size_t k = 0; k < pos && k < line.size(); ++k) caret += line[k] == '\t' ? '\t' : ' ';
  throw Error("equation: " + what + " at column " + std::to_string(pos + 1) +
              (hint.empty() ? "" : " (" + hint + ")") + "\n  " + line + "\n  " + caret + "^");
}

bool IdentStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool IdentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool Digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

// A number at s[i] (digits, optional fraction and exponent) into *t; returns the end offset.
std::size_t ScanNumber(const std::string& s, std::size_t i, Token* t) {
  const std::size_t n = s.size();
  std::size_t j = i;
  while (j < n && Digit(s[j])) ++j;
  if (j < n && s[j] == '.') {
    ++j;
    while (j < n && Digit(s[j])) ++j;
  }
  if (j < n && (s[j] == 'e' || s[j] == 'E')) {
    std::size_t k = j + 1;
    if (k < n && (s[k] == '+' || s[k] == '-')) ++k;
    if (k >= n || !Digit(s[k]))
      Fail(s, i, "malformed number '" + s.substr(i, k - i) + "' (exponent without digits)");
    while (k < n && Digit(s[k])) ++k;
    j = k;
  }
  t->kind = Tok::kNumber;
  t->text = s.substr(i, j - i);
  const auto res = std::from_chars(t->text.data(), t->text.data() + t->text.size(), t->value);
  if (res.ec == std::errc::result_out_of_range) {
    Fail(s, i, "number '" + t->text + "' is out of the range of a double");
  }
  if (res.ec != std::errc() || res.ptr != t->text.data() + t->text.size()) {
    Fail(s, i, "malformed number '" + t->text + "'");
  }
  return j;
}

// An identifier at s[i] into *t; name[digits] is one token (x[0]): whether it is a known
// variable is decided later. Returns the end offset.
std::size_t ScanIdent(const std::string& s, std::size_t i, Token* t) {
  const std::size_t n = s.size();
  std::size_t j = i + 1;
  while (j < n && IdentChar(s[j])) ++j;
  if (j < n && s[j] == '[') {
    std::size_t k = j + 1;
    while (k < n && Digit(s[k])) ++k;
    if (k > j + 1 && k < n && s[k] == ']') j = k + 1;
  }
  t->kind = Tok::kIdent;
  t->text = s.substr(i, j - i);
  return j;
}

// An operator or punctuation at s[i] into *t ("**" is the power, like '^'); returns the end
// offset.
std::size_t ScanSymbol(const std::string& s, std::size_t i, Token* t) {
  const std::size_t n = s.size();
  const char c = s[i];
  switch (c) {
    case '+':
      t->kind = Tok::kPlus;
      break;
    case '-':
      t->kind = Tok::kMinus;
      break;
    case '*':
      if (i + 1 < n && s[i + 1] == '*') {
        t->kind = Tok::kCaret;
        ++i;
      } else {
        t->kind = Tok::kStar;
      }
      break;
    case '/':
      t->kind = Tok::kSlash;
      break;
    case '^':
      t->kind = Tok::kCaret;
      break;
    case '(':
      t->kind = Tok::kLParen;
      break;
    case ')':
      t->kind = Tok::kRParen;
      break;
    case ',':
      t->kind = Tok::kComma;
      break;
    case '|':
      t->kind = Tok::kBar;
      break;
    default: {
      const unsigned char u = static_cast<unsigned char>(c);
      std::string shown =
          (u >= 0x20 && u < 0x7f) ? std::string("'") + c + "'" : "byte " + std::to_string(u);
      Fail(s, i, "unexpected character " + shown);
    }
  }
  return i + 1;
}

std::vector<Token> Tokenize(const std::string& s) {
  std::vector<Token> out;
  std::size_t i = 0;
  const std::size_t n = s.size();
  while (i < n) {
    const char c = s[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    Token t;
    t.pos = i;
    if (Digit(c) || (c == '.' && i + 1 < n && Digit(s[i + 1]))) {
      i = ScanNumber(s, i, &t);
    } else if (IdentStart(c)) {
      i = ScanIdent(s, i, &t);
    } else {
      i = ScanSymbol(s, i, &t);
    }
    out.push_back(std::move(t));
  }
  Token end;
  end.kind = Tok::kEnd;
  end.pos = n;
  out.push_back(end);
  return out;
}

std::string Describe(const Token& t) {
  switch (t.kind) {
    case Tok::kNumber:
      return "number '" + t.text + "'";
    case Tok::kIdent:
      return "'" + t.text + "'";
    case Tok::kPlus:
      return "'+'";
    case Tok::kMinus:
      return "'-'";
    case Tok::kStar:
      return "'*'";
    case Tok::kSlash:
      return "'/'";
    case Tok::kCaret:
      return "'^'";
    case Tok::kLParen:
      return "'('";
    case Tok::kRParen:
      return "')'";
    case Tok::kComma:
      return "','";
    case Tok::kBar:
      return "'|'";
    case Tok::kEnd:
      return "the end of the text";
  }
  return "?";
}

bool StartsOperand(Tok k) { return k == Tok::kNumber || k == Tok::kIdent || k == Tok::kLParen; }

constexpr int kMaxDepth = 500;

class Parser {
 public:
  Parser(const std::string& text, const std::vector<std::string>& names)
      : text_(text), names_(names), toks_(Tokenize(text)) {}

  Expression Run() {
    Expr();
    const Token& t = Peek();
    if (t.kind != Tok::kEnd) {
      if (t.kind == Tok::kRParen)
        Fail(text_, t.pos, "unbalanced parenthesis: ')' without a matching '('");
      if (t.kind == Tok::kBar) Fail(text_, t.pos, "unbalanced '|': no absolute value is open");
      Unexpected(t);
    }
    if (b_.pending() != 1) Fail(text_, 0, "internal parser error (not a single tree)");
    Expression e = b_.Build();
    if (e.size() > 65535)
      Fail(text_, 0, "expression too long (" + std::to_string(e.size()) + " nodes, at most 65535)");
    return e;
  }

 private:
  struct DepthGuard {
    Parser* p;
    explicit DepthGuard(Parser* parser) : p(parser) {
      if (++p->depth_ > kMaxDepth)
        Fail(p->text_, p->Peek().pos,
             "expression nested deeper than " + std::to_string(kMaxDepth) + " levels");
    }
    ~DepthGuard() { --p->depth_; }
  };

  const Token& Peek(int ahead = 0) const {
    const std::size_t k = std::min(i_ + static_cast<std::size_t>(ahead), toks_.size() - 1);
    return toks_[k];
  }
  const Token& Next() {
    const Token& t = toks_[i_];
    if (i_ + 1 < toks_.size()) ++i_;
    return t;
  }

  // After a complete operand: something that is neither an operator nor a closing token.
  [[noreturn]] void Unexpected(const Token& t) const {
    if (StartsOperand(t.kind)) Fail(text_, t.pos, "missing operator before " + Describe(t));
    Fail(text_, t.pos, "unexpected " + Describe(t));
  }

  void Expr() {
    DepthGuard g(this);
    Term();
    while (Peek().kind == Tok::kPlus || Peek().kind == Tok::kMinus) {
      const Op op = Next().kind == Tok::kPlus ? Op::kAdd : Op::kSub;
      Term();
      b_.Operator(op);
    }
  }

  void Term() {
    Unary();
    while (Peek().kind == Tok::kStar || Peek().kind == Tok::kSlash) {
      const Op op = Next().kind == Tok::kStar ? Op::kMul : Op::kDiv;
      Unary();
      b_.Operator(op);
    }
  }

  void Unary() {
    DepthGuard g(this);
    const Tok k = Peek().kind;
    if (k == Tok::kMinus) {
      // -<number> is a negative constant (the form ToInfix prints), unless a power follows.
      if (Peek(1).kind == Tok::kNumber && Peek(2).kind != Tok::kCaret) {
        Next();
        b_.Constant(-Next().value);
        return;
      }
      Next();
      Unary();
      b_.Operator(Op::kNeg);
      return;
    }
    if (k == Tok::kPlus) {
      Next();
      Unary();
      return;
    }
    Power();
  }

  void Power() {
    Primary();
    if (Peek().kind == Tok::kCaret) {
      Next();
      Unary();  // right-associative, and the exponent may carry a sign: 2^-x
      b_.Operator(Op::kPow);
    }
  }

  std::optional<int> VariableIndex(const std::string& name) const {
    for (std::size_t v = 0; v < names_.size(); ++v) {
      if (names_[v] == name) return static_cast<int>(v);
    }
    return std::nullopt;
  }

  static std::optional<Op> FunctionOp(const std::string& name) {
    if (name == "ln") return Op::kLog;
    return ParseOperator(name);
  }

  std::string VariableList() const {
    std::string s;
    for (std::size_t v = 0; v < names_.size() && v < 12; ++v) s += (v ? ", " : "") + names_[v];
    if (names_.size() > 12) s += ", ...";
    return names_.empty() ? "no variables are defined" : "variables: " + s;
  }

  void Primary() {
    const Token& t = Peek();
    switch (t.kind) {
      case Tok::kNumber:
        Next();
        b_.Constant(t.value);
        return;
      case Tok::kIdent: {
        const Token id = Next();
        if (Peek().kind == Tok::kLParen) {
          Call(id);
          return;
        }
        if (auto v = VariableIndex(id.text)) {
          b_.Variable(*v);
          return;
        }
        if (id.text == "inf") {
          b_.Constant(std::numeric_limits<double>::infinity());
          return;
        }
        if (id.text == "nan") {
          b_.Constant(std::numeric_limits<double>::quiet_NaN());
          return;
        }
        if (FunctionOp(id.text))
          Fail(text_, id.pos, "function '" + id.text + "' needs its arguments in parentheses");
        Fail(text_, id.pos, "unknown identifier '" + id.text + "'", VariableList());
      }
      case Tok::kLParen: {
        const Token open = Next();
        Expr();
        Close(Tok::kRParen, open, "unbalanced parenthesis: '(' is not closed");
        return;
      }
      case Tok::kBar: {
        const Token open = Next();
        Expr();
        Close(Tok::kBar, open, "unbalanced '|': the absolute value is not closed");
        b_.Operator(Op::kAbs);
        return;
      }
      case Tok::kEnd:
        Fail(text_, t.pos, "missing operand at the end of the text");
      default:
        Fail(text_, t.pos, "missing operand before " + Describe(t));
    }
  }

  // Expects the closing token of a group opened by `open`.
  void Close(Tok closing, const Token& open, const std::string& unclosed) {
    const Token& t = Peek();
    if (t.kind == closing) {
      Next();
      return;
    }
    if (t.kind == Tok::kEnd) Fail(text_, open.pos, unclosed);
    if (t.kind == Tok::kRParen)
      Fail(text_, t.pos,
           "unbalanced parenthesis: ')' closes nothing inside the '|' at column " +
               std::to_string(open.pos + 1));
    Unexpected(t);
  }

  void Call(const Token& id) {
    const std::optional<Op> op = FunctionOp(id.text);
    if (!op || Arity(*op) == 0) {
      if (VariableIndex(id.text))
        Fail(text_, id.pos, "'" + id.text + "' is a variable, not a function");
      Fail(text_, id.pos, "unknown function '" + id.text + "'");
    }
    const Token open = Next();  // '('
    int args = 0;
    if (Peek().kind != Tok::kRParen) {
      Expr();
      ++args;
      while (Peek().kind == Tok::kComma) {
        Next();
        Expr();
        ++args;
      }
    }
    Close(Tok::kRParen, open, "unbalanced parenthesis: '(' is not closed");
    const int want = Arity(*op);
    if (args != want) {
      Fail(text_, id.pos,
           "wrong argument count: '" + id.text + "' takes " + std::to_string(want) +
               (want == 1 ? " argument, got " : " arguments, got ") + std::to_string(args));
    }
    b_.Operator(*op);
  }

  const std::string& text_;
  const std::vector<std::string>& names_;
  std::vector<Token> toks_;
  std::size_t i_ = 0;
  int depth_ = 0;
  ExpressionBuilder b_;
};

}  // namespace

Expression ParseInfix(const std::string& text, const std::vector<std::string>& variable_names) {
  Parser p(text, variable_names);
  return p.Run();
}

}  // namespace srmpc::sr
