// Fuzz target: the case-file parser (load_case: TOML syntax, the nesting and file checks, base
// chains, --set overrides, the schema's type, range and overflow checks, the cross-key checks)
// and its round trip. See fuzz.hpp for the two builds.
//
// Input: the case file's text; after a first NUL byte, one --set override per line (at most 16).
// Oracle: load_case returns a Case or throws InputError (nothing else: no other exception, no
// signal, no ASan report); a Case it returns, written by resolved_toml, loads back to the same
// Case (diff_cases empty), else abort().
// The text is written to <scratch>/d/sub/case.toml next to copies of every file of cases/ (also
// in <scratch>/d/), so that the seeds' `base = "urm.toml"`, `"tiny.toml"` and `"../urm.toml"`
// resolve as they do in cases/.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "fuzz.hpp"
#include "io/case_file.hpp"

namespace fs = std::filesystem;

namespace {

fs::path g_dir;  // <scratch>/d/sub
long g_accepted = 0, g_refused = 0;

using pm2d::fuzz::slurp;

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

std::vector<fs::path> case_files() {
  std::vector<fs::path> v;
  for (const auto& e : fs::recursive_directory_iterator(PM2D_CASES_DIR))
    if (e.is_regular_file() && e.path().extension() == ".toml") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

namespace pm2d::fuzz {

const char* name() { return "case_file"; }

std::string summary() { return std::to_string(g_accepted) + " loaded, " + std::to_string(g_refused) + " refused"; }

std::vector<std::string> seeds() {
  std::vector<std::string> s;
  for (const fs::path& p : case_files()) s.push_back(slurp(p));
  // With overrides (after the NUL), among them bars lists and the literals of the hardening.
  const std::string tiny = slurp(fs::path(PM2D_CASES_DIR) / "quick" / "tiny.toml");
  s.push_back(tiny + std::string(1, '\0') + "run.max_steps=5\nbars.levels=[0.005, 0.01]\nbars.per_level=[1, 2]\n");
  s.push_back(tiny + std::string(1, '\0') + "specimen.width=1e400\nrun.seed=99999999999999999999\n");
  s.push_back(slurp(fs::path(PM2D_CASES_DIR) / "quick" / "bar-block.toml") + std::string(1, '\0') +
              "bars.levels=[0.01, 0.02, 0.03]\nbars.per_level=[1,1,1]\nrun.name=x\n");
  return s;
}

std::vector<std::string> dictionary() {
  std::vector<std::string> d = {
      "=", "[", "]", "{", "}", "[[", "]]", "\"", "'", "\"\"\"", "'''", "#", "\n", ",", ".", " = ", "\\",
      "true", "false", "inf", "-inf", "+inf", "nan", "-nan", "0", "-0", "-0.0", "1e400", "-1e400", "1e-400", "1e308",
      "99999999999999999999", "-99999999999999999999", "9223372036854775807", "-9223372036854775808",
      "9223372036854775808", "0x7fffffffffffffff", "0xffffffffffffffff", "0o777777777777777777777777", "0b1",
      "1_000", "2147483648", "4294967296", "1979-05-27T07:32:00Z", "07:32:00", "1979-05-27", "\\u0000",
      "\\U0010FFFF", "\xEF\xBB\xBF", "base = ", "base = \"urm.toml\"", "base = \"case.toml\"", "base = \"/dev/zero\"",
      "[meta]", "[]", "{}", "[1, 2, 3]", "[[1]]", "{a = 1}", "\"\"", "\r\n"};
  std::vector<std::string> tables;
  for (const pm2d::KeyInfo& k : pm2d::case_schema()) {
    const std::string key(k.key);
    d.push_back(key);
    d.push_back(key.substr(key.rfind('.') + 1));
    const std::string table = key.substr(0, key.rfind('.'));
    if (std::find(tables.begin(), tables.end(), table) == tables.end()) tables.push_back(table);
    for (const auto n : k.names) d.push_back(fmt::format("\"{}\"", n));
  }
  for (const std::string& t : tables) d.push_back(fmt::format("[{}]", t));
  return d;
}

}  // namespace pm2d::fuzz

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  pm2d::fuzz::export_if_asked();
  const fs::path top = fs::path(pm2d::fuzz::scratch_dir()) / "d";
  g_dir = top / "sub";
  fs::create_directories(g_dir);
  for (const auto& e : fs::recursive_directory_iterator(PM2D_CASES_DIR)) {
    if (!e.is_regular_file()) continue;
    const fs::path f = e.path().filename();
    fs::copy_file(e.path(), g_dir / f, fs::copy_options::overwrite_existing);
    fs::copy_file(e.path(), top / f, fs::copy_options::overwrite_existing);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  if (const auto nul = text.find('\0'); nul != std::string::npos) {
    std::istringstream in(text.substr(nul + 1));
    for (std::string l; std::getline(in, l) && overrides.size() < 16;)
      if (!l.empty()) overrides.push_back(l);
    text.resize(nul);
  }
  const fs::path file = g_dir / "case.toml";
  spit(file, text);
  pm2d::Case c;
  try {
    c = pm2d::load_case(file.string(), overrides);
  } catch (const pm2d::InputError&) {
    ++g_refused;
    return 0;
  }
  ++g_accepted;
  // Round trip: what case.resolved.toml records must reload to the same case.
  const fs::path resolved = g_dir / "resolved.toml";
  const std::string r = pm2d::resolved_toml(c);
  spit(resolved, r);
  pm2d::Case back;
  try {
    back = pm2d::load_case(resolved.string());
  } catch (const pm2d::InputError& e) {
    std::fprintf(stderr, "fuzz case_file: the resolved file of an accepted case does not load: %s\n--- resolved:\n%s\n",
                 e.what(), r.c_str());
    std::abort();
  }
  const std::vector<std::string> diff = pm2d::diff_cases(c, back);
  if (!diff.empty()) {
    std::string keys;
    for (const std::string& k : diff) keys += " " + k + " (" + pm2d::format_key(c, k) + " -> " + pm2d::format_key(back, k) + ")";
    std::fprintf(stderr, "fuzz case_file: the resolved file does not reproduce the case:%s\n", keys.c_str());
    std::abort();
  }
  return 0;
}
