// Case files (TOML) ↔ pm2d::Case, driven by one schema table (src/io/case_file.cpp).
//
// Every key of a case is one line of that table: its dotted name (which is also the path of
// the field inside pm2d::Case), its type, its allowed range or names and a one-line doc.
// Parsing, --set overrides, range checks, the resolved file (case.resolved.toml), the schema
// documentation and the field-by-field comparison of two cases all walk the same table, so a
// new key cannot be parsed but forgotten in the resolved file (docs/architecture.md lesson 7, applied to
// the input side).
//
// Errors are pm2d::InputError whose message names the file, the line and the key
// (docs/cases.md §4); for --set the override itself is named instead of a file line.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "scene/case.hpp"

namespace pm2d {

enum class KeyType : std::uint8_t { Double, Int, UInt64, Bool, String, Enum, DoubleList, IntList };

/// Read-only view of one schema entry (for docs and tests).
struct KeyInfo {
  std::string_view key;   ///< dotted path, e.g. "loading.max_disp"
  KeyType type;
  double lo, hi;          ///< allowed range (numbers, list elements)
  bool lo_open, hi_open;  ///< exclusive bounds
  std::vector<std::string_view> names;  ///< enum names, index = enum value
  std::string_view doc;
};

/// The schema, in file order.
const std::vector<KeyInfo>& case_schema();

/// The name of a key type in messages and in the key reference ("float", "list of integers").
const char* key_type_name(KeyType t);

/// Loads PATH (after its `base = "..."` chain, each relative to the file naming it), then
/// applies OVERRIDES ("dotted.key=value", value a TOML scalar or array; strings may be
/// bare). run.name defaults to the stem of PATH. Throws InputError.
Case load_case(const std::string& path, const std::vector<std::string>& overrides = {});

/// Applies "dotted.key=value" overrides to an already loaded case (same rules as load_case).
void apply_overrides(Case& c, const std::vector<std::string>& overrides);

/// Every key with its value (doubles in shortest round-trip form) plus an informational
/// [meta] table (version, seed, source). load_case of this text reproduces the Case.
std::string resolved_toml(const Case& c);

/// Markdown table of all keys: key, type, default, range / names, doc.
std::string describe_schema();

/// Keys whose values differ between A and B (exact comparison; NaN equals NaN).
std::vector<std::string> diff_cases(const Case& a, const Case& b);

/// The value of one key formatted as TOML (throws InputError for an unknown key).
std::string format_key(const Case& c, std::string_view key);

}  // namespace pm2d
