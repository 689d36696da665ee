// Small 2D vector math for the kernels (std only). Plain aggregates so that the compiler
// keeps them in registers; no hidden normalisation or allocation.
#pragma once
#include <cmath>

namespace pm2d {

using Real = double;

struct V2 {
  Real x = 0, y = 0;
};

inline constexpr V2 operator+(V2 a, V2 b) { return {a.x + b.x, a.y + b.y}; }
inline constexpr V2 operator-(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
inline constexpr V2 operator-(V2 a) { return {-a.x, -a.y}; }
inline constexpr V2 operator*(Real s, V2 a) { return {s * a.x, s * a.y}; }
inline constexpr V2 operator*(V2 a, Real s) { return {s * a.x, s * a.y}; }
inline constexpr Real dot(V2 a, V2 b) { return a.x * b.x + a.y * b.y; }
/// z-component of the 3D cross product a × b.
inline constexpr Real cross(V2 a, V2 b) { return a.x * b.y - a.y * b.x; }
/// ω ẑ × r  (velocity of a point at lever r on a body spinning at ω).
inline constexpr V2 cross(Real w, V2 r) { return {-w * r.y, w * r.x}; }
/// Rotate +90°: the tangent t = (−n_y, n_x) of docs/model.md §2.1.
inline constexpr V2 perp(V2 a) { return {-a.y, a.x}; }
inline Real norm(V2 a) { return std::sqrt(dot(a, a)); }

}  // namespace pm2d
