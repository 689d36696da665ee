// The section registry of the checkpoint format (see src/io/checkpoint.hpp for the framing).
//
// One entry per module: its tag, the function that writes its payload and the one that
// reads it back into a fresh World. Entries are written in table order, so a reader may rely
// on the sections above it (every reader may use World::cs, read by "case" first). A module
// that arrives later adds one entry (and its two functions) in checkpoint_sections.cpp; the
// framing code is not touched. A module a scene does not assemble is simply absent: `present`
// says, for a World, whether the section is written — and, after reading, whether it must
// have been found in the file.
//
// An explicit table rather than self-registration from each module's .cpp: pm2d_core is a
// static library, and an object file that registers itself from a static initialiser is
// dropped by the linker when nothing else references it.
#pragma once
#include <span>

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

}  // namespace pm2d
