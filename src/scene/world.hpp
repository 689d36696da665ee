// The World owns every store of a scene. A scene holds only the modules its case needs
// (docs/architecture.md lesson 6): without bars there is no frame store, no links, no plates; without
// materials.new_contacts no new-contact lists.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "boundary/walls.hpp"
#include "contacts/contact_store.hpp"
#include "contacts/new_contacts.hpp"
#include "core/copyable_ptr.hpp"
#include "frame/frame_module.hpp"
#include "generate/laguerre.hpp"
#include "generate/layout_stats.hpp"
#include "particles/particle_store.hpp"
#include "scene/case.hpp"

namespace pm2d {

struct AssemblyStats {
  std::size_t stones = 0;
  double stone_area_fraction = 0;
  double mean_stone_size = 0;
  double packing_fraction_stone = 0, packing_fraction_mortar = 0;
  double generation_seconds = 0;
  std::size_t contacts_by_type[kContactTypes] = {};
  std::size_t dropped_short_edges = 0;
  int colours = 0;
  Index overflow = 0;
  std::size_t stone_particles = 0, mortar_particles = 0;
  LayoutStats layout;  ///< wall specimens: geometry of the stones (generate/layout_stats.hpp)
};

struct World {
  Case cs;
  ParticleStore P;
  ContactStore C;
  WallContactStore WC;      ///< platen (and plate) contacts
  std::vector<Wall> walls;  ///< [0] bottom platen, [1] top platen, then plates
  AssemblyStats stats;
  CopyablePtr<FrameModule> frame;  ///< bars, links, plates; null without bars (docs/model.md §4)
  CopyablePtr<NewContacts> newc;   ///< contacts formed during the run; null unless materials.new_contacts
  Real dt = 1.0;
  std::uint64_t step = 0;
  std::vector<std::string> modules;  ///< modules assembled (for `pm2d info`)
  /// Particles whose Laguerre cell touches the left / right face: their mean horizontal
  /// displacement gives the lateral strain (docs/cases.md §1, Poisson's ratio).
  std::vector<Index> face_left, face_right;
  /// The Laguerre cells' boundary pieces on the left and right faces (end plates, §4.4).
  std::vector<BoundaryEdge> side_edges;
  /// Stone outlines of a wall (counter-clockwise polygons, m), for output and pictures.
  std::vector<std::vector<V2>> stones;
};

}  // namespace pm2d
