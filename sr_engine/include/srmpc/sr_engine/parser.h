// Infix parser: turns a hand-typed equation into the engine's compiled expression form.
//
// Grammar (lowest to highest precedence):
//   expr    := term (('+' | '-') term)*                      left-associative
//   term    := unary (('*' | '/') unary)*                     left-associative
//   unary   := ('-' | '+') unary | power                      so -x^2 = -(x^2), -x*y = (-x)*y
//   power   := primary (('^' | '**') unary)?                  right-associative: a^b^c = a^(b^c)
//   primary := number | variable | function '(' expr (',' expr)* ')' | '(' expr ')' | '|' expr '|'
// Numbers: 2, 2.5, .5, 1e-3, 2.5E+4 (read with std::from_chars, so the shortest round-trip form
// that ToInfix prints parses back to the identical double); `inf` and `nan` when they are not
// variable names. Variables: exactly the given names; identifiers are [A-Za-z_][A-Za-z0-9_]*,
// and `name[digits]` (e.g. x[0]) is one variable token when it is one of the names. Functions:
// every operator name and alias sr::ParseOperator knows (sin, cos, ..., square, cube, quart,
// sign, neg, inv, p1/p2/p3, and pow(a, b), add(a, b), ...), plus `ln` for log. `|x|` is abs.
//
// The parse is faithful: a^2 stays pow(a, 2) (only square() gives a square node), a - b - c is
// (a - b) - c, and so on, so ParseInfix(ToInfix(e)) has e's structure. The one folding is that a
// unary minus directly in front of a number literal gives a negative constant (`-2.5 * x` is
// mul(-2.5, x), as ToInfix prints negative constants), except in front of a power (`-2^x` is
// -(2^x)). Constants go into Expression::constants in leaf order.
#pragma once

#include <string>
#include <vector>

#include "srmpc/sr_engine/expression.h"

namespace srmpc::sr {

// Parses `text` over the variables `variable_names` (variable i is feature i). Throws
// srmpc::Error for any malformed input; the message names the problem and the 1-based column,
// and repeats the text with a caret under the offending character, e.g.
//   unknown identifier 'Hq_t1' at column 1 (variables: H_t1, f_t0)
//     Hq_t1 + f_t0
//     ^
// Error kinds: unexpected or invalid character, malformed number, unknown identifier, unknown
// function, wrong argument count, missing operand, unbalanced parenthesis or '|', missing
// operator between two operands, nesting deeper than 500 levels, more than 65535 nodes.
Expression ParseInfix(const std::string& text, const std::vector<std::string>& variable_names);

}  // namespace srmpc::sr
