// The bars module; see bars_module.hpp (docs/model.md §4, §1, §5).
//
// Decisions (each marked [choice] where it is made, and in docs/model.md §4):
//  - Levels and plates are numbered from 1 (bottom level = 1) in names and bars.csv.
//  - bond = "none" builds no links whatever bars.K says; K > 0 overrides the factor of
//    "strong" / "weak".
//  - Real nodal masses: the steel of the half elements meeting at a node, ρ A L_e/2 each,
//    with rotary inertia (ρ A L_e/2)(L_e²/12) each — the half element turning about its end
//    node; an end plate adds ρ h_p t_p B (B = plate_bearing_width) and its inertia about
//    the node on its inner face,
//    m (h_p² + t_p²)/12 + m (t_p/2)².
//  - Bars carry no self-weight (gravity acts on particles only; steel is < 1 % of the mass).
//  - A prescribed node DOF (FrameFix) keeps its velocity and takes no damping; the work
//    its support does, −f·v Δt, is tallied per node (external_work) for energy balances.
#include "modules/bars/bars_module.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "core/hash.hpp"
#include "core/spin_barrier.hpp"
#include "io/json.hpp"
#include "io/vtk.hpp"
#include "kernels/integrator.hpp"
#include "scene/bars_checks.hpp"
#include "scene/world.hpp"
#include "solver/monitor.hpp"

