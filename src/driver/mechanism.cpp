#include "driver/mechanism.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <sstream>

#include "scene/world.hpp"

namespace pm2d {

namespace fs = std::filesystem;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kBandTarget = 0.10;  ///< m, target band height
constexpr double kLevelHalf = 0.05;   ///< m, half height of the band around a bar level
constexpr double kCapTol = 1e-9;      ///< relative: F_n within this of −F_c is on the cap
const char* const kCrackCols[5] = {"cracks_bed", "cracks_leaf", "cracks_face", "cracks_ss", "cracks_platen"};
const char* const kDamageCols[3] = {"damage_bed", "damage_leaf", "damage_face"};

bool is_mortar_joint(ContactType t) { return t == ContactType::MM || t == ContactType::MS; }
}  // namespace

JointKind classify_joint(V2 n, V2 xc, double width) {
  if (std::abs(n.y) >= std::abs(n.x)) return JointKind::Bed;
  return std::abs(xc.x - 0.5 * width) < width / 6.0 ? JointKind::Leaf : JointKind::Face;
}

JointKind classify_contact(const World& w, std::size_t i) {
  const ContactType t = w.C.type[i];
  if (t == ContactType::SS) return JointKind::StoneStone;
  if (!is_mortar_joint(t)) return JointKind::Other;
  const Index a = w.C.a[i], b = w.C.b[i];
  const V2 xa{w.P.x0[a], w.P.y0[a]}, xb{w.P.x0[b], w.P.y0[b]};
  const V2 d = xb - xa;
  const double len = std::sqrt(dot(d, d));
  if (!(len > 0)) return JointKind::Face;  // coincident centres cannot occur; keep it defined
  return classify_joint((1.0 / len) * d, xa + w.C.fa[i] * d, w.cs.specimen.width);
}

int mechanism_bands(double height) {
  const long n = std::lround(height / kBandTarget);
  return static_cast<int>(std::clamp<long>(n, 4, 24));
}

FaceBand face_band(const World& w, double y0, double y1) {
  FaceBand b;
  b.y0 = y0;
  b.y1 = y1;
  // side_edges holds one piece per (particle, face), in the order of the Laguerre boundary
  // (sorted by particle): the same particles as face_left / face_right, with their extent.
  for (const BoundaryEdge& e : w.side_edges) {
    if (!(std::min(e.s1, y1) > std::max(e.s0, y0))) continue;  // touching a band edge is not in it
    if (e.side == Side::Left) b.left.push_back(e.p);
    else if (e.side == Side::Right) b.right.push_back(e.p);
  }
  return b;
}

double band_lateral_strain(const World& w, const FaceBand& b) {
  if (b.left.empty() || b.right.empty()) return kNaN;
  auto mean_ux = [&](const std::vector<Index>& ids) {
    double s = 0;
    for (Index i : ids) s += w.P.x[i] - w.P.x0[i];
    return s / static_cast<double>(ids.size());
  };
  return (mean_ux(b.right) - mean_ux(b.left)) / w.cs.specimen.width;
}

MechanismOutput::MechanismOutput(std::string dir, const World& w)
    : path_((fs::path(dir) / "mechanism.csv").string()), laws_(make_law_table(w.cs)) {
  const double H = w.cs.specimen.height;
  const int nb = mechanism_bands(H);
  for (int k = 0; k < nb; ++k) bands_.push_back(face_band(w, H * k / nb, H * (k + 1) / nb));
  for (double h : w.cs.bars.levels)  // the bar levels (none without bars)
      levels_.push_back(face_band(w, std::max(0.0, h - kLevelHalf), std::min(H, h + kLevelHalf)));
  kind_.resize(w.C.size());
  for (std::size_t i = 0; i < w.C.size(); ++i) {
    kind_[i] = classify_contact(w, i);
    if (is_mortar_joint(w.C.type[i])) ++mortar_contacts_;
  }
  kind_count_.assign(3, 0);
  for (JointKind k : kind_)
    if (static_cast<int>(k) < 3) ++kind_count_[static_cast<int>(k)];
  cols_ = {"step", "disp_mm", "stress_MPa"};
  for (int k = 0; k < nb; ++k) cols_.push_back(fmt::format("lat_b{:02d}", k + 1));
  cols_.push_back("lat_max");
  cols_.push_back("lat_max_y_m");
  for (std::size_t k = 0; k < levels_.size(); ++k) cols_.push_back(fmt::format("lat_at_level_{}", k + 1));
  cols_.push_back("cap_fraction");
  for (const char* c : kCrackCols) cols_.push_back(c);
  for (const char* c : kDamageCols) cols_.push_back(c);
}
MechanismOutput::~MechanismOutput() = default;

