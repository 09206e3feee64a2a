// Exporters of a compiled expression: standalone C source (value and gradient) for embedding in a
// PLC or an embedded controller, a sympy-parsable string, and the existing infix and LaTeX forms.
#pragma once

#include <string>
#include <vector>

#include "srmpc/sr_engine/expression.h"

namespace srmpc::sr {

// Standalone C99 source that needs only <math.h> (link with -lm) and defines
//   double NAME(const double* x);                // the value
//   double NAME_grad(const double* x, double* g);  // the value; g[f] = d value / d x[f]
// where x[f] is variable f (`names[f]`, listed in the header comment) and g has names.size()
// entries. The code is straight-line, generated from the postfix array with the interpreter's
// stack discipline, and reproduces the engine's semantics operation by operation:
//  - NAME matches EvaluateRow (double): no protected operators, NaN/Inf propagate, sign(0) = 0,
//    sign(NaN) = NaN, inv(a) = 1.0 / a, cube = (a*a)*a, quart = (a*a)*(a*a), pow = C pow.
//  - NAME_grad matches ValueAndGradient (forward mode with ceres::Jet): the same formulas as
//    ceres' Jet operators, including a / b computed as a * (1 / b), |a|' = copysign(1, a),
//    sign' = 0, and ceres' special cases of pow (0^g with g >= 1; a negative base with an
//    integer exponent: a NaN derivative wherever the exponent depends on x).
// So the value of NAME_grad can differ from NAME in the last bit (the Jet divides as
// a * (1 / b)), exactly as ValueAndGradient differs from EvaluateRow.
// Throws srmpc::Error when `function_name` is not a valid name (IsValidCFunctionName) or when
// the expression uses a feature index >= names.size().
// True when `name` can name the generated function: a C identifier of at most 200 characters
// that is not reserved to the C implementation (__x, _X), not a C or C++ keyword, not a name of
// <math.h> (sin, sinf, sinl, NAN, isnan, ...), not `main`, and not one of the identifiers the
// generated code uses (x, g, j, t, q, p, u, s0, d0, ...). Otherwise *why (when not null) says
// which rule the name breaks.
bool IsValidCFunctionName(const std::string& name, std::string* why = nullptr);
std::string ToCFunction(const Expression& e, const std::vector<std::string>& names,
                        const std::string& function_name);

// A string that sympy.sympify / parse_expr reads back: + - * / **, sin cos tan sinh cosh tanh
// exp log sqrt Abs sign; neg(a) -> -(a), inv(a) -> 1/(a), square/cube/quart -> (a)**2/3/4;
// every binary sub-expression is parenthesized; inf -> oo, nan -> nan. Names are written as they
// are; a name that is not a Python identifier has every other character replaced by '_'
// (x[0] -> x_0_). Semantics differ only where the engine gives NaN: sympy goes complex (log of a
// negative number, a negative base to a fractional power). Names such as E, I, N, S, O, Q or
// beta clash with sympy's own: read the string with parse_expr(s, local_dict={...}).
std::string ToSympy(const Expression& e, const std::vector<std::string>& names);

// The formats of `srmpc front export`.
enum class ExportFormat { kC, kLatex, kSympy, kInfix };
// "c", "latex", "sympy", "infix"; throws srmpc::Error naming the accepted values otherwise.
ExportFormat ParseExportFormat(const std::string& name);
// Dispatches to ToCFunction / ToLatex / ToSympy / ToInfix; `function_name` is used by kC only.
// The text ends with a newline.
std::string ExportExpression(const Expression& e, const std::vector<std::string>& names,
                             ExportFormat format, const std::string& function_name = "srmpc_model");

}  // namespace srmpc::sr
