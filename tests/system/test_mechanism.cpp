// Mechanism diagnostics (src/driver/mechanism.*): the lateral-strain profile reproduces rigid
// motions and uniform stretches exactly, the joint classes follow their geometric rule, and
// a small wall run writes mechanism.csv row for row with curve.csv, with crack counts by
// class that add up to curve.csv's totals.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <fmt/format.h>

#include "driver/mechanism.hpp"
#include "driver/run.hpp"
#include "support.hpp"

using namespace pm2d;
using namespace pm2d::testing;
namespace fs = std::filesystem;

namespace {

/// A hand-made specimen W × H: NF face particles on each side face, centred exactly on the
/// face (x0 = 0 and x0 = W), each with a boundary piece of height H / NF — pieces that do not
/// line up with the bands, so some straddle two bands — plus a few interior particles.
World face_world(double W, double H, int nf) {
  World w;
  w.cs.specimen.width = W;
  w.cs.specimen.height = H;
  const double h = H / nf;
  for (int j = 0; j < nf; ++j) {
    const double y = (j + 0.5) * h;
    for (const auto& [x, side] : {std::pair{0.0, Side::Left}, std::pair{W, Side::Right}}) {
      const Index p = static_cast<Index>(w.P.size());
      w.P.add(x, y, 0.4 * h, Material::Mortar, kNone);
      w.side_edges.push_back({p, side, j * h, (j + 1) * h});
      (side == Side::Left ? w.face_left : w.face_right).push_back(p);
    }
  }
  for (int k = 1; k < 4; ++k) w.P.add(0.25 * k * W, 0.2 * k * H, 0.4 * h, Material::Stone, 0);
  return w;
}

/// Moves every particle by u_x = F(x0, y0).
template <class F>
void displace(World& w, F f) {
  for (std::size_t i = 0; i < w.P.size(); ++i) w.P.x[i] = w.P.x0[i] + f(w.P.x0[i], w.P.y0[i]);
}


/// A CSV file as columns of doubles by name.
std::map<std::string, std::vector<double>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) head.push_back(c);
  }
  std::map<std::string, std::vector<double>> cols;
  for (const std::string& h : head) cols[h];
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::size_t k = 0;
    for (std::string c; std::getline(ss, c, ','); ++k) cols[head.at(k)].push_back(std::strtod(c.c_str(), nullptr));
    EXPECT_EQ(k, head.size()) << line;
  }
  return cols;
}

}  // namespace

TEST(MechanismBands, CountFollowsTheHeight) {
  EXPECT_EQ(mechanism_bands(1.20), 12);  // 0.10 m bands of the full wall
  EXPECT_EQ(mechanism_bands(0.40), 4);
  EXPECT_EQ(mechanism_bands(0.02), 4);   // at least 4
  EXPECT_EQ(mechanism_bands(0.73), 7);
  EXPECT_EQ(mechanism_bands(5.00), 24);  // at most 24
}

