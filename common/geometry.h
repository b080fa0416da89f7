// Double-precision points, vectors and axis-aligned boxes, and 64-bit integer lattice indices.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace amrcast {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  double& operator[](int a) { return a == 0 ? x : (a == 1 ? y : z); }
  double operator[](int a) const { return a == 0 ? x : (a == 1 ? y : z); }
  friend Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
  friend Vec3 operator*(double s, Vec3 a) { return a * s; }
  friend bool operator==(Vec3 a, Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
};

// Integer lattice coordinates (block coordinates, vertex indices). 64 bits so that level 25+
// blocks of many root blocks still fit.
struct Index3 {
  std::int64_t i = 0, j = 0, k = 0;
  std::int64_t& operator[](int a) { return a == 0 ? i : (a == 1 ? j : k); }
  std::int64_t operator[](int a) const { return a == 0 ? i : (a == 1 ? j : k); }
  friend Index3 operator+(Index3 a, Index3 b) { return {a.i + b.i, a.j + b.j, a.k + b.k}; }
  friend bool operator==(Index3 a, Index3 b) { return a.i == b.i && a.j == b.j && a.k == b.k; }
  friend bool operator!=(Index3 a, Index3 b) { return !(a == b); }
};

// Closed-open box [lo, hi) in space; hi > lo on every axis for a valid box.
struct Box3 {
  Vec3 lo, hi;
  Vec3 extent() const { return hi - lo; }
  Vec3 center() const { return (lo + hi) * 0.5; }
  double volume() const {
    Vec3 e = extent();
    return e.x * e.y * e.z;
  }
  bool contains(Vec3 p) const {
    return p.x >= lo.x && p.x < hi.x && p.y >= lo.y && p.y < hi.y && p.z >= lo.z && p.z < hi.z;
  }
  void extend(const Box3& b) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], b.lo[a]);
      hi[a] = std::max(hi[a], b.hi[a]);
    }
  }
};

}  // namespace amrcast