namespace pm2d {

namespace {
constexpr Real kPi = 3.14159265358979323846;

/// [choice] see the header: K from the bond kind, or the override.
Real bond_factor(const BarsSection& b) {
  if (b.K > 0) return b.K;
  return b.bond == BondKind::Strong ? 1000.0 : 0.001;
}
}  // namespace

void FrameModule::validate(const Case& cs) {
  if (const std::optional<BarsProblem> p = bars_problem(cs))
    throw InputError(fmt::format("{}: key '{}': {}", cs.source_file, p->key, p->detail));
}

Real FrameModule::plate_bearing_width(const Case& cs, std::size_t level) {
  // [choice] clamp rather than reject n × plate_width > t: the lumped level stands for
  // every plate along the modelled length t, and plates wider than their share of t would
  // overlap their neighbours — together they then cover the whole face, which is exactly
  // t. A thin test slice (t of a few cm with two 0.10 m plates) is therefore valid and
  // bears on its full thickness, as before this key existed.
  const Real n = static_cast<Real>(cs.bars.per_level[level]);
  return std::min<Real>(cs.specimen.thickness, n * cs.bars.plate_width);
}

FrameModule FrameModule::standalone(FrameStore store) {
  FrameModule m;
  m.frame = std::move(store);
  for (const FrameBar& b : m.frame.bars) m.level_heights.push_back(m.frame.nodes.y[b.first_node]);
  const Index nn = m.frame.nodes.size();
  resize_store(m.node_tally, static_cast<std::size_t>(nn));
  for (Index k = 0; k < nn; ++k) {
    m.node_tally.x0[k] = m.frame.nodes.x[k];
    m.node_tally.y0[k] = m.frame.nodes.y[k];
  }
  resize_store(m.element_tally, static_cast<std::size_t>(m.frame.elements.size()));
  m.restore_derived(MassMode::DensityScaling);
  return m;
}

std::unique_ptr<FrameModule> FrameModule::build(const Case& cs, World& w) {
  validate(cs);
  const BarsSection& b = cs.bars;
  if (b.levels.empty()) return nullptr;
  auto m = std::make_unique<FrameModule>();
  const Real W = cs.specimen.width;

  // Bars (docs/model.md §4.1–4.2): one straight bar per level across the full width.
  for (std::size_t k = 0; k < b.levels.size(); ++k) {
    const Index sec = m->frame.add_section(
        make_bar_section(b.E, b.sigma_y, static_cast<Real>(b.per_level[k]), b.diameter));
    frame_build_straight_bar(m->frame, 0.0, W, b.levels[k], sec, b.elements);
    m->level_heights.push_back(b.levels[k]);
  }
  const Index nn = m->frame.nodes.size();
  resize_store(m->node_tally, static_cast<std::size_t>(nn));
  for (Index k = 0; k < nn; ++k) {
    m->node_tally.x0[k] = m->frame.nodes.x[k];
    m->node_tally.y0[k] = m->frame.nodes.y[k];
  }
  resize_store(m->element_tally, static_cast<std::size_t>(m->frame.elements.size()));
  m->batches_ = frame_element_batches(m->frame);

  // Links (§4.3): at most one per particle, in particle order.
  if (b.bond != BondKind::None) {
    const Real K = bond_factor(b);
    const std::vector<Index> elem = select_link_elements(w.P, m->frame, b.hole_diameter);
    const bool per_length = b.link_stiffness == LinkStiffness::PerLength;
    const std::vector<Real> trib = per_length ? link_tributary_lengths(w.P, m->frame, elem) : std::vector<Real>{};
    for (std::size_t i = 0; i < elem.size(); ++i) {
      const Index e = elem[i];
      if (e == kNone) continue;
      const FrameSection& s = m->frame.sections[m->frame.elements.section[e]];
      m->link.add(static_cast<Index>(i), e,
                  per_length ? make_bar_interface_params_per_length(b.grout_modulus, b.grout_poisson, s.d,
                                                                    s.n_bars, b.hole_diameter, trib[i],
                                                                    b.tau_b, w.P.r[i])
                             : make_bar_interface_params(s.E * s.A, s.E * s.I, m->frame.elements.L0[e], K,
                                                         b.tau_b, s.d, s.n_bars, w.P.r[i]));
    }
  }
  m->link.build_node_index(m->frame);

  // End plates (§4.4): a wall per bar end, its inner face through the end node, and a
  // frictional plate contact for every Laguerre boundary piece of that face overlapping the
  // plate's height band, with A_c = overlap × B and h = the centre's distance to the face.
  // B is the level's bearing width out of the plane, plate_bearing_width: the n real plates
  // of the level side by side, never more than the modelled thickness t.
  if (b.plates) {
    for (Index bar = 0; bar < static_cast<Index>(m->frame.bars.size()); ++bar) {
      const FrameBar& fb = m->frame.bars[bar];
      const Real y = m->level_heights[bar];
      const Real B = plate_bearing_width(cs, static_cast<std::size_t>(bar));
      for (std::uint8_t side = 0; side < 2; ++side) {
        const Index node = side == 0 ? fb.first_node : fb.first_node + fb.n_nodes - 1;
        if (w.walls.size() >= 255)
          throw InputError(fmt::format("{}: too many walls for the plates (at most 255)", cs.source_file));
        Wall pl;
        pl.name = fmt::format("plate-L{}-{}", bar + 1, side == 0 ? "left" : "right");
        pl.X = pl.X0 = {m->frame.nodes.x[node], m->frame.nodes.y[node]};
        pl.n0 = side == 0 ? V2{-1.0, 0.0} : V2{1.0, 0.0};
        const Index wall = static_cast<Index>(w.walls.size());
        w.walls.push_back(pl);
        // The steel of the level's plates: the same width B as their bearing.
        const Real mass = b.steel_density * b.plate_height * b.plate_thickness * B;
        const Real inertia = mass * (b.plate_height * b.plate_height + b.plate_thickness * b.plate_thickness) / 12 +
                             mass * 0.25 * b.plate_thickness * b.plate_thickness;
        PlateStore& P = m->plates;
        P.wall.push_back(wall);
        P.node.push_back(node);
        P.bar.push_back(bar);
        P.side.push_back(side);
        P.mass.push_back(mass);
        P.inertia.push_back(inertia);
        P.k_t.push_back(0);
        P.k_r.push_back(0);

        const Side want = side == 0 ? Side::Left : Side::Right;
        const Real lo = y - 0.5 * b.plate_height, hi = y + 0.5 * b.plate_height;
        WallContactStore& C = w.WC;
        for (const BoundaryEdge& e : w.side_edges) {
          if (e.side != want) continue;
          const Real a = std::max(e.s0, lo), c = std::min(e.s1, hi);
          if (!(c > a)) continue;
          const Real xp = w.P.x[e.p], yp = w.P.y[e.p];
          const Real h0 = side == 0 ? xp : W - xp;
          if (!(h0 > 0)) continue;  // a centre on the face has no lever; cannot happen for discs
          const Index i = static_cast<Index>(C.size());
          C.for_each_field([](const char*, auto& col, unsigned) { col.emplace_back(); });
          C.p[i] = e.p;
          C.wall[i] = static_cast<std::uint8_t>(wall);
          C.type[i] = ContactType::Plate;
          C.A[i] = (c - a) * B;
          C.h0[i] = h0;
          C.xc[i] = side == 0 ? 0.0 : W;
          C.yc[i] = yp;
          ++w.stats.contacts_by_type[static_cast<int>(ContactType::Plate)];
        }
      }
    }
  }
  return m;
}

void FrameModule::add_stiffness_bounds(World& w) {
  frame_compute_stiffness_bounds(frame);  // elements (§4.5), resets the node bounds
  // The link cap (§4.3) needs the particles' own bounds, which Solver::setup has summed just
  // before: so it is applied here, once per run (a resumed run reads the capped springs).
  if (w.cs.bars.link_cap > 0) link_cap_stiffness(link, w.P, w.cs.bars.link_cap);
  link_add_stiffness_bounds(link, frame, w.P);
  // Plates: each plate contact's bound joins the node, translation 2(k_n + k_s) (§2.6),
  // rotation about the node as Solver::setup does for walls, Σ 2(k_n r_t² + k_s r_n²).
  const ContactMaterial& mat = w.cs.material(ContactType::Plate);
  std::vector<Index> plate_of(w.walls.size(), kNone);
  for (Index k = 0; k < plates.size(); ++k) {
    plate_of[plates.wall[k]] = k;
    plates.k_t[k] = plates.k_r[k] = 0;
  }
  const WallContactStore& C = w.WC;
  for (std::size_t i = 0; i < C.size(); ++i) {
    const Index k = C.wall[i] < plate_of.size() ? plate_of[C.wall[i]] : kNone;
    if (k == kNone) continue;
    const Real kn = mat.E_bar * C.A[i] / C.h0[i], ks = mat.alpha * kn;
    const Wall& W = w.walls[plates.wall[k]];
    const V2 r = V2{w.P.x[C.p[i]], w.P.y[C.p[i]]} - W.X;
    const V2 nn = W.normal();
    const Real rt = dot(r, perp(nn)), rn = dot(r, nn);
    plates.k_t[k] += 2 * (kn + ks);
    plates.k_r[k] += 2 * (kn * rt * rt + ks * rn * rn);
  }
  for (Index k = 0; k < plates.size(); ++k) {
    frame.nodes.k_t[plates.node[k]] += plates.k_t[k];
    frame.nodes.k_r[plates.node[k]] += plates.k_r[k];
  }
}

void FrameModule::set_masses(const World& w, double dt, double safety, MassMode mode) {
  mass_mode_ = mode;
  FrameNodes& n = frame.nodes;
  FrameNodeTally& T = node_tally;
  if (mode == MassMode::DensityScaling) {
    for (Index k = 0; k < n.size(); ++k) {
      T.m[k] = integ::scaled_mass(n.k_t[k], dt, safety);
      T.I[k] = integ::scaled_mass(n.k_r[k], dt, safety);
    }
  } else {
    const Real rho = w.cs.bars.steel_density;
    std::fill(T.m.begin(), T.m.end(), 0.0);
    std::fill(T.I.begin(), T.I.end(), 0.0);
    for (Index e = 0; e < frame.elements.size(); ++e) {
      const Real L = frame.elements.L0[e];
      const Real mh = rho * frame.sections[frame.elements.section[e]].A * 0.5 * L;  // half element
      for (const Index k : {frame.elements.ni[e], frame.elements.nj[e]}) {
        T.m[k] += mh;
        T.I[k] += mh * L * L / 12;
      }
    }
    for (Index k = 0; k < plates.size(); ++k) {
      T.m[plates.node[k]] += plates.mass[k];
      T.I[plates.node[k]] += plates.inertia[k];
    }
  }
  for (Index k = 0; k < n.size(); ++k) {
    n.inv_m[k] = T.m[k] > 0 ? 1 / T.m[k] : 0;
    n.inv_I[k] = T.I[k] > 0 ? 1 / T.I[k] : 0;
  }
}

double FrameModule::critical_dt(std::string* who) const {
  const FrameNodes& n = frame.nodes;
  double best = INFINITY;
  Index worst = kNone;
  bool rot = false;
  for (Index k = 0; k < n.size(); ++k) {
    const double a = integ::critical_dt(node_tally.m[k], n.k_t[k]);
    const double r = integ::critical_dt(node_tally.I[k], n.k_r[k]);
    if (a < best) best = a, worst = k, rot = false;
    if (r < best) best = r, worst = k, rot = true;
  }
  if (who && worst != kNone) {
    Index bar = 0;
    for (Index b = 0; b < static_cast<Index>(frame.bars.size()); ++b)
      if (worst >= frame.bars[b].first_node) bar = b;
    *who = fmt::format("frame node {} ({} of bar level {} at {} m, mass {:g} kg, stiffness bound {:g})",
                       worst, rot ? "rotation" : "translation", bar + 1, level_heights[bar],
                       rot ? node_tally.I[worst] : node_tally.m[worst],
                       rot ? n.k_r[worst] : n.k_t[worst]);
  }
  return best;
}

void FrameModule::sync_plates(World& w) {
  const FrameNodes& n = frame.nodes;
  for (Index k = 0; k < plates.size(); ++k) {
    Wall& W = w.walls[plates.wall[k]];
    const Index q = plates.node[k];
    W.X = {n.x[q], n.y[q]};
    W.v = {n.vx[q], n.vy[q]};
    W.w = n.w[q];
    W.phi = n.th[q];  // the plate turns with the node (rigid tie, §4.4)
  }
}

void FrameModule::element_step(Index e) {
  FrameElementHistory& h = frame.elements.hist[e];
  const FrameElementHistory old = h;
  frame_element_accumulate(frame, e);
  // Plastic work with the end-of-step forces (backward Euler, exact for the perfectly
  // plastic plateau, where the force is constant while the plastic strain grows).
  element_tally.plastic_work[e] +=
      h.N * (h.e_p - old.e_p) + h.M_i * (h.thp_i - old.thp_i) + h.M_j * (h.thp_j - old.thp_j);
}

void FrameModule::forces_omp(World& w) {
  const Index nl = link.size(), nn = frame.nodes.size();
  const Real dt = w.dt;
#pragma omp for schedule(static) nowait
  for (Index l = 0; l < nl; ++l) link_step(link, frame, w.P, dt, l);
  team_barrier();
#pragma omp for schedule(static) nowait
  for (Index k = 0; k < nn; ++k) link_gather_node(link, frame, k);
  team_barrier();
  for (const std::vector<Index>* batch : {&batches_.even, &batches_.odd}) {
    const Index ne = static_cast<Index>(batch->size());
    const Index* ids = batch->data();
#pragma omp for schedule(static) nowait
    for (Index q = 0; q < ne; ++q) element_step(ids[q]);
    team_barrier();
  }
}

void FrameModule::plate_reactions(World& w) {
  FrameNodes& n = frame.nodes;
  for (Index k = 0; k < plates.size(); ++k) {
    const Wall& W = w.walls[plates.wall[k]];
    const Index q = plates.node[k];
    // Wall::M is about W.X, which is the node's position (sync_plates): no transfer term.
    n.fx[q] += W.F.x;
    n.fy[q] += W.F.y;
    n.mz[q] += W.M;
  }
}

void FrameModule::integrate_omp(World& w, double damping, double dt) {
  FrameNodes& n = frame.nodes;
  FrameNodeTally& T = node_tally;
  const Index nn = n.size();
#pragma omp for schedule(static) nowait
  for (Index k = 0; k < nn; ++k) {
    const std::uint8_t fx = n.fix[k];
    const bool fu = fx & kFixU, fv = fx & kFixV, ft = fx & kFixTheta;
    // Prescribed DOFs: inv_m = 0 keeps the velocity; α = 0 so no damping is tallied.
    Real pw = integ::damped_dof(n.x[k], n.vx[k], n.fx[k], fu ? 0 : n.inv_m[k], fu ? 0 : damping, dt);
    pw += integ::damped_dof(n.y[k], n.vy[k], n.fy[k], fv ? 0 : n.inv_m[k], fv ? 0 : damping, dt);
    pw += integ::damped_dof(n.th[k], n.w[k], n.mz[k], ft ? 0 : n.inv_I[k], ft ? 0 : damping, dt);
    T.e_damp[k] -= pw * dt;
    if (fx) {
      // The support holds the node against the model's force f: it exerts −f and moves
      // with the prescribed velocity.
      Real p = 0;
      if (fu) p -= n.fx[k] * n.vx[k];
      if (fv) p -= n.fy[k] * n.vy[k];
      if (ft) p -= n.mz[k] * n.w[k];
      T.e_ext[k] += p * dt;
    }
  }
  team_barrier();
#pragma omp single nowait
  sync_plates(w);
  team_barrier();
}

std::vector<BarProfileRow> FrameModule::bar_profile() const {
  std::vector<BarProfileRow> rows;
  rows.reserve(static_cast<std::size_t>(frame.elements.size()));
  const FrameElements& el = frame.elements;
  const FrameNodes& n = frame.nodes;
  for (std::size_t b = 0; b < frame.bars.size(); ++b) {
    const FrameBar& fb = frame.bars[b];
    for (Index k = 0; k < fb.n_elements; ++k) {
      const Index e = fb.first_element + k;
      const FrameSection& s = frame.sections[el.section[e]];
      const FrameElementHistory& h = el.hist[e];
      const Real M = 0.5 * (h.M_j - h.M_i);     // mid-element, as the VTK moment
      const Real W_el = s.I / (0.5 * s.d);      // n π d³/32 for the lumped section
      rows.push_back({static_cast<int>(b) + 1, static_cast<int>(k) + 1, 0.5 * (n.x[el.ni[e]] + n.x[el.nj[e]]),
                      h.N * 1e-3, M * 1e-3, h.N / s.A * 1e-6,
                      (std::fabs(h.N) / s.A + std::fabs(M) / W_el) * 1e-6});
    }
  }
  return rows;
}

std::vector<BarRow> FrameModule::bar_rows(const World& w) const {
  std::vector<BarRow> rows;
  const std::vector<BarProfileRow> prof = bar_profile();
  // The vertical load σ_v W t is the top platen's reaction (Solver::stress × W t).
  const Real load = top_platen_load(w.walls);
  for (std::size_t b = 0; b < frame.bars.size(); ++b) {
    const FrameBar& fb = frame.bars[b];
    const Index e = fb.first_element + fb.n_elements / 2;  // mid-span (10 of 20)
    const FrameSection& s = frame.sections[frame.elements.section[e]];
    const Real N = frame.elements.hist[e].N;
    BarRow r{static_cast<int>(b) + 1, level_heights[b], N / s.A * 1e-6};
    for (Index k = 0; k < fb.n_elements; ++k) {
      const BarProfileRow& p = prof[static_cast<std::size_t>(fb.first_element + k)];
      r.max_axial_stress_MPa = std::max(r.max_axial_stress_MPa, std::fabs(p.axial_stress_MPa));
      r.max_fibre_stress_MPa = std::max(r.max_fibre_stress_MPa, p.extreme_fibre_stress_MPa);
    }
    r.sum_N_over_load = load != 0 ? N / load : 0.0;
    rows.push_back(r);
  }
  return rows;
}

std::size_t FrameModule::links() const { return static_cast<std::size_t>(link.size()); }

double FrameModule::kinetic_energy() const {
  const FrameNodes& n = frame.nodes;
  double e = 0;
  for (Index k = 0; k < n.size(); ++k)
    e += 0.5 * (node_tally.m[k] * (n.vx[k] * n.vx[k] + n.vy[k] * n.vy[k]) +
                node_tally.I[k] * n.w[k] * n.w[k]);
  return e;
}

double FrameModule::strain_energy() const {
  double u = 0;
  const FrameElements& el = frame.elements;
  for (Index e = 0; e < el.size(); ++e) {
    const FrameSection& s = frame.sections[el.section[e]];
    const FrameElementHistory& h = el.hist[e];
    const Real L0 = el.L0[e];
    // Axial ½N²L0/EA; bending ½ Mᵀ K⁻¹ M with K = (2EI/L0)[[2,1],[1,2]]:
    // (M_i² − M_i M_j + M_j²) / (3 · 2EI/L0).
    u += 0.5 * h.N * h.N * L0 / (s.E * s.A);
    u += (h.M_i * h.M_i - h.M_i * h.M_j + h.M_j * h.M_j) / (3 * 2 * s.E * s.I / L0);
  }
  for (Index l = 0; l < link.size(); ++l) u += link_strain_energy(link, l);
  return u;
}

double FrameModule::damping_work() const {
  double e = 0;
  for (const Real x : node_tally.e_damp) e += x;
  return e;
}

double FrameModule::dissipated() const {
  double e = 0;
  for (const Real x : element_tally.plastic_work) e += x;
  for (const Real x : link.slip_work) e += x;
  return e;
}

double FrameModule::external_work() const {
  double e = 0;
  for (const Real x : node_tally.e_ext) e += x;
  return e;
}

void FrameModule::vtk(const World& w, const std::string& dir, const std::string& tag,
                      std::vector<VtkFile>& files) const {
  const FrameNodes& n = frame.nodes;
  const FrameElements& el = frame.elements;
  {
    const std::size_t ne = static_cast<std::size_t>(el.size());
    std::vector<std::int32_t> conn(2 * ne);
    std::vector<double> stress(ne), moment(ne), normal(ne);
    for (std::size_t e = 0; e < ne; ++e) {
      conn[2 * e] = el.ni[e];
      conn[2 * e + 1] = el.nj[e];
      const FrameElementHistory& h = el.hist[e];
      stress[e] = h.N / frame.sections[el.section[e]].A;  // Pa
      // Bending moment at mid-element: with the end moments counter-clockwise on the
      // element, uniform curvature κ gives M_i = −EIκ, M_j = +EIκ, so (M_j − M_i)/2 = EIκ.
      moment[e] = 0.5 * (h.M_j - h.M_i);
      normal[e] = h.N;
    }
    std::vector<double> ux(n.x.size()), uy(n.x.size());
    for (std::size_t k = 0; k < n.x.size(); ++k) {
      ux[k] = n.x[k] - node_tally.x0[k];
      uy[k] = n.y[k] - node_tally.y0[k];
    }
    const std::string name = fmt::format("bars_{}.vtu", tag);
    write_vtu_lines(dir + "/" + name, n.x.size(), n.x.data(), n.y.data(), ne, conn.data(),
                    {VtkField::scalar("axial_stress", stress.data()),
                     VtkField::scalar("axial_force", normal.data()),
                     VtkField::scalar("moment", moment.data())},
                    {VtkField::vector2("displacement", ux.data(), uy.data()),
                     VtkField::scalar("theta", n.th.data())});
    files.push_back({"bars", name});
  }
  if (plates.size() > 0) {
    // Each plate's inner face as a segment of the plate height, turned with its node.
    const std::size_t np = static_cast<std::size_t>(plates.size());
    std::vector<double> px(2 * np), py(2 * np), fx(np), fy(np), mz(np);
    std::vector<std::int32_t> conn(2 * np);
    for (std::size_t k = 0; k < np; ++k) {
      const Index q = plates.node[k];
      const Real c = std::cos(n.th[q]), s = std::sin(n.th[q]);
      const Real hh = 0.5 * w.cs.bars.plate_height;
      // Face direction: the reference vertical (0, 1) turned by the node rotation.
      px[2 * k] = n.x[q] + hh * s;
      py[2 * k] = n.y[q] - hh * c;
      px[2 * k + 1] = n.x[q] - hh * s;
      py[2 * k + 1] = n.y[q] + hh * c;
      conn[2 * k] = static_cast<std::int32_t>(2 * k);
      conn[2 * k + 1] = static_cast<std::int32_t>(2 * k + 1);
      const Wall& W = w.walls[plates.wall[k]];  // reaction on the plate, this step
      fx[k] = W.F.x;
      fy[k] = W.F.y;
      mz[k] = W.M;
    }
    const std::string name = fmt::format("plates_{}.vtu", tag);
    write_vtu_lines(dir + "/" + name, 2 * np, px.data(), py.data(), np, conn.data(),
                    {VtkField::vector2("force", fx.data(), fy.data()),
                     VtkField::scalar("moment", mz.data())});
    files.push_back({"plates", name});
  }
}

void FrameModule::hash(Hasher& h) const {
  // The field tables are non-const only because they hand out mutable columns; nothing is
  // written here.
  auto& self = const_cast<FrameModule&>(*this);
  auto cols = [&h](const char*, const auto& col, unsigned flags) {
    if (flags & kHash) h.column(col);
  };
  self.frame.nodes.for_each_field(cols);
  self.frame.elements.for_each_field(cols);
  self.link.for_each_field(cols);
}

std::string FrameModule::non_finite() const {
  const FrameNodes& n = frame.nodes;
  for (Index k = 0; k < n.size(); ++k)
    if (!std::isfinite(n.x[k]) || !std::isfinite(n.y[k]) || !std::isfinite(n.th[k]) ||
        !std::isfinite(n.vx[k]) || !std::isfinite(n.vy[k]) || !std::isfinite(n.w[k]))
      return fmt::format("frame node {} (x = {:g}, y = {:g})", k, n.x[k], n.y[k]);
  for (Index e = 0; e < frame.elements.size(); ++e) {
    const FrameElementHistory& h = frame.elements.hist[e];
    if (!std::isfinite(h.N) || !std::isfinite(h.M_i) || !std::isfinite(h.M_j))
      return fmt::format("frame element {} (nodes {}–{})", e, frame.elements.ni[e], frame.elements.nj[e]);
  }
  for (Index l = 0; l < link.size(); ++l) {
    const BarInterfaceHistory& h = link.hist[l];
    if (!std::isfinite(h.F_a) || !std::isfinite(h.F_t) || !std::isfinite(h.M))
      return fmt::format("bar link {} (particle {}, element {})", l, link.p[l], link.e[l]);
  }
  return "";
}

void FrameModule::restore_derived(MassMode mode) {
  batches_ = frame_element_batches(frame);
  link.build_node_index(frame);
  mass_mode_ = mode;
}

void FrameModule::add_energy(Monitor& m) const {
  m.kinetic += kinetic_energy();
  m.strain += strain_energy();
  m.damping += damping_work();
  m.dissipated += dissipated();
}

void FrameModule::summary(const World& w, JsonObject& j) const {
  j.set("bar_links", links());
  // The links' effective K = k_a / (EA/L_e) (element-stiffness links): the nominal K, or
  // less where bars.link_cap scaled a link down (§4.3).
  if (link.size() == 0 || w.cs.bars.link_stiffness != LinkStiffness::Element) return;
  std::vector<Real> K(static_cast<std::size_t>(link.size()));
  for (Index l = 0; l < link.size(); ++l) {
    const Index e = link.e[l];
    const FrameSection& s = frame.sections[frame.elements.section[e]];
    K[static_cast<std::size_t>(l)] = link.prm[l].k_a * frame.elements.L0[e] / (s.E * s.A);
  }
  std::sort(K.begin(), K.end());
  const Real nominal = bond_factor(w.cs.bars);
  const auto capped = std::count_if(K.begin(), K.end(), [&](Real k) { return k < nominal * (1 - 1e-9); });
  JsonObject o;
  o.set("nominal", nominal);
  o.set("min", K.front());
  o.set("median", K[K.size() / 2]);
  o.set("max", K.back());
  o.set("capped_links", static_cast<std::size_t>(capped));
  j.set("link_K", o);
}

std::vector<std::string> FrameModule::parts() const {
  std::vector<std::string> m;
  m.push_back(fmt::format("frame({} bars, {} elements)", frame.bars.size(), frame.elements.size()));
  if (link.size() > 0) m.push_back(fmt::format("links({})", link.size()));
  if (plates.size() > 0) m.push_back(fmt::format("plates({})", plates.size()));
  return m;
}

}  // namespace pm2d