TEST(MechanismLateral, RigidTranslationGivesZeroAndUniformStretchGivesEpsilonInEveryBand) {
  const double W = 0.40, H = 1.20;
  World w = face_world(W, H, 30);
  const MechanismOutput mo(fs::temp_directory_path().string(), w);
  ASSERT_EQ(mo.bands().size(), 12u);
  for (const FaceBand& b : mo.bands()) {
    EXPECT_FALSE(b.left.empty());
    EXPECT_EQ(b.left.size(), b.right.size());
  }
  const double c = 3.7e-4, eps = 2.5e-3;
  displace(w, [&](double, double) { return c; });
  for (double e : mo.measure(w).bands) EXPECT_NEAR(e, 0.0, 1e-14) << "rigid translation";

  displace(w, [&](double x, double) { return eps * (x - 0.5 * W); });
  const MechanismState s = mo.measure(w);
  for (double e : s.bands) EXPECT_NEAR(e, eps, 1e-12 * eps) << "uniform stretch";
  EXPECT_NEAR(s.lat_max, eps, 1e-12 * eps);

  // Stretch growing with the height, u_x = ε (x − W/2) y / H: each band sees the mean y of its
  // face particles, whose centres lie within half a boundary piece (H/60) of the band.
  displace(w, [&](double x, double y) { return eps * (x - 0.5 * W) * y / H; });
  const MechanismState g = mo.measure(w);
  for (std::size_t k = 0; k < g.bands.size(); ++k) {
    const FaceBand& b = mo.bands()[k];
    EXPECT_GE(g.bands[k], eps * (b.y0 - H / 60) / H * (1 - 1e-12)) << "band " << k;
    EXPECT_LE(g.bands[k], eps * (b.y1 + H / 60) / H * (1 + 1e-12)) << "band " << k;
    if (k > 0) { EXPECT_GT(g.bands[k], g.bands[k - 1]); }
  }
  EXPECT_EQ(g.lat_max, g.bands.back());
  EXPECT_NEAR(g.lat_max_y, H - 0.5 * H / 12, 1e-15);
}

TEST(MechanismLateral, AssembledWallBandsBoundTheStretchAndTheWholeHeightIsCurveCsvsMeasure) {
  World w = assemble(load_case(case_path("quick/wall-quick.toml")));
  const double W = w.cs.specimen.width, H = w.cs.specimen.height;
  const MechanismOutput mo(fs::temp_directory_path().string(), w);
  ASSERT_EQ(mo.bands().size(), static_cast<std::size_t>(mechanism_bands(H)));
  const double c = -1.1e-4, eps = 1e-3;
  displace(w, [&](double, double) { return c; });
  for (double e : mo.measure(w).bands) EXPECT_NEAR(e, 0.0, 1e-12 * std::abs(c) / W) << "rigid translation";
  // Face particles' centres lie inside [0, W] and within a particle size of their face, so
  // each band sees ε (x̄_R − x̄_L)/W: at most ε, and at least ε (1 − 2 · 2 r_max / W).
  displace(w, [&](double x, double) { return eps * (x - 0.5 * W); });
  const double rmax = std::max(w.cs.specimen.stone_radius_max, w.cs.specimen.mortar_radius_max);
  for (double e : mo.measure(w).bands) {
    EXPECT_LE(e, eps * (1 + 1e-12));
    EXPECT_GE(e, eps * (1 - 4 * rmax / W));
  }
  // One band over the whole height holds every face particle in curve.csv's order: the
  // lateral_strain of curve.csv, bitwise.
  displace(w, [&](double x, double y) { return eps * (x - 0.5 * W) * (1 + std::sin(20 * y)); });
  EXPECT_EQ(band_lateral_strain(w, face_band(w, 0.0, H)), lateral_strain(w));
}

TEST(MechanismLateral, BarLevelColumnMeasuresTheBandAroundTheLevel) {
  // bar-block: one level at 0.03 m of a 0.06 m block, so its ±0.05 m band, clipped to the
  // specimen, is the whole height: curve.csv's lateral strain, bitwise.
  World w = assemble(load_case(case_path("quick/bar-block.toml")));
  ASSERT_TRUE(bars_of(w));
  const MechanismOutput mo(fs::temp_directory_path().string(), w);
  const auto& cols = mo.columns();
  EXPECT_NE(std::find(cols.begin(), cols.end(), "lat_at_level_1"), cols.end());
  EXPECT_EQ(std::find(cols.begin(), cols.end(), "lat_at_level_2"), cols.end());
  const double W = w.cs.specimen.width;
  displace(w, [&](double x, double y) { return 1e-3 * (x - 0.5 * W) * (1 + 30 * y); });
  const MechanismState s = mo.measure(w);
  ASSERT_EQ(s.levels.size(), 1u);
  EXPECT_EQ(s.levels[0], lateral_strain(w));
}

