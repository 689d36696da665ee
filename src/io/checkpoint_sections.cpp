// The sections of a checkpoint, one writer/reader pair per module (registry: the table at
// the end). Readers check what the crc cannot: that indices point inside their stores and
// that batches tile their store, so a file from a buggy writer is rejected, not run.
#include "io/checkpoint_sections.hpp"

#include <fmt/format.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "contacts/colouring.hpp"
#include "frame/frame_module.hpp"
#include "interface/links.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"

namespace pm2d {
namespace {

// --- case: the resolved case as text (what case.resolved.toml holds) ---------------------

void write_case(World& w, const RunState&, ByteWriter& out) {
  out.str(resolved_toml(w.cs));
  out.str(w.cs.source_file);
  out.str(w.cs.run.name);  // load_case would default an empty name to the file stem
}

void read_case(World& w, RunState&, ByteReader& in) {
  const std::string text = in.str(), source = in.str(), name = in.str();
  // load_case reads files only: go through a private temporary file (outside the run folder).
  std::string tmpl = (std::filesystem::temp_directory_path() / "pm2d-case-XXXXXX.toml").string();
  const int fd = ::mkstemps(tmpl.data(), 5);
  if (fd < 0) in.fail("cannot create a temporary file to parse the case");
  ::close(fd);
  try {
    write_file_atomic(tmpl, text);
    w.cs = load_case(tmpl);
  } catch (const std::exception& e) {
    std::filesystem::remove(tmpl);
    in.fail(fmt::format("the stored case does not load: {}", e.what()));
  }
  std::filesystem::remove(tmpl);
  w.cs.source_file = source;
  w.cs.run.name = name;
}

// --- run: step counter, Δt, clocks, completion ------------------------------------------

void write_run(World& w, const RunState& st, ByteWriter& out) {
  out.put<std::uint64_t>(w.step);
  out.put<double>(w.dt);
  out.put<double>(st.wall_seconds);
  out.put<double>(st.step_seconds);
  out.put<std::uint8_t>(st.completed ? 1 : 0);
}

void read_run(World& w, RunState& st, ByteReader& in) {
  w.step = in.get<std::uint64_t>();
  w.dt = in.get<double>();
  st.wall_seconds = in.get<double>();
  st.step_seconds = in.get<double>();
  const auto c = in.get<std::uint8_t>();
  if (c > 1) in.fail("invalid completion flag");
  st.completed = c == 1;
}

// --- assembly: statistics, module list, face particle lists ----------------------------

void write_assembly(World& w, const RunState&, ByteWriter& out) {
  static_assert(std::is_trivially_copyable_v<AssemblyStats>);
  out.put<std::uint32_t>(sizeof(AssemblyStats));
  out.put(w.stats);
  out.put<std::uint64_t>(w.modules.size());
  for (const std::string& m : w.modules) out.str(m);
  out.vec(w.face_left);
  out.vec(w.face_right);
  out.put<std::uint64_t>(w.side_edges.size());
  for (const BoundaryEdge& e : w.side_edges) {  // field by field: BoundaryEdge has padding
    out.put(e.p); out.put(e.side); out.put(e.s0); out.put(e.s1);
  }
  out.put<std::uint64_t>(w.stones.size());
  for (const auto& poly : w.stones) out.vec(poly);
}

void read_assembly(World& w, RunState&, ByteReader& in) {
  if (in.get<std::uint32_t>() != sizeof(AssemblyStats)) in.fail("assembly statistics of another layout");
  w.stats = in.get<AssemblyStats>();
  const std::uint64_t n = in.count(8);
  for (std::uint64_t i = 0; i < n; ++i) w.modules.push_back(in.str());
  w.face_left = in.vec<Index>();
  w.face_right = in.vec<Index>();
  w.side_edges.resize(in.count(21));
  for (BoundaryEdge& e : w.side_edges) {
    e.p = in.get<Index>(); e.side = in.get<Side>(); e.s0 = in.get<double>(); e.s1 = in.get<double>();
    if (static_cast<std::uint8_t>(e.side) > static_cast<std::uint8_t>(Side::Left)) in.fail("side edge of an invalid side");
  }
  w.stones.resize(in.count(8));
  for (auto& poly : w.stones) poly = in.vec<V2>();
}

// --- batches (shared by the contact stores) ----------------------------------------------

void write_batches(const std::vector<Batch>& b, ByteWriter& out) {
  out.put<std::uint64_t>(b.size());
  for (const Batch& x : b) {  // field by field: Batch has padding bytes
    out.put(x.begin);
    out.put(x.end);
    out.put(x.key);
    out.put(x.colour);
  }
}

/// The batches of a contact store whose items have the contact types TYPE and the bodies
/// A, B (kNone: none). Besides tiling the store, a batch's key must be the type of each of
/// its items (it selects the law, an index into the law table), and no two items of a
/// parallel batch may share a body (the force loop would race).
std::vector<Batch> read_batches(ByteReader& in, std::span<const ContactType> type, std::span<const Index> a,
                                std::span<const Index> b, Index bodies) {
  std::vector<Batch> bt(in.count(11));
  Index next = 0;
  for (Batch& x : bt) {
    x.begin = in.get<Index>();
    x.end = in.get<Index>();
    x.key = in.get<std::uint8_t>();
    x.colour = in.get<std::int16_t>();
    if (x.begin != next || x.end < x.begin) in.fail("batches do not tile the store");
    next = x.end;
  }
  if (static_cast<std::size_t>(next) != type.size()) in.fail("batches do not cover the store");
  for (std::size_t k = 0; k < bt.size(); ++k) {
    if (bt[k].key >= kContactTypes) in.fail(fmt::format("batch {} has an invalid law key {}", k, bt[k].key));
    for (Index i = bt[k].begin; i < bt[k].end; ++i)
      if (static_cast<std::uint8_t>(type[i]) != bt[k].key)
        in.fail(fmt::format("item {} of type {} lies in batch {} of key {}", i, static_cast<int>(type[i]), k,
                            bt[k].key));
  }
  const int conflict = find_batch_conflict(a, b, bt, bodies);
  if (conflict >= 0) in.fail(fmt::format("two items of batch {} share a particle", conflict));
  return bt;
}

/// Contact types are indices into the law table: each must be one of ALLOWED.
void check_types(ByteReader& in, std::span<const ContactType> type, std::initializer_list<ContactType> allowed,
                 const char* store) {
  for (std::size_t i = 0; i < type.size(); ++i)
    if (std::find(allowed.begin(), allowed.end(), type[i]) == allowed.end())
      in.fail(fmt::format("{} {} has invalid contact type {}", store, i, static_cast<int>(type[i])));
}

template <class V>
void check_indices(ByteReader& in, const V& col, std::size_t n, const char* what) {
  for (const auto i : col)
    if (i < 0 || static_cast<std::size_t>(i) >= n) in.fail(fmt::format("{} index {} out of range [0, {})", what, i, n));
}

// --- particles, contacts, walls, wall contacts -----------------------------------------

void write_particles(World& w, const RunState&, ByteWriter& out) { write_columns(w.P, out); }
void read_particles(World& w, RunState&, ByteReader& in) {
  read_columns(w.P, in);
  for (std::size_t i = 0; i < w.P.size(); ++i)
    if (w.P.material[i] != Material::Stone && w.P.material[i] != Material::Mortar)
      in.fail(fmt::format("particle {} has invalid material {}", i, static_cast<int>(w.P.material[i])));
  // The face lists of the assembly section (read before the particles) index them.
  check_indices(in, w.face_left, w.P.size(), "left face particle");
  check_indices(in, w.face_right, w.P.size(), "right face particle");
  for (const BoundaryEdge& e : w.side_edges)
    if (e.p < 0 || static_cast<std::size_t>(e.p) >= w.P.size())
      in.fail(fmt::format("side edge particle index {} out of range [0, {})", e.p, w.P.size()));
}

void write_contacts(World& w, const RunState&, ByteWriter& out) {
  write_columns(w.C, out);
  write_batches(w.C.batches, out);
}
void read_contacts(World& w, RunState&, ByteReader& in) {
  read_columns(w.C, in);
  check_indices(in, w.C.a, w.P.size(), "particle");
  check_indices(in, w.C.b, w.P.size(), "particle");
  check_types(in, w.C.type, {ContactType::SS, ContactType::MS, ContactType::MM}, "contact");
  w.C.batches = read_batches(in, w.C.type, w.C.a, w.C.b, static_cast<Index>(w.P.size()));
}

// Wall is not a field-table store: its members are listed here by hand.
// tests/system/test_checkpoint.cpp (LayoutGuards) fails when sizeof(Wall) changes, so a new
// member is not silently lost from the restart state.

void write_walls(World& w, const RunState&, ByteWriter& out) {
  out.put<std::uint64_t>(w.walls.size());
  for (const Wall& W : w.walls) {
    out.str(W.name);
    out.put(W.X); out.put(W.X0); out.put(W.n0); out.put(W.phi); out.put(W.v); out.put(W.w);
    out.put<std::uint8_t>(W.moves); out.put<std::uint8_t>(W.rot_free);
    out.put(W.k_th); out.put(W.I); out.put(W.inv_I); out.put(W.F); out.put(W.M); out.put(W.work);
  }
}
void read_walls(World& w, RunState&, ByteReader& in) {
  w.walls.resize(in.count(100));
  for (Wall& W : w.walls) {
    W.name = in.str();
    W.X = in.get<V2>(); W.X0 = in.get<V2>(); W.n0 = in.get<V2>(); W.phi = in.get<Real>();
    W.v = in.get<V2>(); W.w = in.get<Real>();
    W.moves = in.get<std::uint8_t>() != 0; W.rot_free = in.get<std::uint8_t>() != 0;
    W.k_th = in.get<Real>(); W.I = in.get<Real>(); W.inv_I = in.get<Real>();
    W.F = in.get<V2>(); W.M = in.get<Real>(); W.work = in.get<Real>();
  }
}

void write_wall_contacts(World& w, const RunState&, ByteWriter& out) {
  write_columns(w.WC, out);
  write_batches(w.WC.batches, out);
}
void read_wall_contacts(World& w, RunState&, ByteReader& in) {
  read_columns(w.WC, in);
  check_indices(in, w.WC.p, w.P.size(), "particle");
  for (const auto k : w.WC.wall)
    if (k >= w.walls.size()) in.fail(fmt::format("wall index {} out of range [0, {})", k, w.walls.size()));
  check_types(in, w.WC.type, {ContactType::Platen, ContactType::Plate}, "wall contact");
  const std::vector<Index> none(w.WC.size(), kNone);
  w.WC.batches = read_batches(in, w.WC.type, w.WC.p, none, static_cast<Index>(w.P.size()));
}

// --- frame module: bars, nodes, elements ("frame"), bar–particle links, end plates -------
//
// The module (src/frame/frame_module.hpp) is built from the case at assembly; a World of a
// case without bars has none and its checkpoint has none of these sections. Its topology and
// reference geometry are stored with its state and checked against what the stored case
// builds — bar levels, nodes and elements per bar, sections, the link selection of docs/model.md
// §4.3, the plates — so a file that does not match its case is rejected with what differs,
// not run. What is derived from the stores (element batches, the link node index) is rebuilt
// (FrameModule::restore_derived), not stored. PlateStore, LinkStore, FrameNodes/Elements
// and the tallies are field-table stores; FrameBar and FrameSection are plain numbers
// stored whole (the static_asserts catch a new member); level_heights is listed by hand.

bool has_frame(const World& w) { return static_cast<bool>(w.frame) || !w.cs.bars.levels.empty(); }

FrameModule& frame_of(World& w) {
  if (!w.frame)
    throw std::logic_error("checkpoint: the case has bars but the World has no frame module");
  return *w.frame;
}

static_assert(std::is_trivially_copyable_v<FrameBar> && sizeof(FrameBar) == 4 * sizeof(Index),
              "FrameBar changed: it is stored whole by write_frame");
static_assert(std::is_trivially_copyable_v<FrameSection> && sizeof(FrameSection) == 7 * sizeof(Real),
              "FrameSection changed: it is stored whole by write_frame");

void write_frame(World& w, const RunState&, ByteWriter& out) {
  FrameModule& m = frame_of(w);
  out.vec(m.level_heights);
  out.vec(m.frame.bars);
  out.vec(m.frame.sections);
  write_columns(m.frame.nodes, out);
  write_columns(m.node_tally, out);
  write_columns(m.frame.elements, out);
  write_columns(m.element_tally, out);
}

void read_frame(World& w, RunState&, ByteReader& in) {
  const BarsSection& b = w.cs.bars;
  if (b.levels.empty())
    in.fail("the checkpoint holds a frame module (bars), but its case has no bars (bars.levels is empty)");
  auto m = std::make_unique<FrameModule>();
  m->level_heights = in.vec<double>();
  m->frame.bars = in.vec<FrameBar>();
  m->frame.sections = in.vec<FrameSection>();
  read_columns(m->frame.nodes, in);
  read_columns(m->node_tally, in);
  read_columns(m->frame.elements, in);
  read_columns(m->element_tally, in);

  // What the case builds (FrameModule::build): one straight bar of bars.elements elements
  // per level, nodes and elements numbered bar after bar, section k for level k.
  const std::size_t levels = b.levels.size();
  const auto& bars = m->frame.bars;
  if (bars.size() != levels || m->level_heights.size() != levels || m->frame.sections.size() != levels)
    in.fail(fmt::format("{} bar levels ({} heights, {} sections), the case has {} (bars.levels)", bars.size(),
                        m->level_heights.size(), m->frame.sections.size(), levels));
  Index nodes = 0, elements = 0;
  for (std::size_t k = 0; k < levels; ++k) {
    if (m->level_heights[k] != b.levels[k])
      in.fail(fmt::format("bar level {} is at {} m, the case puts it at {} m (bars.levels)", k + 1,
                          m->level_heights[k], b.levels[k]));
    const FrameBar& fb = bars[k];
    if (fb.n_elements != b.elements || fb.n_nodes != b.elements + 1)
      in.fail(fmt::format("bar level {} has {} elements and {} nodes, the case has {} elements per bar "
                          "(bars.elements)", k + 1, fb.n_elements, fb.n_nodes, b.elements));
    if (fb.first_node != nodes || fb.first_element != elements)
      in.fail(fmt::format("bar level {} starts at node {} and element {}, expected {} and {}", k + 1,
                          fb.first_node, fb.first_element, nodes, elements));
    const FrameSection want = make_bar_section(b.E, b.sigma_y, static_cast<Real>(b.per_level[k]), b.diameter);
    if (std::memcmp(&want, &m->frame.sections[k], sizeof want) != 0)
      in.fail(fmt::format("the section of bar level {} differs from the case's (bars.E, bars.sigma_y, "
                          "bars.per_level, bars.diameter)", k + 1));
    nodes += fb.n_nodes;
    elements += fb.n_elements;
  }
  const FrameNodes& n = m->frame.nodes;
  const FrameElements& el = m->frame.elements;
  if (n.size() != nodes)
    in.fail(fmt::format("{} frame nodes, the case's bars have {}", n.size(), nodes));
  if (el.size() != elements)
    in.fail(fmt::format("{} frame elements, the case's bars have {}", el.size(), elements));
  if (m->node_tally.m.size() != static_cast<std::size_t>(nodes))
    in.fail(fmt::format("{} node tally rows for {} nodes", m->node_tally.m.size(), nodes));
  if (m->element_tally.plastic_work.size() != static_cast<std::size_t>(elements))
    in.fail(fmt::format("{} element tally rows for {} elements", m->element_tally.plastic_work.size(), elements));
  for (std::size_t k = 0; k < levels; ++k)
    for (Index j = 0; j < bars[k].n_elements; ++j) {
      const Index e = bars[k].first_element + j, a = bars[k].first_node + j;
      if (el.ni[e] != a || el.nj[e] != a + 1 || el.section[e] != static_cast<Index>(k))
        in.fail(fmt::format("element {} joins nodes {}–{} with section {}, the case's bar joins {}–{} with "
                            "section {}", e, el.ni[e], el.nj[e], el.section[e], a, a + 1, k));
    }
  for (Index k = 0; k < n.size(); ++k)
    if (n.fix[k] > kFixAll) in.fail(fmt::format("node {} has invalid fixity bits {}", k, n.fix[k]));
  m->restore_derived(w.cs.solver.mass);
  w.frame = std::move(m);
}

void write_links(World& w, const RunState&, ByteWriter& out) { write_columns(frame_of(w).link, out); }

void read_links(World& w, RunState&, ByteReader& in) {
  if (!w.frame) in.fail("bar links without the frame section before them");
  FrameModule& m = *w.frame;
  LinkStore L;
  read_columns(L, in);
  check_indices(in, L.p, w.P.size(), "particle");
  check_indices(in, L.e, static_cast<std::size_t>(m.frame.elements.size()), "frame element");
  // The links the case selects (docs/model.md §4.3), from the initial particle and node
  // positions, as FrameModule::build did.
  std::vector<Index> want;
  if (w.cs.bars.bond != BondKind::None) {
    ParticleStore P0;
    P0.x = w.P.x0;
    P0.y = w.P.y0;
    P0.r = w.P.r;
    FrameStore F0 = m.frame;
    F0.nodes.x = m.node_tally.x0;
    F0.nodes.y = m.node_tally.y0;
    want = select_link_elements(P0, F0, w.cs.bars.hole_diameter);
  }
  std::size_t expected = 0;
  for (const Index e : want) expected += e != kNone;
  if (static_cast<std::size_t>(L.size()) != expected)
    in.fail(fmt::format("{} bar–particle links, the case links {} particles to its bars (bars.bond, "
                        "bars.hole_diameter)", L.size(), expected));
  Index l = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (want[i] == kNone) continue;
    if (L.p[l] != static_cast<Index>(i) || L.e[l] != want[i])
      in.fail(fmt::format("link {} ties particle {} to element {}, the case ties particle {} to element {}", l,
                          L.p[l], L.e[l], i, want[i]));
    ++l;
  }
  m.link = std::move(L);
  m.restore_derived(w.cs.solver.mass);
}

void write_plates(World& w, const RunState&, ByteWriter& out) { write_columns(frame_of(w).plates, out); }

void read_plates(World& w, RunState&, ByteReader& in) {
  if (!w.frame) in.fail("end plates without the frame section before them");
  FrameModule& m = *w.frame;
  PlateStore P;
  read_columns(P, in);
  const std::size_t levels = m.frame.bars.size();
  const std::size_t expected = w.cs.bars.plates ? 2 * levels : 0;
  if (static_cast<std::size_t>(P.size()) != expected)
    in.fail(fmt::format("{} end plates, the case has {} (bars.plates = {}, two per bar level)", P.size(), expected,
                        w.cs.bars.plates));
  // Walls: the two platens, then the plates in plate order (FrameModule::build).
  const std::size_t first = kTopPlaten + 1;
  if (w.walls.size() != first + expected)
    in.fail(fmt::format("{} walls, expected 2 platens and {} plates", w.walls.size(), expected));
  for (Index k = 0; k < P.size(); ++k) {
    const Index bar = k / 2;
    const std::uint8_t side = k % 2;
    const FrameBar& fb = m.frame.bars[bar];
    const Index node = side == 0 ? fb.first_node : fb.first_node + fb.n_nodes - 1;
    if (P.wall[k] != static_cast<Index>(first) + k || P.bar[k] != bar || P.side[k] != side || P.node[k] != node)
      in.fail(fmt::format("plate {} (wall {}, bar {}, side {}, node {}) is not the case's plate (wall {}, bar {}, "
                          "side {}, node {})", k, P.wall[k], P.bar[k], P.side[k], P.node[k], first + k, bar, side,
                          node));
  }
  // Plate contacts act on plate walls only, platen contacts on platens only.
  for (std::size_t i = 0; i < w.WC.size(); ++i)
    if ((w.WC.type[i] == ContactType::Plate) != (w.WC.wall[i] >= first))
      in.fail(fmt::format("wall contact {} of type {} acts on wall {}", i, contact_type_name(w.WC.type[i]),
                          w.WC.wall[i]));
  m.plates = std::move(P);
}

// --- new contacts (materials.new_contacts): the candidate lists and their state ----------
//
// The lists, the set-up overlap allowances and the reference state of the last rebuild are
// stored; exclusions, gather lists and stiffnesses are derived again from them and the World
// (NewContacts::restore_derived), so the resumed run rebuilds at the same step as the
// uninterrupted one and is bitwise the same.

bool has_newc(const World& w) { return static_cast<bool>(w.newc) || w.cs.materials.new_contacts; }

void write_newc(World& w, const RunState&, ByteWriter& out) {
  if (!w.newc) throw std::logic_error("checkpoint: the new-contact section without the module");
  NewContacts& m = *w.newc;
  write_columns(m.pairs, out);
  write_columns(m.walls, out);
  write_columns(m.allow, out);
  out.vec(m.x_ref);
  out.vec(m.y_ref);
  out.vec(m.wall_X_ref);
  out.vec(m.wall_phi_ref);
  out.put(m.skin);
  out.put(m.closed_dissipated);
  out.put(m.rebuilds_);
}

void read_newc(World& w, RunState&, ByteReader& in) {
  if (!w.cs.materials.new_contacts) in.fail("new contacts in the file, but the case has materials.new_contacts = false");
  auto m = std::make_unique<NewContacts>();
  read_columns(m->pairs, in);
  read_columns(m->walls, in);
  read_columns(m->allow, in);
  m->x_ref = in.vec<Real>();
  m->y_ref = in.vec<Real>();
  m->wall_X_ref = in.vec<V2>();
  m->wall_phi_ref = in.vec<Real>();
  m->skin = in.get<Real>();
  m->closed_dissipated = in.get<Real>();
  m->rebuilds_ = in.get<std::uint64_t>();
  const std::size_t n = w.P.size();
  if (m->x_ref.size() != n || m->y_ref.size() != n)
    in.fail(fmt::format("{} reference positions, the scene has {} particles", m->x_ref.size(), n));
  if (m->wall_X_ref.size() != m->wall_phi_ref.size() || m->wall_X_ref.size() > std::min<std::size_t>(2, w.walls.size()))
    in.fail("platen references do not match the scene's platens");
  if (!(m->skin > 0) || !std::isfinite(m->skin)) in.fail("invalid skin");
  auto sorted = [&](const auto& S, const char* what, bool pair_b) {
    check_indices(in, S.a, n, "particle");
    for (std::size_t k = 0; k < S.size(); ++k) {
      if (pair_b ? (S.b[k] <= S.a[k] || static_cast<std::size_t>(S.b[k]) >= n)
                 : (S.b[k] < 0 || static_cast<std::size_t>(S.b[k]) >= m->wall_X_ref.size()))
        in.fail(fmt::format("{} {} ({}, {}) out of range", what, k, S.a[k], S.b[k]));
      if (k > 0 && std::make_pair(S.a[k - 1], S.b[k - 1]) >= std::make_pair(S.a[k], S.b[k]))
        in.fail(fmt::format("{} are not sorted at {}", what, k));
    }
  };
  sorted(m->pairs, "new pair contacts", true);
  sorted(m->walls, "new platen contacts", false);
  check_indices(in, m->allow.a, n, "particle");
  m->restore_derived(w);
  w.newc = std::move(m);
}

// --- solver loading control, monitors, output cursors -----------------------------------

void write_solver(World&, const RunState& st, ByteWriter& out) {
  const SolverState& s = st.solver;
  out.put(s.rate); out.put(s.peak_stress); out.put(s.disp_at_peak); out.put(s.work_ext);
  out.put(s.prev_top_force); out.put<std::uint8_t>(s.energy);
  out.put(s.energy_in0); out.put(s.last_ratio); out.put(s.ratio_avg);
}
void read_solver(World&, RunState& st, ByteReader& in) {
  SolverState& s = st.solver;
  s.rate = in.get<double>(); s.peak_stress = in.get<double>(); s.disp_at_peak = in.get<double>();
  s.work_ext = in.get<double>(); s.prev_top_force = in.get<V2>(); s.energy = in.get<std::uint8_t>() != 0;
  s.energy_in0 = in.get<double>(); s.last_ratio = in.get<double>(); s.ratio_avg = in.get<double>();
}

// Added after format 1 was in use: optional, so checkpoints written before it still resume.
void write_stop(World&, const RunState& st, ByteWriter& out) {
  out.put(st.solver.qs_peak_stress); out.put(st.solver.qs_disp_at_peak);
}
void read_stop(World&, RunState& st, ByteReader& in) {
  st.solver.qs_peak_stress = in.get<double>(); st.solver.qs_disp_at_peak = in.get<double>();
  // < 0: not known (a state that never ran the rule); the resume takes the peak then
  if (!std::isfinite(st.solver.qs_peak_stress) || !std::isfinite(st.solver.qs_disp_at_peak))
    in.fail("non-finite quasi-static peak");
}
// CurvePoint is plain numbers (8-byte fields, no padding): stored whole, with its size, so a
// new monitor field is carried automatically and a layout change is detected.
static_assert(std::is_trivially_copyable_v<CurvePoint>);
void write_monitors(World&, const RunState& st, ByteWriter& out) {
  out.put<std::uint32_t>(sizeof(CurvePoint));
  out.vec(st.curve);
}
void read_monitors(World&, RunState& st, ByteReader& in) {
  if (in.get<std::uint32_t>() != sizeof(CurvePoint)) in.fail("curve points of another layout");
  st.curve = in.vec<CurvePoint>();
}

void write_outputs(World&, const RunState& st, ByteWriter& out) {
  out.put(st.out.curve_rows); out.put(st.out.vtk_frames); out.put(st.out.vtk_last_step);
}
void read_outputs(World&, RunState& st, ByteReader& in) {
  st.out.curve_rows = in.get<std::uint64_t>();
  st.out.vtk_frames = in.get<std::int64_t>();
  st.out.vtk_last_step = in.get<std::uint64_t>();
  if (st.out.curve_rows > st.curve.size()) in.fail("more curve rows than checkpointed curve points");
  if (st.out.vtk_frames < 0) in.fail("negative VTK frame count");
}

// The registry. Order = file order; "case" first (every reader may use World::cs), the
// frame sections after the particles, walls and wall contacts they refer to. An optional
// module's `present` is true for a World that has it or whose case asks for it, so a file
// that lacks the section of a module the case builds is rejected as incomplete.
constexpr const char* kFrameNeeded = "the case has bars (bars.levels): this is not a checkpoint of a reinforced run";
constexpr CheckpointSectionDef kSections[] = {
    {"case", write_case, read_case, nullptr},
    {"run", write_run, read_run, nullptr},
    {"assembly", write_assembly, read_assembly, nullptr},
    {"particles", write_particles, read_particles, nullptr},
    {"contacts", write_contacts, read_contacts, nullptr},
    {"walls", write_walls, read_walls, nullptr},
    {"wall_contacts", write_wall_contacts, read_wall_contacts, nullptr},
    {"frame", write_frame, read_frame, has_frame, kFrameNeeded},
    {"links", write_links, read_links, has_frame, kFrameNeeded},
    {"plates", write_plates, read_plates, has_frame, kFrameNeeded},
    {"new_contacts", write_newc, read_newc, has_newc, "the case has materials.new_contacts = true"},
    {"solver", write_solver, read_solver, nullptr},
    {"stop", write_stop, read_stop, nullptr, nullptr, true},  // optional: older files lack it
    {"monitors", write_monitors, read_monitors, nullptr},
    {"outputs", write_outputs, read_outputs, nullptr},
};

}  // namespace

std::span<const CheckpointSectionDef> checkpoint_sections() { return kSections; }

}  // namespace pm2d
