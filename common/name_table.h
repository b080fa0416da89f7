// The names of an enum's values, in one table per enum: parsed at the command-line edge (with
// the option named in the error) and printed back into settings, headers and timings.json.
#pragma once

#include <cstddef>
#include <string>
#include <utility>

#include "common/error.h"

namespace amrcast {

template <typename E, std::size_t N>
struct NameTable {
  const char* option;  // "--compositor", for errors
  std::pair<E, const char*> entries[N];

  // Throws UsageError "--compositor: 'x' is not binary-swap, radix-k or direct-send".
  E parse(const std::string& name) const {
    for (const auto& [e, n] : entries) {
      if (name == n) return e;
    }
    std::string list;
    for (std::size_t i = 0; i < N; ++i)
      list += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + entries[i].second;
    throw UsageError(std::string(option) + ": '" + name + "' is not " + list);
  }
  const char* name(E e) const {
    for (const auto& [k, n] : entries) {
      if (k == e) return n;
    }
    return "?";
  }
};

}  // namespace amrcast