TEST(MechanismJoints, ClassesFollowTheNormalAndTheContactPoint) {
  const double W = 0.6;
  EXPECT_EQ(classify_joint({0, 1}, {0.05, 0.3}, W), JointKind::Bed);   // vertical normal, anywhere
  EXPECT_EQ(classify_joint({0, -1}, {0.30, 0.3}, W), JointKind::Bed);
  EXPECT_EQ(classify_joint({0.6, 0.8}, {0.30, 0.3}, W), JointKind::Bed);  // 37° from vertical
  EXPECT_EQ(classify_joint({std::sqrt(0.5), std::sqrt(0.5)}, {0.3, 0.3}, W), JointKind::Bed);  // 45°: bed
  EXPECT_EQ(classify_joint({1, 0}, {0.32, 0.3}, W), JointKind::Leaf);   // horizontal normal near the centre
  EXPECT_EQ(classify_joint({0.8, 0.6}, {0.21, 0.3}, W), JointKind::Leaf);  // |x − W/2| = 0.09 < 0.1
  EXPECT_EQ(classify_joint({-1, 0}, {0.19, 0.3}, W), JointKind::Face);  // 0.11 from the centre
  EXPECT_EQ(classify_joint({1, 0}, {0.02, 0.3}, W), JointKind::Face);   // near the left face
  EXPECT_EQ(classify_joint({1, 0}, {0.58, 0.3}, W), JointKind::Face);   // near the right face

  // From a contact store: initial centres, contact point at d_A along the line of centres.
  World w;
  w.cs.specimen.width = W;
  w.P.add(0.30, 0.10, 0.01, Material::Mortar, kNone);  // 0
  w.P.add(0.30, 0.12, 0.01, Material::Mortar, kNone);  // 1: above 0
  w.P.add(0.32, 0.10, 0.01, Material::Stone, 0);       // 2: right of 0
  w.P.add(0.02, 0.50, 0.01, Material::Mortar, kNone);  // 3
  w.P.add(0.04, 0.51, 0.01, Material::Mortar, kNone);  // 4: right of 3, slightly up
  w.P.add(0.34, 0.10, 0.01, Material::Stone, 1);       // 5: right of 2
  resize_store(w.C, 4);
  const std::pair<Index, Index> ab[] = {{0, 1}, {0, 2}, {3, 4}, {2, 5}};
  const ContactType ty[] = {ContactType::MM, ContactType::MS, ContactType::MM, ContactType::SS};
  for (std::size_t i = 0; i < 4; ++i) {
    w.C.a[i] = ab[i].first;
    w.C.b[i] = ab[i].second;
    w.C.fa[i] = 0.5;
    w.C.type[i] = ty[i];
  }
  // Positions moved after set-up: the class stays that of the initial geometry.
  w.P.x[1] = 0.5;
  EXPECT_EQ(classify_contact(w, 0), JointKind::Bed);
  EXPECT_EQ(classify_contact(w, 1), JointKind::Leaf);
  EXPECT_EQ(classify_contact(w, 2), JointKind::Face);
  EXPECT_EQ(classify_contact(w, 3), JointKind::StoneStone);
}

