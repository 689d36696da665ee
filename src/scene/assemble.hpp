// Scene assembly from a case: generate (or read) the particles, build the contacts from the
// Laguerre diagram, the platens, colour everything into batches. Only what the case needs
// is built; World::modules lists what was (for `pm2d info`).
#pragma once
#include <string>

#include "scene/world.hpp"

namespace pm2d {

World assemble(const Case& cs);

/// Contact type from the two particles' materials and stone ids (docs/model.md §2.1).
ContactType classify_contact(Material ma, Index sa, Material mb, Index sb);

/// Colour the pair and wall contacts and permute their columns into batch order.
void colour_contacts(World& w, int max_colours = 24);

/// State hash of positions, velocities, forces, contact history and walls.
std::string state_hash(World& w);

}  // namespace pm2d
