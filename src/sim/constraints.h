#pragma once
// Constraint projections of the XPBD solver: small stateless functions on plain floats or on
// packed positions (Packed), apart from the bookkeeping (ordering, neighbour lists) in step.cc.
// Every function moves positions only; velocities are derived from positions at the end of a substep.

#include <cmath>

namespace refold::sim {

/// A vertex position packed for the constraint sweeps: x, y, z and a lane kept at zero, one
/// 16-byte SIMD register, so that a constraint loads and stores each of its vertices once
/// (step.cc packs the positions before the sweeps and unpacks them after).
typedef float Packed __attribute__((vector_size(16)));

/// x^2 + y^2 + z^2 of a packed vector, summed in that order.
inline float Norm2(Packed d) { return d[0] * d[0] + d[1] * d[1] + d[2] * d[2]; }

/// XPBD distance constraint C = |pa - pb| - rest, one iteration with lambda starting at zero
/// (small steps: one iteration per substep, Macklin et al. 2019):
/// dlambda = -C / (wa + wb + alpha / dt^2), p += w * dlambda * grad C.
/// `alpha_tilde` is compliance / dt^2. Returns nothing; wa = wb = 0 leaves both points.
inline void ProjectDistance(Packed& a, Packed& b, float wa, float wb, float rest,
                            float alpha_tilde) {
  const Packed d = a - b;
  const float len2 = Norm2(d);
  const float wsum = wa + wb + alpha_tilde;
  if (len2 < 1e-20f || wsum <= 0.0f) return;
  const float len = std::sqrt(len2);
  const float s = -(len - rest) / (wsum * len);  // dlambda / len
  a += (wa * s) * d;
  b -= (wb * s) * d;
}

/// The unit normal of an interior (5-point) bending stencil: (v2 - v1) x (v4 - v3), the cross
/// product of its two chords. False where they are parallel.
inline bool StencilNormal(const float* x, const float* y, const float* z, const int* v, float* n) {
  const float ax = x[v[2]] - x[v[1]], ay = y[v[2]] - y[v[1]], az = z[v[2]] - z[v[1]];
  const float bx = x[v[4]] - x[v[3]], by = y[v[4]] - y[v[3]], bz = z[v[4]] - z[v[3]];
  n[0] = ay * bz - az * by;
  n[1] = az * bx - ax * bz;
  n[2] = ax * by - ay * bx;
  const float len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  if (len2 < 1e-20f) return false;
  const float inv = 1.0f / std::sqrt(len2);
  n[0] *= inv;
  n[1] *= inv;
  n[2] *= inv;
  return true;
}

/// The stencil's Laplacian L = the sum of the neighbours' positions minus (points - 1) times
/// the centre's: zero on any flat (or rigidly moved) patch, along the normal when it bends.
template <int kPoints>
inline void StencilLaplacian(const float* x, const float* y, const float* z, const int* v,
                             float* l) {
  constexpr float kCentre = -(kPoints - 1);
  l[0] = kCentre * x[v[0]];
  l[1] = kCentre * y[v[0]];
  l[2] = kCentre * z[v[0]];
  for (int k = 1; k < kPoints; ++k) {
    l[0] += x[v[k]];
    l[1] += y[v[k]];
    l[2] += z[v[k]];
  }
}

/// The isometric bending constraint's value C = L - rest n of a stencil (below), into c[3];
/// only interior (5-point) stencils have a normal, and so a rest value.
template <int kPoints>
inline void BendResidual(const float* x, const float* y, const float* z, const int* v, float rest,
                         float* c) {
  StencilLaplacian<kPoints>(x, y, z, v, c);
  if constexpr (kPoints != 5) return;
  float n[3];
  if (rest != 0.0f && StencilNormal(x, y, z, v, n)) {
    c[0] -= rest * n[0];
    c[1] -= rest * n[1];
    c[2] -= rest * n[2];
  }
}

/// The denominator of a stencil's XPBD step, sum w_k c_k^2 + alpha~ (ProjectBendStencil): it
/// changes only when a grasp changes the inverse masses, so StepFrame computes the step's
/// factor -omega / denominator once a frame.
template <int kPoints>
inline float BendDenominator(const int* v, const float* w, float alpha_tilde) {
  constexpr float kCentre = -(kPoints - 1);
  float wsum = kCentre * kCentre * w[v[0]] + alpha_tilde;
  for (int k = 1; k < kPoints; ++k) wsum += w[v[k]];
  return wsum;
}

/// XPBD isometric bending constraint of one stencil (sim/model.h, BendStencilSet) on packed
/// positions `p`: C = L - rest n, a 3-vector, where `rest` is the stencil's plastic rest value
/// of n . L (0 for a cloth that was never creased: then C = L and n is not needed). Gradient
/// coefficient c_k (1 per neighbour, -(points - 1) for the centre; n held fixed over the
/// projection), so an iteration is dlambda = -omega (C + alpha~ lambda) / (sum w_k c_k^2 +
/// alpha~), p_k += w_k c_k dlambda (omega > 1: successive over-relaxation), with the stencil's
/// multiplier `lambda` (zero at the start of a substep) carried over the iterations;
/// `factor` is -omega / BendDenominator. The same arithmetic as BendResidual on each axis.
template <int kPoints>
inline void ProjectBendStencil(Packed* p, const int* v, const float* w, float alpha_tilde,
                               float factor, float rest, Packed& lambda) {
  constexpr float kCentre = -(kPoints - 1);
  Packed c = kCentre * p[v[0]];
  for (int k = 1; k < kPoints; ++k) c += p[v[k]];
  if constexpr (kPoints == 5) {
    if (rest != 0.0f) {
      const Packed a = p[v[2]] - p[v[1]], b = p[v[4]] - p[v[3]];
      Packed n = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0],
                  0.0f};
      const float len2 = Norm2(n);
      if (len2 >= 1e-20f) c -= rest * (n * (1.0f / std::sqrt(len2)));
    }
  }
  const Packed step = factor * (c + alpha_tilde * lambda);
  lambda += step;
  p[v[0]] += (kCentre * w[v[0]]) * step;
  for (int k = 1; k < kPoints; ++k) p[v[k]] += w[v[k]] * step;
}

