// Checked field access for the JSON files amrcast reads (manifest.json, timings.json, machine
// files): every value is checked before it is trusted, and a failure names the file, the field's
// path and what is wrong — "t.json: views[1].ranks[0].render_s: not a number".
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/geometry.h"

namespace amrcast {

class JsonFields {
 public:
  using json = nlohmann::json;
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  explicit JsonFields(std::string where) : where_(std::move(where)) {}
  const std::string& where() const { return where_; }

  // Parses text as a JSON object.
  json parseObject(const std::string& text) const;

  FormatError bad(const std::string& path, const std::string& what) const;
  bool has(const json& j, const std::string& key) const { return j.is_object() && j.contains(key); }
  // The field `key` of the object j found at `path` ("" for the top level).
  const json& at(const json& j, const std::string& key, const std::string& path) const;
  const json& object(const json& j, const std::string& key, const std::string& path) const;
  const json& array(const json& j, const std::string& key, const std::string& path) const;
  double number(const json& j, const std::string& key, const std::string& path, double lo = -kInf,
                double hi = kInf) const;
  std::int64_t integer(const json& j, const std::string& key, const std::string& path,
                       std::int64_t lo, std::int64_t hi) const;
  std::uint64_t count(const json& j, const std::string& key, const std::string& path) const {
    return static_cast<std::uint64_t>(integer(j, key, path, 0, std::int64_t(1) << 62));
  }
  bool boolean(const json& j, const std::string& key, const std::string& path) const;
  std::string text(const json& j, const std::string& key, const std::string& path) const;
  std::vector<std::string> texts(const json& j, const std::string& key,
                                 const std::string& path) const;
  // Exactly n finite numbers.
  std::vector<double> numbers(const json& j, const std::string& key, const std::string& path,
                              std::size_t n) const;
  Vec3 vec3(const json& j, const std::string& key, const std::string& path) const;
  Index3 index3(const json& j, const std::string& key, const std::string& path, std::int64_t lo,
                std::int64_t hi) const;

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string item(const std::string& path, std::size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

 private:
  std::string where_;
};

// The whole of a (small) text file; throws FormatError "path: <what>" when it cannot be read.
std::string readTextFile(const std::string& path, const std::string& what);

}  // namespace amrcast
