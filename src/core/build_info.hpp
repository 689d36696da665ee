// The source revision a binary was built from, for summaries and --version: a user comparing
// study results can tell which build made each run. Filled in at build time by
// src/core/build_info.cmake (git describe --always --dirty; "unknown" outside a git checkout).
#pragma once

namespace pm2d {

const char* build_commit();

}  // namespace pm2d
