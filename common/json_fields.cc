// Checked JSON field access; see json_fields.h.
#include "common/json_fields.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace amrcast {

using json = nlohmann::json;

json JsonFields::parseObject(const std::string& text) const {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw FormatError(where_ + ": not JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) throw FormatError(where_ + ": not a JSON object");
  return j;
}

FormatError JsonFields::bad(const std::string& path, const std::string& what) const {
  return FormatError(where_ + ": " + path + ": " + what);
}

const json& JsonFields::at(const json& j, const std::string& key, const std::string& path) const {
  if (!j.is_object()) {
    if (path.empty()) throw FormatError(where_ + ": not a JSON object");
    throw bad(path, "not an object");
  }
  auto it = j.find(key);
  if (it == j.end()) throw bad(join(path, key), "missing");
  return *it;
}

const json& JsonFields::object(const json& j, const std::string& key,
                               const std::string& path) const {
  const json& v = at(j, key, path);
  if (!v.is_object()) throw bad(join(path, key), "not an object");
  return v;
}

const json& JsonFields::array(const json& j, const std::string& key,
                              const std::string& path) const {
  const json& v = at(j, key, path);
  if (!v.is_array()) throw bad(join(path, key), "not an array");
  return v;
}

double JsonFields::number(const json& j, const std::string& key, const std::string& path, double lo,
                          double hi) const {
  const json& v = at(j, key, path);
  if (!v.is_number()) throw bad(join(path, key), "not a number");
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < lo || d > hi) throw bad(join(path, key), "out of range");
  return d;
}

std::int64_t JsonFields::integer(const json& j, const std::string& key, const std::string& path,
                                 std::int64_t lo, std::int64_t hi) const {
  const json& v = at(j, key, path);
  if (!v.is_number_integer()) throw bad(join(path, key), "not an integer");
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    throw bad(join(path, key), "out of range");
  const std::int64_t x = v.get<std::int64_t>();
  if (x < lo || x > hi) throw bad(join(path, key), "out of range");
  return x;
}

bool JsonFields::boolean(const json& j, const std::string& key, const std::string& path) const {
  const json& v = at(j, key, path);
  if (!v.is_boolean()) throw bad(join(path, key), "not true or false");
  return v.get<bool>();
}

std::string JsonFields::text(const json& j, const std::string& key, const std::string& path) const {
  const json& v = at(j, key, path);
  if (!v.is_string()) throw bad(join(path, key), "not a string");
  return v.get<std::string>();
}

std::vector<std::string> JsonFields::texts(const json& j, const std::string& key,
                                           const std::string& path) const {
  std::vector<std::string> out;
  for (const json& v : array(j, key, path)) {
    if (!v.is_string()) throw bad(join(path, key), "not a list of strings");
    out.push_back(v.get<std::string>());
  }
  return out;
}

std::vector<double> JsonFields::numbers(const json& j, const std::string& key,
                                        const std::string& path, std::size_t n) const {
  const json& a = array(j, key, path);
  if (a.size() != n) throw bad(join(path, key), "needs " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (const json& v : a) {
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw bad(join(path, key), "not a number");
    out.push_back(v.get<double>());
  }
  return out;
}

Vec3 JsonFields::vec3(const json& j, const std::string& key, const std::string& path) const {
  const std::vector<double> v = numbers(j, key, path, 3);
  return {v[0], v[1], v[2]};
}

Index3 JsonFields::index3(const json& j, const std::string& key, const std::string& path,
                          std::int64_t lo, std::int64_t hi) const {
  const json& a = array(j, key, path);
  if (a.size() != 3) throw bad(join(path, key), "needs 3 integers");
  Index3 out;
  for (int i = 0; i < 3; ++i) {
    if (!a[i].is_number_integer()) throw bad(join(path, key), "needs 3 integers");
    out[i] = a[i].get<std::int64_t>();
    if (out[i] < lo || out[i] > hi) throw bad(join(path, key), "out of range");
  }
  return out;
}

std::string readTextFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw FormatError(path + ": " + what);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace amrcast
