// The monitors of one step: a row of curve.csv plus the energy tally (docs/outputs.md).
#pragma once
#include <cstdint>

namespace pm2d {

/// One row of curve.csv plus the energy tally (docs/cases.md §4, docs/model.md §3.3).
struct Monitor {
  std::uint64_t step = 0;
  double disp_mm = 0, stress_MPa = 0, platen_rot = 0;
  std::uint64_t cracks_tensile = 0, cracks_shear = 0, cracked_in_compression = 0;
  double kinetic = 0, unbalanced_ratio = 0, strain = 0, kinetic_strain_ratio = 0;
  double work_ext = 0, damping = 0, dissipated = 0, energy_error = 0;
  double bottom_stress_MPa = 0;  ///< reaction of the bottom platen (equilibrium check)
  double rate = 0;               ///< current platen rate, m/step
};

}  // namespace pm2d
