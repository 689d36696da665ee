// The resolved case: every parameter of a run, with the defaults of docs/model.md / docs/cases.md.
// Parsed from TOML by src/io/case_file.* (schema-driven: one line per key there), written
// back as case.resolved.toml. Units SI (m, N, Pa, J/m², m/step under density scaling).
#pragma once
#include <array>
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace pm2d {

/// Contact material (docs/model.md §2.3–2.5). sigma_c <= 0 means no compressive cap.
struct ContactMaterial {
  double E_bar = 0;    ///< Pa
  double alpha = 0;    ///< k_s / k_n
  double sigma_t = 0;  ///< Pa
  double tau_c = 0;    ///< Pa
  double mu = 1.0;
  double G_n = 0;      ///< J/m²
  double G_s = 0;      ///< J/m²
  double sigma_c = 0;  ///< Pa, <= 0: none
};

inline ContactMaterial default_stone_material() {
  return {8.60e9, 0.11, 8.90e6, 35.7e6, 1.0, 383.8, 56140.3, 0.0};
}
inline ContactMaterial default_mortar_material() {
  return {0.09e9, 0.43, 0.16e6, 0.16e6, 1.0, 1.3, 3.0, 0.80e6};
}

enum class LawKind : std::uint8_t { Elastic, Softening };
enum class MassMode : std::uint8_t { DensityScaling, Real };
enum class LoadingMode : std::uint8_t { Constant, Adaptive };
enum class SpecimenKind : std::uint8_t { Rectangle, Wall };
enum class PlatenLaw : std::uint8_t { Cohesive, Frictional };
/// Generated stone layout: irregular rubble (default) or the compact, Lloyd-relaxed blocks
/// with full-width through-stone bands that earlier versions generated (src/generate/wall.cpp).
enum class StoneLayout : std::uint8_t { Rubble, Blocky };

struct RunSection {
  std::uint64_t seed = 1;
  std::uint64_t max_steps = 0;  ///< 0: no step limit
  int threads = 0;              ///< 0: OpenMP default
  std::string name;             ///< free label (defaults to the case file stem)
};

struct SpecimenSection {
  SpecimenKind kind = SpecimenKind::Rectangle;
  double width = 0.04, height = 0.04, thickness = 0.04;  ///< m
  Material material = Material::Mortar;  ///< rectangle: material of all particles
  double radius_min = 0.714e-3, radius_max = 1.19e-3;     ///< rectangle particles, m
  double stone_radius_min = 3.0e-3, stone_radius_max = 5.0e-3;   ///< wall, m
  double mortar_radius_min = 0.714e-3, mortar_radius_max = 1.19e-3;
  // Wall stones (issue 4).
  std::string stones_file;             ///< polygon file; empty: generate
  double stone_area_fraction = 0.75;
  double stone_size_mean = 0.167;      ///< m
  double stone_size_spread = 0.3;      ///< relative
  std::vector<double> through_stone_heights_rel = {1.0 / 3.0, 2.0 / 3.0};
  StoneLayout layout = StoneLayout::Rubble;
  // Rubble layout only (wall.cpp explains each; blocky ignores them).
  int relaxation = 0;                  ///< Lloyd iterations of the seeds (0: un-relaxed)
  double stone_aspect = 1.5;           ///< horizontal stretch of the tessellation (≥ 1)
  double small_stone_fraction = 0.3;   ///< wedge / infill stones, fraction by number
  double small_stone_size_rel = 0.4;   ///< their mean size / stone_size_mean
  double through_stone_span = 0.6;     ///< fraction of the width W a through-stone crosses
  double core_width_rel = 0.0;         ///< core of small stones between the leaves, / W; 0: none
};

struct MaterialsSection {
  LawKind law = LawKind::Softening;
  ContactMaterial ss = default_stone_material();
  ContactMaterial mm = default_mortar_material();  ///< m–m and m–s
  ContactMaterial platen = default_mortar_material();  ///< bedding mortar
  PlatenLaw platen_law = PlatenLaw::Cohesive;
  double density_stone = 2600, density_mortar = 1800;  ///< kg/m³ (real-mass mode)
  bool new_contacts = false;  ///< unbonded contacts from disc overlap (docs/model.md §2.1)
};

struct SolverSection {
  MassMode mass = MassMode::DensityScaling;
  double damping = 0.7;  ///< α_d
  double safety = 0.5;   ///< s
  double dt = 0.0;       ///< real-mass mode: 0 = automatic; density scaling: ignored (Δt = 1)
  bool gravity = false;
  bool top_rotation_free = true;
  std::uint64_t guard_every_steps = 100;
};

struct LoadingSection {
  LoadingMode mode = LoadingMode::Constant;
  double rate = 1e-8;           ///< m/step (density scaling) or m/s (real masses)
  double max_disp = 0.0;        ///< m; 0: derived (2 % of the height)
  double stop_fraction = 0.0;   ///< stop post-peak when σ_v < fraction × peak; 0: off
  /// The post-peak stop also needs a quasi-static state: kinetic / strain energy ≤ this
  /// (a fall during a dynamic transient is not the specimen's softening); 0: no condition.
  double stop_kinetic_ratio = 0.05;
  /// Start-up ramp: over the first ramp_steps steps the platen speed rises from 0 to the rate
  /// (half-cosine, boundary/platens.hpp start_ramp); 0: the full rate from the first step.
  std::uint64_t ramp_steps = 0;
  double adaptive_target = 1e-3;  ///< unbalanced-force ratio target
  double rate_min = 1e-10, rate_max = 1e-7;
};

struct OutputSection {
  std::uint64_t every_steps = 1000;
  /// VTK frames besides the first, the last and the peak: every this many steps; 0: by
  /// displacement (vtk_frames).
  std::uint64_t vtk_every_steps = 0;
  /// With vtk_every_steps = 0: a frame each time δ_v passes a multiple of max_disp / vtk_frames
  /// (frames evenly spread over the loading range); 0: none.
  std::uint64_t vtk_frames = 40;
  bool vtk = true;
  bool vtk_compress = true;  ///< zlib-compressed VTK data (ParaView reads both)
  bool vtk_peak = true;      ///< also the frame of the curve row of largest stress (NAME_peak.vtu)
};

struct CheckpointSection {
  std::uint64_t every_steps = 0;  ///< 0: off
  double every_minutes = 30.0;
  int keep = 3;
};

/// Bond of the bar–particle interface (docs/model.md §4.3): strong K = 1000, weak K = 0.001,
/// none = no interface (the bars act through the end plates only).
enum class BondKind : std::uint8_t { Strong, Weak, None };

/// How the link springs are sized (bars.link_stiffness): Element = K × the linked
/// element's own stiffness per link (the original model); PerLength = a grout bond per unit bar
/// length times each link's share of the bar (FrameModule::build), so that the bar's total
/// bond stiffness does not grow with the number of particles it links.
enum class LinkStiffness : std::uint8_t { Element, PerLength };

/// Steel connectors (docs/model.md §4). Levels are heights from the base (m); per_level[k] bars
/// of diameter d are lumped into the section of level k. Empty levels: no bars.
struct BarsSection {
  std::vector<double> levels;   ///< m from the base
  std::vector<int> per_level;   ///< bars per level (same length as levels)
  double diameter = 0.012;      ///< m
  int elements = 20;            ///< frame elements per bar
  double E = 200e9;             ///< Pa
  double sigma_y = 590e6;       ///< Pa
  BondKind bond = BondKind::Strong;
  double K = 0;                 ///< interface factor override; 0: from bond
  /// β: each link's springs are scaled down so that its translational stiffness bound is at
  /// most β × its particle's own (contacts and walls); 0: no cap (docs/model.md §4.3).
  double link_cap = 0;
  double hole_diameter = 0.016; ///< m, D_hole
  double tau_b = 2.0e6;         ///< Pa, bond strength
  LinkStiffness link_stiffness = LinkStiffness::Element;
  double grout_modulus = 10e9;  ///< Pa, Young's modulus E_g of the grout (per-length links)
  double grout_poisson = 0.2;   ///< ν_g of the grout: G_g = E_g / (2(1 + ν_g))
  bool plates = true;           ///< end plates (docs/model.md §4.4)
  double plate_height = 0.10;   ///< m, along the wall height
  double plate_thickness = 0.05;  ///< m
  double plate_width = 0.10;    ///< m, out-of-plane width of one plate (one per bar)
  double steel_density = 7850;  ///< kg/m³ (real-mass mode)
};

struct Case {
  std::string source_file;  ///< where it was read from (for messages)
  RunSection run;
  SpecimenSection specimen;
  MaterialsSection materials;
  SolverSection solver;
  LoadingSection loading;
  OutputSection output;
  CheckpointSection checkpoint;
  BarsSection bars;

  /// Material of a contact type (m–s uses the mortar material, docs/model.md §2.5).
  const ContactMaterial& material(ContactType t) const {
    switch (t) {
      case ContactType::SS: return materials.ss;
      case ContactType::Platen: return materials.platen;
      default: return materials.mm;
    }
  }
};

/// The displacement limit of the loading: loading.max_disp, or 2 % of the height when 0.
inline double max_displacement(const Case& cs) {
  return cs.loading.max_disp > 0 ? cs.loading.max_disp : 0.02 * cs.specimen.height;
}

/// The guard's interval in steps: solver.guard_every_steps, at least 1.
inline std::uint64_t guard_interval(const Case& cs) { return std::max<std::uint64_t>(1, cs.solver.guard_every_steps); }

}  // namespace pm2d
