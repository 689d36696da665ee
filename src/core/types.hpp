// Basic types shared by every module.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

#include "kernels/vec2.hpp"

namespace pm2d {

using Index = std::int32_t;  ///< particle / contact / node index (≤ 2^31 items)
constexpr Index kNone = -1;

/// Material of a particle (docs/model.md §1).
enum class Material : std::uint8_t { Stone = 0, Mortar = 1 };

/// Contact type (docs/model.md §2.1). Order matters: it indexes the material table.
enum class ContactType : std::uint8_t { SS = 0, MS = 1, MM = 2, Platen = 3, Plate = 4 };
constexpr int kContactTypes = 5;
inline const char* contact_type_name(ContactType t) {
  switch (t) {
    case ContactType::SS: return "s-s";
    case ContactType::MS: return "m-s";
    case ContactType::MM: return "m-m";
    case ContactType::Platen: return "platen";
    case ContactType::Plate: return "plate";
  }
  return "?";
}

/// Error in user input (case file, polygon file, checkpoint, CLI): the message names the
/// file, line and key. The CLI maps it to exit code 1 without a stack of context.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Numerical failure detected by the stability guard (docs/model.md §5).
struct InstabilityError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace pm2d
