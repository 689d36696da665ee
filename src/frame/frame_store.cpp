// Frame module storage and loops; see frame_store.hpp (docs/model.md §4.1, §4.5, §1).
#include "frame/frame_store.hpp"

#include <cmath>
#include <stdexcept>

namespace pm2d {

Index FrameNodes::add(Real px, Real py) {
  const Index id = size();
  x.push_back(px);
  y.push_back(py);
  th.push_back(0);
  vx.push_back(0);
  vy.push_back(0);
  w.push_back(0);
  fx.push_back(0);
  fy.push_back(0);
  mz.push_back(0);
  inv_m.push_back(0);
  inv_I.push_back(0);
  k_t.push_back(0);
  k_r.push_back(0);
  fix.push_back(0);
  return id;
}

Index FrameStore::add_section(const FrameSection& s) {
  sections.push_back(s);
  return static_cast<Index>(sections.size() - 1);
}

Index FrameStore::add_element(Index a, Index b, Index sec) {
  if (a < 0 || b < 0 || a >= nodes.size() || b >= nodes.size() || a == b)
    throw std::invalid_argument("frame: element with invalid nodes");
  if (sec < 0 || sec >= static_cast<Index>(sections.size()))
    throw std::invalid_argument("frame: element with invalid section");
  const Real dx = nodes.x[b] - nodes.x[a], dy = nodes.y[b] - nodes.y[a];
  const Real L0 = std::sqrt(dx * dx + dy * dy);
  if (!(L0 > 0)) throw std::invalid_argument("frame: zero-length element");
  const Index id = elements.size();
  elements.ni.push_back(a);
  elements.nj.push_back(b);
  elements.L0.push_back(L0);
  elements.beta0.push_back(std::atan2(dy, dx));
  elements.section.push_back(sec);
  elements.hist.push_back({});
  return id;
}

Index frame_build_straight_bar(FrameStore& store, Real x0, Real x1, Real y, Index section,
                               Index n_elements) {
  if (n_elements < 1) throw std::invalid_argument("frame: bar needs at least one element");
  FrameBar bar;
  bar.first_node = store.nodes.size();
  bar.n_nodes = n_elements + 1;
  bar.first_element = store.elements.size();
  bar.n_elements = n_elements;
  for (Index k = 0; k <= n_elements; ++k) {
    // x0 + k (x1 − x0)/n, with the last node exactly at x1.
    const Real xk = k == n_elements ? x1 : x0 + (x1 - x0) * static_cast<Real>(k) / n_elements;
    store.nodes.add(xk, y);
  }
  for (Index k = 0; k < n_elements; ++k)
    store.add_element(bar.first_node + k, bar.first_node + k + 1, section);
  store.bars.push_back(bar);
  return static_cast<Index>(store.bars.size() - 1);
}

void frame_element_accumulate(FrameStore& store, Index e) {
  auto& n = store.nodes;
  auto& el = store.elements;
  const Index a = el.ni[e], b = el.nj[e];
  const FrameNodeForces f =
      frame_element_forces(store.sections[el.section[e]], el.L0[e], el.beta0[e],
                           {n.x[a], n.y[a]}, n.th[a], {n.x[b], n.y[b]}, n.th[b], el.hist[e]);
  n.fx[a] += f.f_i.x;
  n.fy[a] += f.f_i.y;
  n.mz[a] += f.m_i;
  n.fx[b] += f.f_j.x;
  n.fy[b] += f.f_j.y;
  n.mz[b] += f.m_j;
}

FrameBatches frame_element_batches(const FrameStore& store) {
  FrameBatches b;
  for (const FrameBar& bar : store.bars)
    for (Index k = 0; k < bar.n_elements; ++k)
      (k % 2 == 0 ? b.even : b.odd).push_back(bar.first_element + k);
  return b;
}

void frame_compute_stiffness_bounds(FrameStore& store) {
  auto& n = store.nodes;
  auto& el = store.elements;
  for (Index k = 0; k < n.size(); ++k) n.k_t[k] = n.k_r[k] = 0;
  for (Index e = 0; e < el.size(); ++e) {
    const FrameElementBounds b = frame_element_bounds(store.sections[el.section[e]], el.L0[e]);
    for (const Index k : {el.ni[e], el.nj[e]}) {
      n.k_t[k] += b.k_t;
      n.k_r[k] += b.k_r;
    }
  }
}

FrameResidual frame_max_unbalanced(const FrameStore& store) {
  const auto& n = store.nodes;
  FrameResidual r;
  for (Index k = 0; k < n.size(); ++k) {
    const std::uint8_t f = n.fix[k];
    if (!(f & kFixU)) r.force = std::fmax(r.force, std::fabs(n.fx[k]));
    if (!(f & kFixV)) r.force = std::fmax(r.force, std::fabs(n.fy[k]));
    if (!(f & kFixTheta)) r.moment = std::fmax(r.moment, std::fabs(n.mz[k]));
  }
  return r;
}

}  // namespace pm2d