/// Plastic flow of an interior stencil's rest value `rest` (of n . L): when the elastic part
/// n . L - rest exceeds `yield` (the yield curvature times h^2), the rest value follows it to
/// within `yield`, so a crease bent beyond the yield stays partly bent (a perfectly plastic
/// bend; ARCSim's plastic rest curvature works the same way).
inline void PlasticBend(const float* x, const float* y, const float* z, const int* v, float yield,
                        float& rest) {
  float n[3], l[3];
  if (!StencilNormal(x, y, z, v, n)) return;
  StencilLaplacian<5>(x, y, z, v, l);
  const float elastic = n[0] * l[0] + n[1] * l[1] + n[2] * l[2] - rest;
  if (elastic > yield) rest += elastic - yield;
  if (elastic < -yield) rest += elastic + yield;
}

/// Long-range attachment (tether; Kim, Chentanez, Mueller-Fischer 2012): a free vertex may be
/// no farther from a held vertex at (hx, hy, hz) than `max_len`, their rest (geodesic) distance
/// on the flat cloth. Unilateral and one-sided (the held vertex is kinematic). It keeps the
/// stiff, nearly inextensible cloth from sagging under a few Gauss-Seidel sweeps, a known
/// weakness of PBD when the whole weight hangs from one or two vertices.
inline void ProjectTether(float& x, float& y, float& z, float hx, float hy, float hz,
                          float max_len) {
  float dx = x - hx, dy = y - hy, dz = z - hz;
  float len2 = dx * dx + dy * dy + dz * dz;
  if (len2 <= max_len * max_len) return;
  float len = std::sqrt(len2);
  float s = (max_len - len) / len;
  x += s * dx;
  y += s * dy;
  z += s * dz;
}

