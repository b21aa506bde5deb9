// Material presets. docs/materials.md derives every number; the short version:
//  - stretch: a grid spring of spacing h standing for a strip of width h has stiffness equal to
//    the cloth's 2D Young's modulus E (N/m), so stretch_compliance = 1 / E;
//  - shear: 1/10 of the stretch stiffness (woven and knit cloth shear far more easily);
//  - bend: the bending stiffness B itself; BuildModel (sim/model.cc) turns it into the
//    compliance of the chosen bending model.

#include <sstream>

#include "core/error.h"
#include "sim/model.h"

namespace refold::sim {
namespace {

Material Make(const std::string& name, double density, double young, double bending) {
  Material m;
  m.name = name;
  m.density = density;
  m.stretch_compliance = 1.0 / young;
  m.shear_compliance = 10.0 / young;
  m.bending_stiffness = bending;
  return m;
}

}  // namespace

std::vector<std::string> Material::Names() { return {"default", "tshirt", "sweater", "swimsuit"}; }

Material Material::Named(const std::string& name) {
  // density kg/m^2, 2D Young's modulus N/m, bending stiffness N m
  if (name == "default") return Make(name, 0.30, 1000.0, 30e-6);   // cotton hand towel
  if (name == "tshirt") return Make(name, 0.187, 414.0, 23e-6);    // ARCSim gray-interlock
  if (name == "sweater") return Make(name, 0.224, 305.0, 34.5e-6); // navy-sparkle-sweat
  if (name == "swimsuit") return Make(name, 0.204, 170.0, 44.5e-6);// white-swim-solid
  std::ostringstream s;
  s << "unknown material '" << name << "' (known:";
  for (const auto& n : Names()) s << " " << n;
  s << ")";
  throw InputError(s.str());
}

void Material::Validate() const {
  auto positive = [](double v, const char* field) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("Material.") + field + " must be finite and > 0");
    }
  };
  auto non_negative = [](double v, const char* field) {
    if (!(v >= 0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("Material.") + field + " must be finite and >= 0");
    }
  };
  positive(density, "density");
  non_negative(stretch_compliance, "stretch_compliance");
  non_negative(shear_compliance, "shear_compliance");
  positive(bending_stiffness, "bending_stiffness");
  if (!(bending_yield_curvature > 0)) {  // infinity allowed: elastic
    throw std::invalid_argument("Material.bending_yield_curvature must be > 0 (infinity: elastic)");
  }
  non_negative(damping, "damping");
  non_negative(table_friction, "table_friction");
  non_negative(cloth_friction, "cloth_friction");
}

}  // namespace refold::sim
