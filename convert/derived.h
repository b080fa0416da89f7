// Derived variables (amrcast-convert --derive 'NAME=EXPRESSION'): a new cell variable computed
// from the file's cell variables before the vertex pass, by muparser (Debian's libmuparser).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/large_buffer.h"

namespace amrcast::convert {

struct DerivedVariable {
  std::string name, expression;
  std::vector<std::string> operands;  // the file's variables it reads, in first-use order
};

// Parses "NAME=EXPRESSION", checks the name (a new identifier, not among `fileVariables`) and
// the expression (muparser syntax over `fileVariables`: + - * / ^, sqrt, abs, log, log10,
// exp, sin ..., min, max). Throws UsageError naming --derive and what is wrong.
DerivedVariable parseDerived(const std::string& spec,
                             const std::vector<std::string>& fileVariables);

// Evaluates the expression cell by cell; `read` returns an operand's cells (all blocks).
FloatBuffer evaluateDerived(const DerivedVariable& d,
                            const std::function<FloatBuffer(const std::string&)>& read);

}  // namespace amrcast::convert