/// Position-level Coulomb friction (Macklin et al. 2014, §6.1): `tx, ty, tz` is the tangential
/// displacement over the substep relative to the other surface and `depth` the penetration
/// resolved in this substep (normal impulse / mass times dt). Static: the slip is undone when
/// it is within mu_s * depth; kinetic: it is reduced by mu_k * depth. Returns the factor f in
/// [0, 1]: the correction is -f * t.
inline float FrictionFactor(float tx, float ty, float tz, float depth, float mu_s, float mu_k) {
  float t2 = tx * tx + ty * ty + tz * tz;
  if (t2 <= 0.0f || depth <= 0.0f) return 0.0f;
  float t = std::sqrt(t2);
  if (t < mu_s * depth) return 1.0f;
  return std::fmin(mu_k * depth / t, 1.0f);
}

/// Table contact for one free vertex: keeps it above z = 0 and applies friction against the
/// table, which moved by (tdx, tdy) in this substep. (px, py, pz) is the position at the start
/// of the substep.
inline void ProjectTable(float& x, float& y, float& z, float px, float py, float tdx, float tdy,
                         float mu_s, float mu_k) {
  if (z >= 0.0f) return;
  float depth = -z;
  z = 0.0f;
  float tx = (x - px) - tdx, ty = (y - py) - tdy;
  float f = FrictionFactor(tx, ty, 0.0f, depth, mu_s, mu_k);
  x -= f * tx;
  y -= f * ty;
}

/// Cloth-cloth contact of two vertices: pushes them apart to `target` along the line between
/// them, weighted by inverse mass, and applies friction to their relative tangential motion in
/// this substep. (pa*, pb*) are the positions at the start of the substep.
/// Returns whether the pair was in contact.
inline bool ProjectPair(float& ax, float& ay, float& az, float& bx, float& by, float& bz,
                        float pax, float pay, float paz, float pbx, float pby, float pbz,
                        float wa, float wb, float target, float mu_s, float mu_k) {
  float dx = ax - bx, dy = ay - by, dz = az - bz;
  float len2 = dx * dx + dy * dy + dz * dz;
  float wsum = wa + wb;
  if (len2 >= target * target || len2 < 1e-20f || wsum <= 0.0f) return false;
  float len = std::sqrt(len2);
  float nx = dx / len, ny = dy / len, nz = dz / len;
  float depth = target - len;
  float ka = wa / wsum, kb = wb / wsum;
  ax += ka * depth * nx;
  ay += ka * depth * ny;
  az += ka * depth * nz;
  bx -= kb * depth * nx;
  by -= kb * depth * ny;
  bz -= kb * depth * nz;
  // relative displacement over the substep, tangential part
  float rx = (ax - pax) - (bx - pbx), ry = (ay - pay) - (by - pby), rz = (az - paz) - (bz - pbz);
  float rn = rx * nx + ry * ny + rz * nz;
  rx -= rn * nx;
  ry -= rn * ny;
  rz -= rn * nz;
  float f = FrictionFactor(rx, ry, rz, depth, mu_s, mu_k);
  ax -= ka * f * rx;
  ay -= ka * f * ry;
  az -= ka * f * rz;
  bx += kb * f * rx;
  by += kb * f * ry;
  bz += kb * f * rz;
  return true;
}

/// Velocity pass of a contact (inelastic, as in Macklin et al. 2019 / Mueller et al. 2020):
/// the push-out of a penetration must not turn into a separating velocity, or a vertex that
/// lands on another layer is flung away. Removes the separating part of the relative normal
/// velocity of a pair that was in contact in this substep.
inline void InelasticPair(float ax, float ay, float az, float bx, float by, float bz, float& vax,
                          float& vay, float& vaz, float& vbx, float& vby, float& vbz, float wa,
                          float wb) {
  float dx = ax - bx, dy = ay - by, dz = az - bz;
  float len2 = dx * dx + dy * dy + dz * dz;
  float wsum = wa + wb;
  if (len2 < 1e-20f || wsum <= 0.0f) return;
  float inv = 1.0f / std::sqrt(len2);
  float nx = dx * inv, ny = dy * inv, nz = dz * inv;
  float vn = (vax - vbx) * nx + (vay - vby) * ny + (vaz - vbz) * nz;
  if (vn <= 0.0f) return;
  float ka = wa / wsum * vn, kb = wb / wsum * vn;
  vax -= ka * nx;
  vay -= ka * ny;
  vaz -= ka * nz;
  vbx += kb * nx;
  vby += kb * ny;
  vbz += kb * nz;
}

}  // namespace refold::sim
