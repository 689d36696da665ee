// `pm2d keys`: the case-key reference as markdown (docs/keys.md is this output).
#pragma once
#include <string>

namespace pm2d {

/// Every key of the case schema (src/io/case_file.cpp), grouped by TOML table: key, type,
/// default (as case.resolved.toml writes it for a case that sets nothing), allowed range or
/// names, meaning. tests/unit/test_docs_keys.cpp holds docs/keys.md to this text.
std::string keys_markdown();

}  // namespace pm2d
