// Derived variables; see derived.h.
#include "convert/derived.h"

#include <muParser.h>

#include <algorithm>
#include <cctype>

#include "common/error.h"

namespace amrcast::convert {
namespace {

bool identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(),
                     [](unsigned char c) { return std::isalnum(c) || c == '_'; });
}

std::string trimmed(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

}  // namespace

DerivedVariable parseDerived(const std::string& spec,
                             const std::vector<std::string>& fileVariables) {
  const std::size_t eq = spec.find('=');
  if (eq == std::string::npos) throw UsageError("--derive: '" + spec + "' is not NAME=EXPRESSION");
  DerivedVariable d;
  d.name = trimmed(spec.substr(0, eq));
  d.expression = trimmed(spec.substr(eq + 1));
  if (!identifier(d.name) || d.name.size() > 64)
    throw UsageError("--derive: '" + d.name + "' is not a variable name (letters, digits, _)");
  if (std::find(fileVariables.begin(), fileVariables.end(), d.name) != fileVariables.end())
    throw UsageError("--derive: '" + d.name + "' is already a variable of the file");
  if (d.expression.empty()) throw UsageError("--derive: " + d.name + " has no expression");
  try {
    mu::Parser p;
    p.SetExpr(d.expression);
    // Every name the expression uses must be a file variable; muparser lists them.
    double dummy = 0;
    p.SetVarFactory(
        [](const mu::char_type*, void* data) -> double* { return static_cast<double*>(data); },
        &dummy);
    for (const auto& [name, ptr] : p.GetUsedVar()) {
      (void)ptr;
      if (std::find(fileVariables.begin(), fileVariables.end(), name) == fileVariables.end()) {
        std::string known;
        for (const std::string& k : fileVariables) known += (known.empty() ? "" : ", ") + k;
        throw UsageError("--derive: " + d.name + " uses '" + name +
                         "', which is not a cell variable of the file (it has: " + known + ")");
      }
      d.operands.push_back(name);
    }
  } catch (const mu::Parser::exception_type& e) {
    throw UsageError("--derive: " + d.name + " = " + d.expression + ": " + e.GetMsg());
  }
  if (d.operands.empty())
    throw UsageError("--derive: " + d.name + " = " + d.expression + " uses no variable");
  return d;
}

FloatBuffer evaluateDerived(const DerivedVariable& d,
                            const std::function<FloatBuffer(const std::string&)>& read) {
  std::vector<FloatBuffer> cells;
  for (const std::string& v : d.operands) cells.push_back(read(v));
  const std::size_t n = cells.front().size();
  std::vector<double> values(d.operands.size());
  mu::Parser p;
  try {
    for (std::size_t i = 0; i < d.operands.size(); ++i) p.DefineVar(d.operands[i], &values[i]);
    p.SetExpr(d.expression);
    FloatBuffer out(n);
    for (std::size_t c = 0; c < n; ++c) {
      for (std::size_t i = 0; i < values.size(); ++i) values[i] = cells[i][c];
      out[c] = static_cast<float>(p.Eval());
    }
    return out;
  } catch (const mu::Parser::exception_type& e) {
    throw UsageError("--derive: " + d.name + " = " + d.expression + ": " + e.GetMsg());
  }
}

}  // namespace amrcast::convert