MechanismState MechanismOutput::measure(const World& w) const {
  MechanismState s;
  s.lat_max = s.lat_max_y = kNaN;
  for (const FaceBand& b : bands_) {
    const double e = band_lateral_strain(w, b);
    s.bands.push_back(e);
    if (!std::isnan(e) && (std::isnan(s.lat_max) || e > s.lat_max)) {  // first band of a tie
      s.lat_max = e;
      s.lat_max_y = 0.5 * (b.y0 + b.y1);
    }
  }
  for (const FaceBand& b : levels_) s.levels.push_back(band_lateral_strain(w, b));

  // One serial pass in storage order: the sums are then independent of the thread count.
  const ContactStore& C = w.C;
  std::size_t capped = 0;
  double dsum[3] = {0, 0, 0};
  for (std::size_t i = 0; i < C.size(); ++i) {
    const int t = static_cast<int>(C.type[i]);
    const int k = static_cast<int>(kind_[i]);
    if (C.crack[i] != law::kIntact && k < 4) ++s.cracks[k];
    if (k >= 3) continue;
    const law::Variant v = laws_.variant[t];
    const law::Params& p = laws_.params[t];
    if (v == law::Variant::SofteningCap && C.Fn[i] <= -p.cap_stress * C.A[i] * (1.0 - kCapTol)) ++capped;
    if (v == law::Variant::Softening || v == law::Variant::SofteningCap) {
      const law::State st{C.Fn[i], C.Fs[i], C.un[i], C.us[i], C.un_max[i], C.us_max[i], C.crack[i]};
      dsum[k] += law::damage(p, C.A[i], C.d0[i], st).D;
    }
  }
  for (std::size_t i = 0; i < w.WC.size(); ++i)
    if (w.WC.crack[i] != law::kIntact) ++s.cracks[4];
  s.cap_fraction = mortar_contacts_ > 0 ? static_cast<double>(capped) / static_cast<double>(mortar_contacts_) : 0.0;
  for (int k = 0; k < 3; ++k) s.damage[k] = kind_count_[k] > 0 ? dsum[k] / kind_count_[k] : 0.0;
  return s;
}

void MechanismOutput::open() {
  if (!csv_) csv_ = std::make_unique<CsvWriter>(path_, cols_);
}

void MechanismOutput::row(const World& w, const CurvePoint& p, std::size_t curve_rows) {
  open();
  if (csv_->rows() >= curve_rows) return;
  const MechanismState s = measure(w);
  std::vector<CsvValue> v = {p.m.step, p.m.disp_mm, p.m.stress_MPa};
  for (double e : s.bands) v.emplace_back(e);
  v.emplace_back(s.lat_max);
  v.emplace_back(s.lat_max_y);
  for (double e : s.levels) v.emplace_back(e);
  v.emplace_back(s.cap_fraction);
  for (std::uint64_t c : s.cracks) v.emplace_back(c);
  for (double d : s.damage) v.emplace_back(d);
  csv_->row(v);
}

