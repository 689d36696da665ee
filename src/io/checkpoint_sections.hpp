// The section registry of the checkpoint format (see src/io/checkpoint.hpp for the framing).
//
// One entry per store or module part: its tag, the function that writes its payload and the
// one that reads it back into a fresh World. Entries are written in table order, so a reader
// may rely on the sections above it (every reader may use World::cs, read by "case" first).
// The core stores' sections are in checkpoint_sections.cpp; each module's are in its own
// folder (e.g. src/modules/bars/bars_checkpoint.cpp) and reach the table through its
// ModuleType (src/modules/registry.cpp); the framing code is not touched. A module a scene
// does not assemble is simply absent: `present` says, for a World, whether the section is
// written — and, after reading, whether it must have been found in the file.
//
// An explicit registry rather than self-registration from each module's .cpp: pm2d_core is a
// static library, and an object file that registers itself from a static initialiser is
// dropped by the linker when nothing else references it.
#pragma once
#include <span>

#include <fmt/format.h>

#include "io/checkpoint.hpp"

namespace pm2d {

struct CheckpointSectionDef {
  const char* tag;
  void (*write)(World& w, const RunState& st, ByteWriter& out);
  /// Fills W (fresh, holding the sections above) and ST; throws via ByteReader::fail.
  void (*read)(World& w, RunState& st, ByteReader& in);
  /// nullptr: always present.
  bool (*present)(const World& w);
  /// Why a present section is needed, for the "missing" message (nullptr: nothing to add).
  const char* needed_because = nullptr;
  /// Written whenever `present` says so, but a file without it is still read (a section
  /// added later; its reader's defaults stand for the older files).
  bool optional = false;
};

std::span<const CheckpointSectionDef> checkpoint_sections();

/// Readers' check that every index of COL lies in [0, N) (WHAT names them in the message).
template <class V>
void check_indices(ByteReader& in, const V& col, std::size_t n, const char* what) {
  for (const auto i : col)
    if (i < 0 || static_cast<std::size_t>(i) >= n) in.fail(fmt::format("{} index {} out of range [0, {})", what, i, n));
}

}  // namespace pm2d
