// The module registry: every kind of optional physics, in the order a scene holds them, the
// step calls their hooks and a checkpoint stores their sections. A new module is one folder
// under src/modules/ and one line here.
#include "modules/module.hpp"

#include "modules/bars/bars_module.hpp"
#include "modules/new_contacts/new_contacts.hpp"

namespace pm2d {

std::span<const ModuleType> module_types() {
  static const ModuleType types[] = {
      FrameModule::type(),  // bars: frame elements, links, end plates (docs/model.md §4)
      NewContacts::type(),  // materials.new_contacts (docs/model.md §2.1)
  };
  return types;
}

}  // namespace pm2d