void MechanismOutput::resume(std::size_t rows, const std::vector<CurvePoint>& points) {
  open();
  if (csv_->rows() >= rows) {
    csv_->truncate_to_rows(rows);
    return;
  }
  // Rows lost in a crash (or a folder written before this file existed): their state is gone.
  for (std::size_t i = csv_->rows(); i < rows && i < points.size(); ++i) {
    std::vector<CsvValue> v(cols_.size(), CsvValue(kNaN));
    v[0] = points[i].m.step;
    v[1] = points[i].m.disp_mm;
    v[2] = points[i].m.stress_MPa;
    csv_->row(v);
  }
}

namespace {
/// mechanism.csv as columns by name (nan cells parse as nan).
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}
}  // namespace

// summary.json `mechanism`:
//   peak_step            step of the peak row: the curve row of largest stress_MPa (the first
//                        of a tie), as the elastic fit takes it
//   lat_max, lat_max_y_m, cap_fraction, cracks_bed, cracks_leaf, cracks_face, cracks_ss,
//   cracks_platen        mechanism.csv's values at that row (null if its state was lost)
//   dilatancy_onset_stress_ratio, dilatancy_onset_disp_mm
//                        σ/σ_peak and displacement at the onset of dilatancy, taken as the row
//                        of least specimen area (the classical "critical stress" of
//                        compression tests, where the volumetric strain reverses): among the
//                        rows up to the peak, the first with the largest compaction
//                        ε_v − ε_lat (ε_v = disp/H, ε_lat = curve.csv's lateral_strain,
//                        both positive as shortening / widening). 1 means the area still
//                        shrank at the peak (no pre-peak dilatancy). Unlike a threshold on
//                        the secant ratio ε_lat/ε_v it needs no constant and does not fire on
//                        the elastic Poisson effect. null without a positive peak.
void MechanismOutput::summary(JsonObject& j, const std::vector<CurvePoint>& pts, double height) const {
  if (pts.empty()) return;
  auto& m = j.object("mechanism");
  std::size_t ipk = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (pts[i].m.stress_MPa > pts[ipk].m.stress_MPa) ipk = i;
  const std::uint64_t step = pts[ipk].m.step;
  m.set("peak_step", step);

  std::ifstream in(path_);
  std::string line;
  std::vector<std::string> head, at;
  if (std::getline(in, line)) head = split(line);
  while (std::getline(in, line)) {
    std::vector<std::string> r = split(line);
    if (!r.empty() && r[0] == std::to_string(step)) {
      at = std::move(r);
      break;
    }
  }
  auto cell = [&](const std::string& name) -> JsonValue {
    const auto it = std::find(head.begin(), head.end(), name);
    const std::size_t k = static_cast<std::size_t>(it - head.begin());
    if (it == head.end() || k >= at.size()) return nullptr;
    return std::strtod(at[k].c_str(), nullptr);  // "nan" → nan → null
  };
  auto count = [&](const std::string& name) -> JsonValue {
    const auto it = std::find(head.begin(), head.end(), name);
    const std::size_t k = static_cast<std::size_t>(it - head.begin());
    if (it == head.end() || k >= at.size() || at[k] == "nan") return nullptr;
    return static_cast<std::uint64_t>(std::strtoull(at[k].c_str(), nullptr, 10));
  };
  m.set("lat_max", cell("lat_max"));
  m.set("lat_max_y_m", cell("lat_max_y_m"));
  m.set("cap_fraction", cell("cap_fraction"));
  for (const char* c : kCrackCols) m.set(c, count(c));

  const double peak = pts[ipk].m.stress_MPa;
  if (!(peak > 0) || !(height > 0)) {
    m.set("dilatancy_onset_stress_ratio", nullptr);
    m.set("dilatancy_onset_disp_mm", nullptr);
    return;
  }
  std::size_t ion = 0;
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i <= ipk; ++i) {
    const double c = pts[i].m.disp_mm * 1e-3 / height - pts[i].lateral_strain;
    if (c > best) {
      best = c;
      ion = i;
    }
  }
  m.set("dilatancy_onset_stress_ratio", pts[ion].m.stress_MPa / peak);
  m.set("dilatancy_onset_disp_mm", pts[ion].m.disp_mm);
}

}  // namespace pm2d