TEST(MechanismRun, WallQuickWritesOneRowPerCurveRowWithConsistentCounts) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("pm2d-mech-test-{}-{}", ::getpid(), omp_get_max_threads());
  fs::remove_all(dir);
  Case cs = load_case(case_path("quick/wall-quick.toml"));
  // Fast enough to crack within the run: 1.6 mm in 1600 steps (0.4 % strain).
  cs.loading.rate = 1e-6;
  cs.run.max_steps = 1600;
  cs.output.every_steps = 100;
  cs.output.vtk = false;
  RunOptions opt;
  opt.out_dir = dir.string();
  opt.quiet = true;
  ASSERT_EQ(run_case(cs, opt), kExitCompleted);

  const auto curve = read_csv(dir / "curve.csv");
  const auto mech = read_csv(dir / "mechanism.csv");
  const std::size_t n = curve.at("step").size();
  ASSERT_GT(n, 10u);
  ASSERT_EQ(mech.at("step").size(), n);
  EXPECT_EQ(mech.at("step"), curve.at("step"));
  EXPECT_EQ(mech.at("disp_mm"), curve.at("disp_mm"));
  EXPECT_EQ(mech.at("stress_MPa"), curve.at("stress_MPa"));
  const int nb = mechanism_bands(cs.specimen.height);
  EXPECT_TRUE(mech.count(fmt::format("lat_b{:02d}", nb)));
  EXPECT_FALSE(mech.count(fmt::format("lat_b{:02d}", nb + 1)));
  EXPECT_FALSE(mech.count("lat_at_level_1")) << "no bars";
  for (std::size_t i = 0; i < n; ++i) {
    const double cap = mech.at("cap_fraction")[i];
    EXPECT_GE(cap, 0.0);
    EXPECT_LE(cap, 1.0);
    const double by_kind = mech.at("cracks_bed")[i] + mech.at("cracks_leaf")[i] + mech.at("cracks_face")[i] +
                           mech.at("cracks_ss")[i] + mech.at("cracks_platen")[i];
    EXPECT_EQ(by_kind, curve.at("cracks_tensile")[i] + curve.at("cracks_shear")[i]) << "row " << i;
    double mx = -INFINITY;
    int kmx = 0;
    for (int k = 1; k <= nb; ++k) {
      const double e = mech.at(fmt::format("lat_b{:02d}", k))[i];
      ASSERT_TRUE(std::isfinite(e));
      if (e > mx) { mx = e; kmx = k; }
    }
    EXPECT_EQ(mech.at("lat_max")[i], mx);
    EXPECT_NEAR(mech.at("lat_max_y_m")[i], (kmx - 0.5) * cs.specimen.height / nb, 1e-12);
    for (const char* d : {"damage_bed", "damage_leaf", "damage_face"}) {
      EXPECT_GE(mech.at(d)[i], 0.0) << d;
      EXPECT_LE(mech.at(d)[i], 1.0) << d;
    }
  }
  // A meaningful check: the run cracked joints, and a cracked joint has damage 1.
  const double cracked = mech.at("cracks_bed").back() + mech.at("cracks_leaf").back() + mech.at("cracks_face").back();
  EXPECT_GT(cracked, 0.0);
  EXPECT_GT(mech.at("damage_bed").back() + mech.at("damage_leaf").back() + mech.at("damage_face").back(), 0.0);

  // summary.json: the peak row's values, and an onset ratio in (0, 1].
  const std::string sum = slurp(dir / "summary.json");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(sum, m, std::regex(R"re("mechanism"\s*:\s*\{([^}]*)\})re"))) << sum;
  const std::string obj = m[1];
  auto key = [&](const std::string& k) {
    std::smatch v;
    EXPECT_TRUE(std::regex_search(obj, v, std::regex("\"" + k + "\"\\s*:\\s*([-0-9.eE+]+)"))) << k << " in " << obj;
    return std::strtod(std::string(v[1]).c_str(), nullptr);
  };
  std::size_t ipk = 0;
  const auto& sig = curve.at("stress_MPa");
  for (std::size_t i = 0; i < n; ++i)
    if (sig[i] > sig[ipk]) ipk = i;
  EXPECT_EQ(key("peak_step"), curve.at("step")[ipk]);
  EXPECT_EQ(key("lat_max"), mech.at("lat_max")[ipk]);
  EXPECT_EQ(key("cap_fraction"), mech.at("cap_fraction")[ipk]);
  for (const char* c : {"cracks_bed", "cracks_leaf", "cracks_face", "cracks_ss", "cracks_platen"})
    EXPECT_EQ(key(c), mech.at(c)[ipk]) << c;
  const double onset = key("dilatancy_onset_stress_ratio");
  EXPECT_GT(onset, 0.0);
  EXPECT_LE(onset, 1.0);
  fs::remove_all(dir);
}
