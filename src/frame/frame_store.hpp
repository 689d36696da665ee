// Frame store (docs/model.md §4.1, §4.5): SoA storage of the steel-connector nodes,
// elements and sections; the straight-bar builder; one element's force update; the
// elements' stiffness bounds. Masses and the damped integration of the nodes belong to the
// bars module (src/modules/bars/), the one integrator of frame nodes, which the closed-form
// frame tests step too (tests/unit/test_frame.cpp, FrameModule::standalone).
//
// Element ordering and conflicts: each bar is a chain of consecutive nodes and elements,
// element k of a bar joins its nodes k and k+1, so elements k and k+1 share a node. The
// elements with even (odd) index within their bar form a batch in which no two elements
// touch the same node (frame_element_batches). The force loop takes an explicit order so
// a coloured parallel loop (src/forces, later) can reuse the same per-element function.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "core/field_table.hpp"
#include "core/types.hpp"
#include "kernels/frame_element.hpp"

namespace pm2d {

/// Fixity bits of a node DOF. A fixed DOF keeps its (prescribed) velocity; its position
/// still advances with that velocity, and its unbalanced force is the support reaction.
enum FrameFix : std::uint8_t { kFixU = 1, kFixV = 2, kFixTheta = 4, kFixAll = 7 };

/// Nodes. Hot (solver) columns: x, y, th, vx, vy, w, fx, fy, mz, inv_m, inv_I
///   = 11 × 8 = 88 bytes per node.
/// Cold columns: k_t, k_r (stiffness bounds, 16 bytes), fix (1 byte) = 17 bytes.
/// Total 105 bytes per node.
struct FrameNodes {
  std::vector<Real> x, y, th;    ///< position, total rotation from the reference state
  std::vector<Real> vx, vy, w;   ///< velocities (half step)
  std::vector<Real> fx, fy, mz;  ///< force and moment sums of the current step
  std::vector<Real> inv_m, inv_I;  ///< 0 for a DOF with no mass yet
  std::vector<Real> k_t, k_r;    ///< Gerschgorin stiffness bounds (§4.5)
  std::vector<std::uint8_t> fix;  ///< FrameFix bits

  Index size() const { return static_cast<Index>(x.size()); }
  Index add(Real px, Real py);

  /// Field table (docs/architecture.md lesson 7): checkpoint, hash and resize walk this list.
  template <class F>
  void for_each_field(F&& f) {
    f("x", x, kHot | kCheckpoint | kHash);
    f("y", y, kHot | kCheckpoint | kHash);
    f("theta", th, kHot | kCheckpoint | kHash | kVtk);
    f("vx", vx, kHot | kCheckpoint | kHash);
    f("vy", vy, kHot | kCheckpoint | kHash);
    f("omega", w, kHot | kCheckpoint | kHash);
    f("fx", fx, kHot | kHash);
    f("fy", fy, kHot | kHash);
    f("mz", mz, kHot | kHash);
    f("inv_m", inv_m, kHot | kCheckpoint);
    f("inv_I", inv_I, kHot | kCheckpoint);
    f("k_t", k_t, kCheckpoint);
    f("k_r", k_r, kCheckpoint);
    f("fix", fix, kCheckpoint);
  }
};

/// Elements. Topology and reference: ni, nj (8 bytes), L0, beta0 (16), section (4);
/// history e_p, thp_i, thp_j (24); last forces N, M_i, M_j (24, output only)
///   = 76 bytes per element.
struct FrameElements {
  std::vector<Index> ni, nj;
  std::vector<Real> L0, beta0;
  std::vector<Index> section;
  std::vector<FrameElementHistory> hist;  ///< AoS: always read and written together

  Index size() const { return static_cast<Index>(ni.size()); }

  /// Field table. Topology and reference geometry are rebuilt from the case by the frame
  /// module, but checkpointed too so a reader can check that they match.
  template <class F>
  void for_each_field(F&& f) {
    f("ni", ni, kHot | kCheckpoint);
    f("nj", nj, kHot | kCheckpoint);
    f("L0", L0, kHot | kCheckpoint);
    f("beta0", beta0, kHot | kCheckpoint);
    f("section", section, kHot | kCheckpoint);
    f("hist", hist, kHot | kCheckpoint | kHash);
  }
};

/// A straight bar: a contiguous range of nodes and elements.
struct FrameBar {
  Index first_node = 0, n_nodes = 0;
  Index first_element = 0, n_elements = 0;
};

struct FrameStore {
  FrameNodes nodes;
  FrameElements elements;
  std::vector<FrameSection> sections;
  std::vector<FrameBar> bars;

  Index add_section(const FrameSection& s);
  /// Append an element between existing nodes a and b; its reference length and chord
  /// angle are taken from the current node positions (the stress-free state).
  Index add_element(Index a, Index b, Index section);
};

/// Build a straight bar from (x0, y) to (x1, y) with n_elements equal elements (20 by
/// docs/model.md §4.1). Nodes start at rest with θ = 0 and no mass (the bars module sets
/// the bounds and masses).
/// Returns the index of the bar in store.bars.
Index frame_build_straight_bar(FrameStore& store, Real x0, Real x1, Real y, Index section,
                               Index n_elements = 20);

/// Internal forces of one element, added to its nodes' force sums (updates its history).
void frame_element_accumulate(FrameStore& store, Index e);

/// The two conflict-free batches: elements with even, then odd, index within their bar.
struct FrameBatches {
  std::vector<Index> even, odd;
};
FrameBatches frame_element_batches(const FrameStore& store);

/// Reset k_t, k_r of every node to the sum of its element bounds (docs/model.md §4.5).
/// Interfaces and end plates add their own contributions to k_t, k_r afterwards.
void frame_compute_stiffness_bounds(FrameStore& store);

/// Largest unbalanced force and moment over the free DOFs (for dynamic relaxation).
struct FrameResidual {
  Real force = 0, moment = 0;
};
FrameResidual frame_max_unbalanced(const FrameStore& store);

}  // namespace pm2d
