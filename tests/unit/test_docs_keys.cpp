// docs/keys.md stays in step with the case schema: it must be exactly what `pm2d keys`
// prints, and every key of the schema must appear in it. When this test fails after a
// change of src/io/case_file.cpp, regenerate the file:  pm2d keys > docs/keys.md
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <unistd.h>

#include "io/case_file.hpp"

namespace {

const std::string kDocs = std::string(PM2D_SOURCE_DIR) + "/docs/keys.md";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// stdout of `pm2d SUB` (keys, template); EXIT receives its exit status.
std::string pm2d_keys(int& exit, const char* sub = "keys") {
  const std::string cmd = std::string("'") + PM2D_BINARY + "' " + sub;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    exit = -1;
    return "";
  }
  std::string out;
  std::array<char, 4096> buf{};
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;) out.append(buf.data(), n);
  exit = ::pclose(p);
  return out;
}

/// "line N: expected … / found …" for the first line where A and B differ.
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream ia(a), ib(b);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(ia, la));
    const bool gb = static_cast<bool>(std::getline(ib, lb));
    if (!ga && !gb) return "no line differs (line endings?)";
    if (!ga || !gb || la != lb)
      return "line " + std::to_string(line) + ":\n  pm2d keys:    " + (ga ? la : "<end>") +
             "\n  docs/keys.md: " + (gb ? lb : "<end>");
  }
}

TEST(DocsKeys, KeysMdIsWhatPm2dKeysPrints) {
  int exit = 0;
  const std::string printed = pm2d_keys(exit);
  ASSERT_EQ(exit, 0) << "pm2d keys failed";
  ASSERT_FALSE(printed.empty());
  const std::string docs = read_file(kDocs);
  ASSERT_FALSE(docs.empty()) << kDocs << " is missing or empty";
  EXPECT_TRUE(printed == docs) << "docs/keys.md differs from `pm2d keys` (regenerate: pm2d keys > docs/keys.md); first "
                               << first_difference(printed, docs);
}

TEST(DocsKeys, EverySchemaKeyIsDocumented) {
  const std::string docs = read_file(kDocs);
  ASSERT_FALSE(docs.empty()) << kDocs << " is missing or empty";
  for (const pm2d::KeyInfo& k : pm2d::case_schema()) {
    const std::string row = "| `" + std::string(k.key) + "` |";
    EXPECT_NE(docs.find(row), std::string::npos) << "key " << k.key << " has no row in docs/keys.md";
  }
}

// `pm2d template`: every schema key once, under its table, commented out at its default; the
// file as printed is a valid case equal to the defaults, and so is the file with every key
// line uncommented (so each line is valid TOML, in the right table, at the default).
TEST(DocsKeys, TemplateHasEveryKeyAtItsDefault) {
  int exit = 0;
  const std::string text = pm2d_keys(exit, "template");
  ASSERT_EQ(exit, 0) << "pm2d template failed";
  std::set<std::string> schema;
  for (const pm2d::KeyInfo& k : pm2d::case_schema()) schema.insert(std::string(k.key));
  std::istringstream in(text);
  std::string line, table, uncommented;
  std::map<std::string, int> seen;
  const std::regex header(R"(\[([A-Za-z0-9_.]+)\])"), key_line(R"(# ([A-Za-z_][A-Za-z0-9_]*) = .*)");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_match(line, m, header)) table = m[1].str();
    if (std::regex_match(line, m, key_line) && schema.count(table + "." + m[1].str())) {
      ++seen[table + "." + m[1].str()];
      line = line.substr(2);
    }
    uncommented += line + "\n";
  }
  for (const std::string& k : schema) EXPECT_EQ(seen[k], 1) << k << " in pm2d template";
  const auto dir = std::filesystem::temp_directory_path() / ("pm2d-template-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const auto& [name, body] : {std::pair{"as-printed.toml", text}, std::pair{"uncommented.toml", uncommented}}) {
    const auto path = dir / name;
    std::ofstream(path) << body;
    pm2d::Case c;
    ASSERT_NO_THROW(c = pm2d::load_case(path.string())) << name;
    pm2d::Case defaults;
    defaults.run.name = path.stem().string();  // an empty run.name is the file's stem
    EXPECT_TRUE(pm2d::diff_cases(c, defaults).empty()) << name << ": differs from the defaults in "
                                                       << pm2d::diff_cases(c, defaults).front();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
