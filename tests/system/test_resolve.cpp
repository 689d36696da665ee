// `pm2d resolve CASE [--set key=value]...`: the merged case (base chain, overrides, defaults)
// as TOML on stdout, the very text a run writes to its case.resolved.toml; the tools read
// cases through it instead of merging the base chain themselves. Each test runs the pm2d
// binary (PM2D_BINARY): the output loads back to the same case, --set is applied, and a bad
// key, value or file is refused as `pm2d run` refuses it (exit 1, naming it).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "support.hpp"

using namespace pm2d;
using namespace pm2d::testing;
namespace fs = std::filesystem;

namespace {

const fs::path kRoot = fs::temp_directory_path() / fmt::format("pm2d-resolve-test-{}", ::getpid());

struct Result {
  int code;
  std::string out, err;
};

/// Runs pm2d ARGS; its exit code, stdout and stderr.
Result pm2d(const std::vector<std::string>& args) {
  static int n = 0;
  const fs::path out = kRoot / fmt::format("cmd-{}.out", ++n), err = kRoot / fmt::format("cmd-{}.err", n);
  const int code = wait_code(spawn_pm2d(args, out, err));
  return {code, slurp(out), slurp(err)};
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

class Resolve : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { fs::create_directories(kRoot); }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(kRoot, ec);
  }
};

// A wall case two files deep (l3-sb.toml → urm.toml) with overrides: the printed text is
// resolved_toml of the case pm2d loads, and it loads back to the same case.
TEST_F(Resolve, PrintsTheMergedCaseWhichLoadsBackToTheSameCase) {
  const std::string path = case_path("walls/l3-sb.toml");
  const std::vector<std::string> sets = {"loading.max_disp=0.004", "materials.new_contacts=true", "run.seed=7"};
  std::vector<std::string> args = {"resolve", path};
  for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
  const Result r = pm2d(args);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "") << "nothing but the case on stdout, nothing on stderr";

  const Case a = load_case(path, sets);
  EXPECT_EQ(r.out, resolved_toml(a));

  // --set applied, the base chain merged (bars from l3-sb.toml, the rest from urm.toml)
  const fs::path tmp = kRoot / "l3-sb.resolved.toml";
  spit(tmp, r.out);
  Case b = load_case(tmp.string());
  EXPECT_EQ(b.loading.max_disp, 0.004);
  EXPECT_TRUE(b.materials.new_contacts);
  EXPECT_EQ(b.run.seed, 7u);
  EXPECT_EQ(b.bars.levels.size(), 3u);
  EXPECT_TRUE(contains(r.out, "\n[loading]\n") && contains(r.out, "\nmax_disp = " + format_key(a, "loading.max_disp")))
      << r.out;

  // the same case again, field by field and as text ([meta] source names the file it came from)
  EXPECT_EQ(diff_cases(a, b), std::vector<std::string>{});
  b.source_file = a.source_file;
  EXPECT_EQ(resolved_toml(b), r.out);
}

// The text of `pm2d resolve` is the file a run (here `pm2d generate`, which writes the same
// case.resolved.toml before assembling) leaves in its folder, byte for byte.
TEST_F(Resolve, IsTheCaseResolvedTomlOfARun) {
  const std::string tiny = case_path("quick/tiny.toml");
  const std::vector<std::string> set = {"--set", "loading.rate=2e-8"};
  const fs::path dir = kRoot / "generated";
  std::vector<std::string> gen = {"generate", tiny, "--out", dir.string()};
  gen.insert(gen.end(), set.begin(), set.end());
  const Result g = pm2d(gen);
  ASSERT_EQ(g.code, 0) << g.out << g.err;
  std::vector<std::string> res = {"resolve", tiny};
  res.insert(res.end(), set.begin(), set.end());
  const Result r = pm2d(res);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, slurp(dir / "case.resolved.toml"));
}

// Refused as `pm2d run` refuses: exit 1, the message names the key, the value or the file;
// nothing on stdout.
TEST_F(Resolve, BadKeyValueOrFileIsExitOneNamingIt) {
  const std::string tiny = case_path("quick/tiny.toml");
  Result r = pm2d({"resolve", tiny, "--set", "loading.no_such_key=1"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "loading.no_such_key")) << r.err;
  EXPECT_EQ(r.out, "");
  const Result run = pm2d({"run", tiny, "--out", (kRoot / "run").string(), "--set", "loading.no_such_key=1"});
  EXPECT_EQ(run.code, 1);
  EXPECT_EQ(r.err, run.err) << "the same message as pm2d run";

  r = pm2d({"resolve", tiny, "--set", "loading.rate=-1"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "loading.rate")) << r.err;

  const fs::path bad = kRoot / "bad.toml";
  spit(bad, "[loading]\nrat = 1e-8\n");
  r = pm2d({"resolve", bad.string()});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, bad.string()) && contains(r.err, "rat")) << r.err;

  r = pm2d({"resolve", (kRoot / "missing.toml").string()});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "missing.toml")) << r.err;

  r = pm2d({"resolve"});
  EXPECT_EQ(r.code, 2) << "no case: a usage error";
}

}  // namespace
