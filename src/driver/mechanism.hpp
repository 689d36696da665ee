// Mechanism diagnostics of a run: mechanism.csv, one row per curve.csv row (same steps), and
// the `mechanism` object of summary.json. They tell at a glance whether a specimen fails by
// leaf separation and dilation (the lateral strain grows in some height band, vertical
// joints crack) or by crushing of the bed joints on the compressive cap (cap_fraction grows,
// bed joints damage, little dilation).
//
// Written for every specimen kind. The joint classes below are defined by the geometry of a
// two-leaf wall, but the cap fraction and the dilation profile are just as telling for a
// mortar prism (crushing against the cap vs barrelling), the cost is one pass over the
// contacts per output row, and one file set for every run keeps tools and the split-run tests
// simple. For a rectangle, "leaf" and "face" only mean "vertical joint in the central third /
// in an outer third of the width".
//
// Columns (strains dimensionless, expansion positive):
//   step, disp_mm, stress_MPa   as in curve.csv
//   lat_b01 … lat_bNN           lateral strain per height band, bottom band first. The height H
//                               is split into nb = clamp(round(H / 0.1 m), 4, 24) equal bands
//                               (12 bands of 0.10 m for the 1.20 m wall; at least 4 so that a
//                               short specimen still shows a profile, at most 24 so that every
//                               band holds several face cells). Per band
//                                 (ū_right − ū_left) / W,
//                               ū the unweighted mean horizontal displacement x − x0 of the
//                               particles whose Laguerre cell touches that face (World::
//                               face_left / face_right, the rule of lateral_strain() in
//                               measure.cpp) with a boundary piece [s0, s1] that overlaps the
//                               band by a positive length (a cell straddling two bands counts in
//                               both). nan if a face has no such particle.
//   lat_max, lat_max_y_m        the largest band value (signed: the largest expansion) and its
//                               band centre, m; nan bands are skipped
//   lat_at_level_1 … _K         only with bars: the same measure in y ∈ [h_k − 0.05, h_k + 0.05]
//                               (clipped to [0, H]) around bar level k (bottom first)
//   cap_fraction                of all m–m and m–s contacts, the fraction that sits on the
//                               compressive cap this step: F_n ≤ −σ_c A_c (1 − 1e-9). The law
//                               keeps no flag for it; the return mapping sets F_n to exactly
//                               −σ_c A_c when it clips, so the tolerance only absorbs rounding.
//                               0 without a cap (σ_c ≤ 0) or with the elastic law.
//   cracks_bed, cracks_leaf, cracks_face   cracked (D = 1, crack flag ≠ 0) m–m / m–s contacts
//                               by joint class (below)
//   cracks_ss                   cracked stone–stone contacts
//   cracks_platen               cracked particle–wall contacts (platens with the cohesive
//                               bedding law; end-plate contacts are frictional, never crack).
//                               So cracks_bed + leaf + face + ss + platen = cracks_tensile +
//                               cracks_shear of curve.csv, exactly.
//   damage_bed, damage_leaf, damage_face   mean damage D (law::damage, 1 once cracked) over
//                               the m–m / m–s contacts of the class; 0 for an empty class and
//                               with the elastic law (whose contacts have no damage)
//
// Joint classes, fixed once from the initial geometry (x0, y0) of each m–m / m–s contact:
// normal n along the line of centres, contact point on it at d_A (ContactStore::fa):
//   bed    |n_y| ≥ |n_x|: the normal within 45° of vertical (inclusive), i.e. a horizontal-ish
//          joint, loaded in compression by the platens: where cap crushing shows
//   leaf   otherwise, if the contact point is in the central third, |x − W/2| < W/6: the
//          vertical joint between the two leaves (leaf separation)
//   face   otherwise (vertical joints in the outer thirds: detachment of face stones)
//
// summary.json `mechanism` (MechanismOutput::summary, definitions in mechanism.cpp):
// peak_step; lat_max, lat_max_y_m, cap_fraction and the five crack counts at the peak row (the
// curve row of largest stress); dilatancy_onset_stress_ratio and dilatancy_onset_disp_mm (the
// row of least specimen area before the peak).
//
// Resume: rows are appended and flushed like bars.csv; on resume mechanism.csv keeps exactly
// the checkpoint's curve rows. Rows a crash lost cannot be recomputed (the state of their
// step is gone): they are rewritten with step, disp_mm, stress_MPa from the checkpointed
// curve and nan elsewhere, so the files stay row for row aligned.
//
// Cost: one serial pass over the contacts and the face particles per output row, nothing in
// the step loop (about the cost of Solver::measure(), which every row already pays).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "driver/measure.hpp"
#include "forces/forces.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"

namespace pm2d {

struct World;

enum class JointKind : std::uint8_t { Bed = 0, Leaf = 1, Face = 2, StoneStone = 3, Other = 4 };

/// The class of a joint with unit normal N and contact point XC in a specimen of width W.
JointKind classify_joint(V2 n, V2 xc, double width);
/// The class of pair contact I of W from its initial geometry (StoneStone for s–s).
JointKind classify_contact(const World& w, std::size_t i);

/// Number of height bands: clamp(round(H / 0.1), 4, 24).
int mechanism_bands(double height);

/// The face particles of one height interval [y0, y1].
struct FaceBand {
  double y0 = 0, y1 = 0;
  std::vector<Index> left, right;
};
FaceBand face_band(const World& w, double y0, double y1);
/// (ū_right − ū_left) / W over the band's face particles; nan if a side is empty.
double band_lateral_strain(const World& w, const FaceBand& b);

/// One row's values after step, disp_mm, stress_MPa.
struct MechanismState {
  std::vector<double> bands;   ///< per height band
  double lat_max = 0, lat_max_y = 0;
  std::vector<double> levels;  ///< per bar level
  double cap_fraction = 0;
  std::uint64_t cracks[5] = {};  ///< bed, leaf, face, ss, platen
  double damage[3] = {};         ///< bed, leaf, face
};

class MechanismOutput {
 public:
  /// Classifies the contacts and finds the face particles of the bands and levels of W
  /// (set-up only: all of it is fixed geometry). Opens no file.
  MechanismOutput(std::string dir, const World& w);
  ~MechanismOutput();

  const std::vector<std::string>& columns() const { return cols_; }
  const std::vector<FaceBand>& bands() const { return bands_; }
  MechanismState measure(const World& w) const;

  /// Appends the row of curve point P (W in its state) while the file has fewer than
  /// CURVE_ROWS rows, i.e. when curve.csv has just received P's row. (The curve rewrite of
  /// RunOutputs::resume passes rows this file already holds: nothing is written then.)
  void row(const World& w, const CurvePoint& p, std::size_t curve_rows);
  /// Keeps exactly ROWS data rows (padding lost ones from POINTS, see the header).
  void resume(std::size_t rows, const std::vector<CurvePoint>& points);
  /// summary.json's `mechanism` object (see mechanism.cpp), from mechanism.csv and PTS.
  void summary(JsonObject& j, const std::vector<CurvePoint>& pts, double height) const;

 private:
  void open();
  std::string path_;
  std::vector<std::string> cols_;
  std::vector<FaceBand> bands_, levels_;
  std::vector<JointKind> kind_;  ///< per pair contact
  std::vector<std::uint32_t> kind_count_;  ///< m–m / m–s contacts per class (bed, leaf, face)
  std::size_t mortar_contacts_ = 0;
  LawTable laws_;  ///< as the Solver's (make_law_table of the case): cap and damage
  std::unique_ptr<CsvWriter> csv_;
};

}  // namespace pm2d
