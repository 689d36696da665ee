// `pm2d keys`: the case-key reference as markdown (docs/keys.md is this output); `pm2d
// template`: a commented case file to start from.
#pragma once
#include <string>

namespace pm2d {

/// Every key of the case schema (src/io/case_file.cpp), grouped by TOML table: key, type,
/// default (as case.resolved.toml writes it for a case that sets nothing), allowed range or
/// names, meaning. tests/unit/test_docs_keys.cpp holds docs/keys.md to this text.
std::string keys_markdown();

/// `pm2d template`: a case file with every key of the schema commented out at its default,
/// its meaning, type and range above it, grouped by TOML table. As printed it is a valid
/// case equal to the defaults; with every key line uncommented, too
/// (tests/unit/test_docs_keys.cpp).
std::string case_template();

}  // namespace pm2d
