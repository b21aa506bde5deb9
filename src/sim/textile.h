#pragma once
// The textile tests of fabric labs, run on the simulated cloth: what a material's numbers
// become in the simulation (docs/materials.md "Textile tests"). Each builds its own scene on the
// 32x32 cloth: pinned vertices (inverse mass 0) stand for the clamp or the pedestal, the cloth
// starts flat well above the table and settles under gravity.

#include <string>
#include <vector>

#include "sim/model.h"

namespace refold::sim {

/// The bending length plate theory gives a material: (B / W)^(1/3), W = density * gravity, m.
double BendingLength(const Material& material, double gravity);

/// Settling of a static test: the equilibrium does not depend on damping, so the tests settle
/// with a heavier drag than the material's to get there in fewer frames.
struct SettleOptions {
  int frames = 200;        ///< frames stepped before measuring (8 s)
  double damping = 5.0;    ///< drag used while settling, 1/s (replaces the material's)
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// Cantilever bending length (ASTM D1388, Peirce 1930): the cloth is clamped flat along one
/// side and sticks out by an overhang l; the test finds the overhang at which the line from
/// the clamp's edge to the free edge droops by 41.5 degrees, and the bending length is c = l/2.
/// The plate theory the standard rests on gives c = (B / W)^(1/3), W = density * gravity.
/// The whole 0.24 m width is used (ASTM's 2.5 cm strip avoids a real fabric's anticlastic
/// stiffening, which the simulator's bending has no term for). Overhangs are whole numbers of
/// grid spacings, so the 41.5 degree overhang is interpolated between the two that enclose it.
struct CantileverResult {
  std::vector<double> overhang_m;   ///< overhangs tried, m
  std::vector<double> droop_deg;    ///< droop angle of the free edge at each (mean over the edge)
  double overhang_at_41_5_m = 0;    ///< interpolated; NaN when no tried overhang reached 41.5 deg
  double bending_length_m = 0;      ///< measured c = overhang / 2
  double expected_bending_length_m = 0;  ///< (B / W)^(1/3) from the material
  double max_speed = 0;             ///< fastest vertex at the end of the last settle, m/s
};
CantileverResult Cantilever(const Material& material, const SimOptions& options,
                            const SettleOptions& settle = SettleOptions{});

/// Drape coefficient (Cusick; ISO 9073-9): the cloth is laid centred on a disc 0.6 times its
/// side across (Cusick's 18 cm disc under a 30 cm specimen) and hangs around it; the
/// coefficient is (projected area - disc area) / (cloth area - disc area): 1 for a cloth that
/// stays flat, near 0 for one that hangs straight down.
struct DrapeResult {
  double disc_radius_m = 0;
  double projected_area_m2 = 0;   ///< area of the settled cloth seen from above
  double drape_coefficient = 0;
  double max_speed = 0;           ///< fastest vertex at the end of the settle, m/s
};
DrapeResult Drape(const Material& material, const SimOptions& options,
                  const SettleOptions& settle = SettleOptions{});

/// Stretch under a known load: the cloth hangs from its top edge (clamped) with `load_n`
/// newtons spread over its bottom edge. Expected strain from the material's 2D Young's
/// modulus E (N/m): (load + half the cloth's own weight) / (E * width), the mean strain of a
/// strip that carries the load and its own weight.
struct StretchResult {
  double load_n = 0;
  double strain = 0;              ///< measured: mean bottom-edge drop / rest length - 1
  double expected_strain = 0;
  double max_speed = 0;
};
StretchResult HangingStrip(const Material& material, const SimOptions& options, double load_n,
                           const SettleOptions& settle = SettleOptions{});

}  // namespace refold::sim
