// Checkpoint and restart (docs/architecture.md lessons 3 and 9): a run split by a checkpoint — stopped
// at a step, killed by SIGTERM, or "crashed" after the checkpoint — and resumed in a fresh
// process, at another thread count, ends in the state of the uninterrupted run (same
// state_hash) with byte-identical curve.csv and VTK series. Bad checkpoints are rejected
// with a message saying what is wrong, leave the World untouched, and resume falls back to
// the previous valid one; a failing write leaves the previous checkpoint valid. Reinforced
// runs carry the frame module (bars, links, plates) and continue bars.csv; a frame section
// that does not match its case is rejected. A new run into a folder holding an earlier run is
// refused unless --overwrite, which replaces that run's files and nothing else.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cstring>
#include <map>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "driver/measure.hpp"
#include "modules/bars/bars_module.hpp"
#include "fuzz/checkpoint_bytes.hpp"
#include "io/checkpoint.hpp"
#include "support.hpp"

using namespace pm2d;
using namespace pm2d::testing;
namespace fs = std::filesystem;

namespace {

const fs::path kRoot = fs::temp_directory_path() / fmt::format("pm2d-ckpt-test-{}", ::getpid());


/// Decoding BYTES must throw a CheckpointError whose message holds MESSAGE and the file
/// name, and leave the target World (hash BEFORE) and run state (rate 42) untouched.
void expect_rejected(const std::string& bytes, const std::string& what, const std::string& message, World& target,
                     RunState& tst, const std::string& before) {
  try {
    decode_checkpoint(bytes, "f.pm2d", target, tst);
    ADD_FAILURE() << what << ": accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << what << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find("f.pm2d"), std::string::npos) << "names the file: " << e.what();
  }
  EXPECT_EQ(state_hash(target), before) << what;
  EXPECT_EQ(tst.solver.rate, 42) << what;
}

int run_pm2d(const std::vector<std::string>& args, const fs::path& log, const std::vector<std::string>& env = {}) {
  return wait_code(spawn_pm2d(args, log, {}, env));
}

/// The case of these tests: tiny specimen loaded fast enough to crack within 1200 steps,
/// curve every 50 steps, VTK every 300, checkpoints every 300 steps.
std::vector<std::string> case_args(const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"run", case_path("quick/tiny.toml"), "--out", out.string(), "--quiet",
                                "--set", "loading.rate=1e-6", "--set", "loading.max_disp=0.004",
                                "--set", "run.max_steps=1200", "--set", "output.every_steps=50",
                                "--set", "output.vtk=true", "--set", "output.vtk_every_steps=300",
                                "--set", "checkpoint.every_steps=300", "--set", "checkpoint.keep=10"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// The reinforced scene (one connector with links and end plates), same schedule as above.
std::vector<std::string> bar_args(const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"run", case_path("quick/bar-block.toml"), "--out", out.string(), "--quiet",
                                "--set", "loading.rate=1e-6", "--set", "run.max_steps=1200",
                                "--set", "output.every_steps=50", "--set", "output.vtk=true",
                                "--set", "output.vtk_every_steps=300", "--set", "checkpoint.every_steps=300",
                                "--set", "checkpoint.keep=10"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// The cells of a CSV text, row by row (header first).
std::vector<std::vector<std::string>> csv_cells(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> cells;
    std::istringstream in(line);
    for (std::string c; std::getline(in, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

std::string summary_key(const fs::path& dir, const std::string& key) {
  const std::string s = slurp(dir / "summary.json");
  std::smatch m;
  if (!std::regex_search(s, m, std::regex("\"" + key + "\"\\s*:\\s*\"?([^\",}\\n]*)\"?"))) return "";
  return m[1];
}

/// Everything a resumed run must reproduce: final hash, curve, VTK series and last frame,
/// and mechanism.csv (computed from the state at each row: it shows a resumed state that
/// differs anywhere in the contacts' history, not only in what curve.csv sums).
struct Outcome {
  std::string hash, curve, pvd, last_frame, mechanism, peak_frame;
};
Outcome outcome(const fs::path& dir) {
  return {summary_key(dir, "state_hash"), slurp(dir / "curve.csv"), slurp(dir / "vtk" / "particles.pvd"),
          slurp(dir / "vtk" / "particles_000004.vtu"), slurp(dir / "mechanism.csv"),
          slurp(dir / "vtk" / "particles_peak.vtu")};
}
void expect_same(const Outcome& a, const Outcome& b) {
  EXPECT_FALSE(a.hash.empty());
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_TRUE(a.curve == b.curve) << "curve.csv differs:\n--- uninterrupted\n" << a.curve << "--- resumed\n" << b.curve;
  EXPECT_EQ(a.pvd, b.pvd);
  EXPECT_FALSE(a.last_frame.empty());
  EXPECT_TRUE(a.last_frame == b.last_frame) << "last VTK frame differs";
  // One mechanism.csv row per curve.csv row, byte for byte as the uninterrupted run's.
  EXPECT_EQ(std::count(a.mechanism.begin(), a.mechanism.end(), '\n'), std::count(a.curve.begin(), a.curve.end(), '\n'));
  EXPECT_TRUE(a.mechanism == b.mechanism) << "mechanism.csv differs:\n--- uninterrupted\n" << a.mechanism
                                          << "--- resumed\n" << b.mechanism;
  EXPECT_FALSE(a.peak_frame.empty());
  EXPECT_TRUE(a.peak_frame == b.peak_frame) << "the peak frame differs";
}

/// Every file of DIR with its content (to show that a failed resume changed nothing).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return m;
}

class Checkpoint : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(kRoot);
    fs::create_directories(kRoot);
    ref_dir_ = kRoot / "reference";
    ASSERT_EQ(run_pm2d(case_args(ref_dir_), kRoot / "reference.log"), 0) << slurp(kRoot / "reference.log");
    ref_ = outcome(ref_dir_);
    // An interrupted run (checkpoints at 300 and 600, stopped after 600): copied by tests.
    stopped_dir_ = kRoot / "stopped";
    ASSERT_EQ(run_pm2d(case_args(stopped_dir_, {"--stop-after-step", "600"}), kRoot / "stopped.log"), 3)
        << slurp(kRoot / "stopped.log");
  }
  static void TearDownTestSuite() { fs::remove_all(kRoot); }

  /// A fresh copy of the interrupted run.
  static fs::path stopped_copy(const std::string& name) {
    const fs::path d = kRoot / name;
    fs::remove_all(d);
    fs::copy(stopped_dir_, d, fs::copy_options::recursive);
    return d;
  }
  static fs::path ckpt(const fs::path& dir, std::uint64_t step) { return checkpoint_path(dir.string(), step); }

  static inline fs::path ref_dir_, stopped_dir_;
  static inline Outcome ref_;
};

Case tiny_case() {
  Case cs = load_case(case_path("quick/tiny.toml"));
  cs.loading.rate = 1e-6;
  return cs;
}

Case bar_case() {
  Case cs = load_case(case_path("quick/bar-block.toml"));
  cs.loading.rate = 1e-6;
  return cs;
}

using ckpt_bytes::drop_sections;

/// Removes the last row of every column of a field-table store.
template <class Store>
void pop_row(Store& s) {
  s.for_each_field([](const char*, auto& col, unsigned) { col.pop_back(); });
}

}  // namespace

TEST(CheckpointLayout, Guards) {
  // Not field-table stores, so their members are listed by hand in checkpoint_sections.cpp
  // and run.cpp: a changed size means a member to add there (then update the number here).
  EXPECT_EQ(sizeof(Wall), 176u) << "Wall changed: add the new member to write_walls/read_walls";
  // AssemblyStats::layout is derived: assemble() redoes it on resume; ParticleStore::pair_state
  // and pair_sums are scratch columns of its field table (restored as zeros, sized with the
  // particles; the pair pass writes pair_state before it reads it)
  EXPECT_EQ(sizeof(World) - sizeof(Case), 1784u)
      << "World changed: give the new member a checkpoint section (checkpoint_sections.cpp)";
  EXPECT_EQ(sizeof(Solver), 664u)
      << "Solver changed: if the new member is run state, add it to ControlState's field table (solver/control_state.hpp)";
  EXPECT_EQ(sizeof(ControlState), 96u) << "ControlState changed: list the new member in its for_each_field";
  // Its stores have field tables; level_heights, the bars and sections and the derived
  // members (restore_derived) are handled by hand in write_frame/read_frame.
  EXPECT_EQ(sizeof(FrameModule), 1288u)
      << "FrameModule changed: store the new member in write_frame/read_frame or rebuild it in restore_derived";
  // Its stores have field tables; the references, skin and tallies are listed in write_newc.
  EXPECT_EQ(sizeof(NewContacts), 872u)
      << "NewContacts changed: store the new member in write_newc/read_newc or derive it in restore_derived";
}

TEST(CheckpointFormat, ReinforcedRoundTripRestoresTheExactState) {
  Threads t(1);
  World w = assemble(bar_case());
  Solver s(w);
  for (int i = 0; i < 300; ++i) s.step();
  ASSERT_TRUE(bars_of(w));
  ASSERT_GT(bars_of(w)->link.size(), 0);
  ASSERT_EQ(bars_of(w)->plates.size(), 2);
  const std::string bytes = encode_checkpoint(w, RunState{});
  World r;
  RunState rs;
  decode_checkpoint(bytes, "memory", r, rs);
  ASSERT_TRUE(bars_of(r));
  EXPECT_EQ(state_hash(r), state_hash(w));
  EXPECT_EQ(bars_of(r)->link.size(), bars_of(w)->link.size());
  EXPECT_EQ(r.walls.size(), w.walls.size());
  // Derived, not stored: rebuilt by the reader.
  EXPECT_EQ(bars_of(r)->link.node_begin, bars_of(w)->link.node_begin);
  EXPECT_EQ(bars_of(r)->link.node_item, bars_of(w)->link.node_item);
  EXPECT_EQ(bars_of(r)->bar_rows(r)[0].axial_stress_MPa, bars_of(w)->bar_rows(w)[0].axial_stress_MPa);
  EXPECT_EQ(encode_checkpoint(r, rs), bytes) << "encoding is a function of the state";
}

TEST(CheckpointFormat, FrameThatDoesNotMatchTheCaseIsRejected) {
  Threads t(1);
  World w = assemble(bar_case());
  Solver s(w);
  for (int i = 0; i < 50; ++i) s.step();
  const std::size_t links = static_cast<std::size_t>(bars_of(w)->link.size());
  World target = assemble(tiny_case());
  RunState tst;
  tst.solver.rate = 42;
  const std::string before = state_hash(target);

  struct Variant {
    std::string what, bytes, message;
  };
  std::vector<Variant> v;
  v.push_back({"bars in the case, no frame sections in the file",
               drop_sections(encode_checkpoint(w, {}), {"frame", "links", "plates"}),
               "section 'frame' is missing (the case has bars"});
  v.push_back({"no links section", drop_sections(encode_checkpoint(w, {}), {"links"}), "section 'links' is missing"});
  {
    World x = assemble(tiny_case());
    x.modules.add(bars_of(w)->clone());
    v.push_back({"a frame in the file, no bars in the case", encode_checkpoint(x, {}), "its case has no bars"});
  }
  {
    World x = w;
    pop_row(bars_of(x)->frame.nodes);
    v.push_back({"a node less", encode_checkpoint(x, {}), "20 frame nodes, the case's bars have 21"});
  }
  {
    World x = w;
    pop_row(bars_of(x)->link);
    v.push_back({"a link less", encode_checkpoint(x, {}),
                 fmt::format("{} bar–particle links, the case links {} particles", links - 1, links)});
  }
  {
    World x = w;
    std::swap(bars_of(x)->link.e.front(), bars_of(x)->link.e.back());
    v.push_back({"a link on another element", encode_checkpoint(x, {}), "link 0 ties particle"});
  }
  {
    World x = w;
    x.cs.bars.elements = 10;
    v.push_back({"other elements per bar", encode_checkpoint(x, {}),
                 "bar level 1 has 20 elements and 21 nodes, the case has 10 elements per bar"});
  }
  {
    World x = w;
    x.cs.bars.levels = {0.031};
    v.push_back({"another level", encode_checkpoint(x, {}), "bar level 1 is at 0.03 m, the case puts it at 0.031 m"});
  }
  {
    World x = w;
    x.cs.bars.diameter = 0.016;
    v.push_back({"another bar section", encode_checkpoint(x, {}), "the section of bar level 1 differs"});
  }
  {
    World x = w;
    x.cs.bars.bond = BondKind::None;
    v.push_back({"links without bond", encode_checkpoint(x, {}), "the case links 0 particles"});
  }
  {
    World x = w;
    x.cs.bars.plates = false;
    v.push_back({"plates the case does not have", encode_checkpoint(x, {}), "2 end plates, the case has 0"});
  }
  for (const Variant& c : v) {
    expect_rejected(c.bytes, c.what, c.message, target, tst, before);
    EXPECT_FALSE(bars_of(target)) << c.what;
  }
}

TEST(CheckpointFormat, RoundTripRestoresTheExactState) {
  Threads t(1);
  World w = assemble(tiny_case());
  Solver s(w);
  for (int i = 0; i < 300; ++i) s.step();
  RunState st;
  st.solver.rate = s.ctl.rate;
  st.solver.peak_stress = s.ctl.peak_stress;
  st.solver.qs_peak_stress = 0.75 * s.ctl.peak_stress;
  st.solver.qs_disp_at_peak = 1.5e-6;
  CurveRecorder rec(w);
  rec.record(s);
  st.curve = rec.points();
  st.out.curve_rows = 1;
  const std::string bytes = encode_checkpoint(w, st);
  World r;
  RunState rs;
  decode_checkpoint(bytes, "memory", r, rs);
  EXPECT_EQ(state_hash(r), state_hash(w));
  EXPECT_EQ(r.step, 300u);
  EXPECT_EQ(rs.solver.peak_stress, s.ctl.peak_stress);
  EXPECT_EQ(rs.solver.qs_peak_stress, st.solver.qs_peak_stress);
  EXPECT_EQ(rs.solver.qs_disp_at_peak, st.solver.qs_disp_at_peak);
  ASSERT_EQ(rs.curve.size(), 1u);
  EXPECT_EQ(rs.curve[0].m.stress_MPa, st.curve[0].m.stress_MPa);
  EXPECT_TRUE(diff_cases(r.cs, w.cs).empty());
  EXPECT_EQ(encode_checkpoint(r, rs), bytes) << "encoding is a function of the state";

  // The "stop" section (the post-peak stop's quasi-static peak) came after the format was in
  // use: a file without it (an older pm2d's) is still read, with the "absent" marker that
  // makes a resumed run take its peak as quasi-static. A required section is still required.
  World o;
  RunState os;
  decode_checkpoint(drop_sections(bytes, {"stop"}), "older", o, os);
  EXPECT_EQ(state_hash(o), state_hash(w));
  EXPECT_LT(os.solver.qs_peak_stress, 0) << "absent, not zero: the resume rule tells the two apart";
  World b;
  RunState bs;
  EXPECT_THROW(decode_checkpoint(drop_sections(bytes, {"solver"}), "no solver", b, bs), CheckpointError);
}

TEST(CheckpointFormat, BadFilesAreRejectedAndLeaveTheWorldUntouched) {
  Threads t(1);
  World w = assemble(tiny_case());
  Solver s(w);
  for (int i = 0; i < 100; ++i) s.step();
  const std::string good = encode_checkpoint(w, RunState{});
  // The reader's target: another state, whose hash must survive every rejection.
  World target = assemble(tiny_case());
  RunState tst;
  tst.solver.rate = 42;
  const std::string before = state_hash(target);

  auto patch_u32 = [](std::string b, std::size_t off, std::uint32_t v) {
    std::memcpy(b.data() + off, &v, 4);
    return b;
  };
  std::string other_version = patch_u32(good, 8, 2);
  {  // a well-formed file of another version: valid header checksum, other version number
    const std::uint32_t c = static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(other_version.data()), 32));
    other_version = patch_u32(other_version, 32, c);
  }
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  std::string bad_magic = good;
  bad_magic[0] = 'X';
  const struct {
    const char* what;
    std::string bytes;
    const char* message;
  } cases[] = {
      {"truncated to half", good.substr(0, good.size() / 2), "truncated"},
      {"truncated by one byte", good.substr(0, good.size() - 1), "truncated"},
      {"header only", good.substr(0, 36), "truncated"},
      {"empty", "", "not a pm2d checkpoint"},
      {"flipped byte", flipped, "checksum mismatch"},
      {"other format version", other_version, "format version 2, this pm2d reads version 1"},
      {"bad magic", bad_magic, "not a pm2d checkpoint"},
      {"trailing garbage", good + "xyz", "unexpected bytes after the last section"},
  };
  for (const auto& c : cases) expect_rejected(c.bytes, c.what, c.message, target, tst, before);
  // Every single-byte corruption of the header and of the first section headers is caught.
  for (std::size_t i = 0; i < 200; ++i) {
    std::string b = good;
    b[i] ^= 0x01;
    EXPECT_THROW(decode_checkpoint(b, "f", target, tst), CheckpointError) << "byte " << i;
  }
  EXPECT_EQ(state_hash(target), before);
}

TEST_F(Checkpoint, InterruptedRunWroteCheckpointsAndTheResumeCommand) {
  EXPECT_TRUE(fs::exists(ckpt(stopped_dir_, 300)));
  EXPECT_TRUE(fs::exists(ckpt(stopped_dir_, 600)));
  EXPECT_EQ(summary_key(stopped_dir_, "status"), "interrupted");
  const std::string log = slurp(kRoot / "stopped.log");
  EXPECT_NE(log.find("resume with: pm2d resume " + fs::absolute(stopped_dir_).string()), std::string::npos) << log;
  // The uninterrupted run keeps the newest `keep`; its last checkpoint marks completion.
  EXPECT_TRUE(fs::exists(ckpt(ref_dir_, 1200)));
  EXPECT_EQ(run_pm2d({"resume", ref_dir_.string(), "--quiet"}, kRoot / "done.log"), 0);
  EXPECT_EQ(summary_key(ref_dir_, "state_hash"), ref_.hash);
}

TEST_F(Checkpoint, SplitRunResumedAtOneAndTwoThreadsEqualsUninterrupted) {
  for (const char* threads : {"1", "2"}) {
    const fs::path d = stopped_copy(std::string("split-t") + threads);
    ASSERT_EQ(run_pm2d({"resume", d.string(), "--threads", threads, "--quiet"}, d.string() + ".log"), 0)
        << slurp(d.string() + ".log");
    EXPECT_EQ(summary_key(d, "status"), "completed");
    expect_same(ref_, outcome(d));
  }
}

TEST_F(Checkpoint, ResumeAfterACrashDropsRowsAndFramesWrittenAfterTheCheckpoint) {
  // The uninterrupted run, as if it had crashed just before its last checkpoints: curve.csv
  // and the VTK series already hold rows and frames past the newest remaining checkpoint.
  const fs::path d = kRoot / "crashed";
  fs::copy(ref_dir_, d, fs::copy_options::recursive);
  fs::remove(ckpt(d, 1200));
  fs::remove(ckpt(d, 900));
  fs::remove(d / "summary.json");
  ASSERT_EQ(run_pm2d({"resume", d.string(), "--threads", "2", "--quiet"}, kRoot / "crashed.log"), 0)
      << slurp(kRoot / "crashed.log");
  expect_same(ref_, outcome(d));
}

TEST_F(Checkpoint, SigtermWritesACheckpointThatResumesToTheSameState) {
  // A longer run (fine steps), killed once it has written its first curve rows.
  const fs::path d = kRoot / "sigterm", r = kRoot / "sigterm-ref";
  const std::vector<std::string> slow = {"--set", "loading.rate=2e-8", "--set", "run.max_steps=40000",
                                         "--set", "output.every_steps=2000", "--set", "output.vtk=false",
                                         "--set", "checkpoint.every_steps=0"};
  const pid_t pid = spawn_pm2d(case_args(d, slow), kRoot / "sigterm.log");
  const auto t0 = std::chrono::steady_clock::now();
  while (std::count(std::istreambuf_iterator<char>(*std::make_unique<std::ifstream>(d / "curve.csv")),
                    std::istreambuf_iterator<char>(), '\n') < 2 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGTERM);
  const int code = wait_code(pid);
  const std::string log = slurp(kRoot / "sigterm.log");
  ASSERT_EQ(code, 3) << "the run ended before the signal arrived? " << log;
  EXPECT_NE(log.find("interrupted by signal 15"), std::string::npos) << log;
  EXPECT_NE(log.find("pm2d resume " + fs::absolute(d).string()), std::string::npos) << log;
  EXPECT_EQ(summary_key(d, "status"), "interrupted");
  ASSERT_FALSE(list_checkpoints(d.string()).empty());
  ASSERT_EQ(run_pm2d({"resume", d.string(), "--threads", "2", "--quiet"}, kRoot / "sigterm-resume.log"), 0)
      << slurp(kRoot / "sigterm-resume.log");
  ASSERT_EQ(run_pm2d(case_args(r, slow), kRoot / "sigterm-ref.log"), 0);
  EXPECT_EQ(summary_key(d, "state_hash"), summary_key(r, "state_hash"));
  EXPECT_EQ(slurp(d / "curve.csv"), slurp(r / "curve.csv"));
}

TEST_F(Checkpoint, CorruptNewestCheckpointFallsBackToThePreviousOne) {
  const fs::path d = stopped_copy("fallback");
  std::string b = slurp(ckpt(d, 600));
  b[b.size() / 3] ^= 0x40;
  spit(ckpt(d, 600), b);
  ASSERT_EQ(run_pm2d({"resume", d.string(), "--quiet"}, kRoot / "fallback.log"), 0) << slurp(kRoot / "fallback.log");
  const std::string log = slurp(kRoot / "fallback.log");
  EXPECT_NE(log.find("checksum mismatch"), std::string::npos) << log;
  EXPECT_NE(log.find("falling back to the previous valid checkpoint"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(ckpt(d, 600).string() + ".rejected"));
  expect_same(ref_, outcome(d));
}

TEST_F(Checkpoint, NoValidCheckpointChangesNothing) {
  const fs::path d = stopped_copy("allbad");
  spit(ckpt(d, 600), slurp(ckpt(d, 600)).substr(0, 1000));  // truncated
  spit(ckpt(d, 300), slurp(ckpt(d, 300)).substr(0, 20));
  const auto before = snapshot(d);
  EXPECT_EQ(run_pm2d({"resume", d.string(), "--quiet"}, kRoot / "allbad.log"), 1);
  const std::string log = slurp(kRoot / "allbad.log");
  EXPECT_NE(log.find("truncated"), std::string::npos) << log;
  EXPECT_NE(log.find("no valid checkpoint"), std::string::npos) << log;
  EXPECT_TRUE(snapshot(d) == before) << "a failed resume changed the run folder";
}

TEST_F(Checkpoint, CheckpointOfAnotherCaseIsRefusedNamingTheKeys) {
  const fs::path d = stopped_copy("othercase");
  std::string toml = slurp(d / "case.resolved.toml");
  toml = std::regex_replace(toml, std::regex("\nseed = 7  #"), "\nseed = 8  #");
  toml = std::regex_replace(toml, std::regex("\ndamping = [0-9.e-]+"), "\ndamping = 0.5");
  spit(d / "case.resolved.toml", toml);
  const auto before = snapshot(d);
  EXPECT_EQ(run_pm2d({"resume", d.string(), "--quiet"}, kRoot / "othercase.log"), 1);
  const std::string log = slurp(kRoot / "othercase.log");
  EXPECT_NE(log.find("belongs to another case"), std::string::npos) << log;
  EXPECT_NE(log.find("run.seed"), std::string::npos) << log;
  EXPECT_NE(log.find("solver.damping"), std::string::npos) << log;
  EXPECT_TRUE(snapshot(d) == before);
}

TEST_F(Checkpoint, FailingWritesKeepThePreviousCheckpointAndAreReported) {
  // Writes from the 2nd on fail as on a full disk (ENOSPC half-way through the file).
  const std::vector<std::string> fault = {"PM2D_TEST_CHECKPOINT_FAIL_FROM=2"};
  const fs::path d = kRoot / "diskfull";
  ASSERT_EQ(run_pm2d(case_args(d), kRoot / "diskfull.log", fault), 0) << slurp(kRoot / "diskfull.log");
  const std::string log = slurp(kRoot / "diskfull.log");
  EXPECT_NE(log.find("warning: checkpoint at step 600 failed"), std::string::npos) << log;
  EXPECT_NE(log.find("No space left on device"), std::string::npos) << log;
  EXPECT_EQ(summary_key(d, "status"), "completed");
  EXPECT_NE(slurp(d / "summary.json").find("checkpoint write(s) failed"), std::string::npos);
  EXPECT_EQ(summary_key(d, "state_hash"), ref_.hash) << "a failed write does not disturb the run";
  const auto left = list_checkpoints(d.string());
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].first, 300u);
  for (const auto& e : fs::directory_iterator(d / "checkpoints"))
    EXPECT_EQ(e.path().filename().string().rfind(".ckpt", 0), std::string::npos) << "temp file left: " << e.path();
  // ... and it resumes from that one to the same end.
  fs::remove(d / "summary.json");
  ASSERT_EQ(run_pm2d({"resume", d.string(), "--quiet"}, kRoot / "diskfull-resume.log"), 0);
  expect_same(ref_, outcome(d));

  // Interrupted and the checkpoint cannot be written: not "interrupted (checkpoint written)".
  const fs::path e = kRoot / "diskfull-stop";
  EXPECT_EQ(run_pm2d(case_args(e, {"--stop-after-step", "600"}), kRoot / "diskfull-stop.log", fault), 1);
  EXPECT_NE(slurp(kRoot / "diskfull-stop.log").find("could not be written"), std::string::npos);
}

TEST_F(Checkpoint, KeepsTheNewestK) {
  const fs::path d = kRoot / "keep";
  ASSERT_EQ(run_pm2d(case_args(d, {"--set", "checkpoint.keep=2", "--set", "output.vtk=false"}), kRoot / "keep.log"), 0);
  const auto left = list_checkpoints(d.string());
  ASSERT_EQ(left.size(), 2u);
  EXPECT_EQ(left[0].first, 1200u);
  EXPECT_EQ(left[1].first, 900u);
  EXPECT_EQ(fs::path(left[0].second).filename().string(), "ckpt-000000001200.pm2d");
}

TEST_F(Checkpoint, InspectToolVerifiesChecksums) {
  const std::string tool = std::string(PM2D_SOURCE_DIR) + "/tools/inspect-checkpoint";
  const std::string env = std::string("PM2D_BINARY=") + PM2D_BINARY;
  auto run_tool = [&](const fs::path& f, const fs::path& log) {
    return std::system(fmt::format("{} {} '{}' > '{}' 2>&1", env, tool, f.string(), log.string()).c_str());
  };
  EXPECT_EQ(run_tool(ckpt(stopped_dir_, 600), kRoot / "inspect.log"), 0);
  const std::string out = slurp(kRoot / "inspect.log");
  for (const char* s : {"PM2DCKPT version 1", "step      600", "particles", "contacts", "wall_contacts",
                        "monitors", "result    valid"})
    EXPECT_NE(out.find(s), std::string::npos) << s << " in\n" << out;
  const fs::path bad = kRoot / "bad.pm2d";
  std::string b = slurp(ckpt(stopped_dir_, 600));
  b[b.size() / 2] ^= 1;  // inside the payload of a large section (the particles or contacts)
  spit(bad, b);
  EXPECT_NE(run_tool(bad, kRoot / "inspect-bad.log"), 0);
  EXPECT_NE(slurp(kRoot / "inspect-bad.log").find("MISMATCH"), std::string::npos) << slurp(kRoot / "inspect-bad.log");
}

TEST_F(Checkpoint, AdaptiveLoadingControlStateSurvivesTheSplit) {
  // The adaptive platen control carries state between steps (rate, smoothed ratio).
  const std::vector<std::string> adaptive = {"--set", "loading.mode=adaptive", "--set", "loading.rate_max=1e-5",
                                             "--set", "output.vtk=false"};
  const fs::path r = kRoot / "adaptive-ref", d = kRoot / "adaptive";
  ASSERT_EQ(run_pm2d(case_args(r, adaptive), kRoot / "adaptive-ref.log"), 0) << slurp(kRoot / "adaptive-ref.log");
  std::vector<std::string> stop = adaptive;
  stop.insert(stop.end(), {"--stop-after-step", "700"});
  ASSERT_EQ(run_pm2d(case_args(d, stop), kRoot / "adaptive.log"), 3) << slurp(kRoot / "adaptive.log");
  ASSERT_EQ(run_pm2d({"resume", d.string(), "--threads", "2", "--quiet"}, kRoot / "adaptive-resume.log"), 0)
      << slurp(kRoot / "adaptive-resume.log");
  EXPECT_EQ(summary_key(d, "state_hash"), summary_key(r, "state_hash"));
  EXPECT_EQ(slurp(d / "curve.csv"), slurp(r / "curve.csv"));
  EXPECT_NE(slurp(r / "curve.csv"), ref_.curve) << "the adaptive control changed nothing?";
}

TEST_F(Checkpoint, ReinforcedSplitRunResumedAtOneAndTwoThreadsEqualsUninterrupted) {
  const fs::path r = kRoot / "bars-ref", stopped = kRoot / "bars-stopped";
  ASSERT_EQ(run_pm2d(bar_args(r), kRoot / "bars-ref.log"), 0) << slurp(kRoot / "bars-ref.log");
  const std::string bars = slurp(r / "bars.csv"), curve = slurp(r / "curve.csv"), hash = summary_key(r, "state_hash");
  // A meaningful reference: links, one bars.csv row per curve row, a bar stress that changes.
  EXPECT_NE(summary_key(r, "bar_links"), "0");
  EXPECT_EQ(std::count(bars.begin(), bars.end(), '\n'), std::count(curve.begin(), curve.end(), '\n'));
  ASSERT_GT(std::count(bars.begin(), bars.end(), '\n'), 20);
  std::set<std::string> stresses;
  const auto bar_cells = csv_cells(bars);
  ASSERT_EQ(bar_cells[0].size(), 8u);
  EXPECT_EQ(bar_cells[0][4], "axial_stress_MPa") << "the original five columns come first";
  for (std::size_t i = 1; i < bar_cells.size(); ++i) stresses.insert(bar_cells[i][4]);
  EXPECT_GT(stresses.size(), 10u) << bars;
  // bar_profile.csv: 20 element rows per bars.csv row, at the same steps; its mid-span
  // element (11 of 20) is bars.csv's axial stress, digit for digit.
  const std::string profile = slurp(r / "bar_profile.csv");
  const auto prof_cells = csv_cells(profile);
  ASSERT_EQ(prof_cells.size() - 1, 20 * (bar_cells.size() - 1));
  for (std::size_t i = 1; i < bar_cells.size(); ++i) {
    const auto& mid = prof_cells[1 + 20 * (i - 1) + 10];
    EXPECT_EQ(mid[0], bar_cells[i][0]) << "step of row " << i;
    EXPECT_EQ(mid[3], "11");
    EXPECT_EQ(mid[7], bar_cells[i][4]) << "mid-span axial stress of row " << i;
  }

  ASSERT_EQ(run_pm2d(bar_args(stopped, {"--stop-after-step", "600"}), kRoot / "bars-stopped.log"), 3)
      << slurp(kRoot / "bars-stopped.log");
  {
    World w;
    RunState st;
    load_checkpoint(ckpt(stopped, 600).string(), w, st);
    ASSERT_TRUE(bars_of(w)) << "the checkpoint carries the frame module";
    EXPECT_GT(bars_of(w)->link.size(), 0);
  }
  auto expect_as_ref = [&](const fs::path& d) {
    EXPECT_EQ(summary_key(d, "status"), "completed");
    EXPECT_EQ(summary_key(d, "state_hash"), hash);
    EXPECT_TRUE(slurp(d / "curve.csv") == curve) << "curve.csv differs";
    EXPECT_TRUE(slurp(d / "bars.csv") == bars) << "bars.csv differs:\n--- uninterrupted\n" << bars << "--- resumed\n"
                                               << slurp(d / "bars.csv");
    EXPECT_TRUE(slurp(d / "bar_profile.csv") == profile) << "bar_profile.csv differs";
    EXPECT_TRUE(slurp(d / "mechanism.csv") == slurp(r / "mechanism.csv")) << "mechanism.csv (bar-level column) differs";
    for (const char* f : {"vtk/bars.pvd", "vtk/plates.pvd", "vtk/particles.pvd", "vtk/bars_000004.vtu",
                          "vtk/plates_000004.vtu"}) {
      EXPECT_FALSE(slurp(r / f).empty()) << f;
      EXPECT_TRUE(slurp(d / f) == slurp(r / f)) << f << " differs";
    }
  };
  for (const char* threads : {"1", "2"}) {
    const fs::path d = kRoot / (std::string("bars-split-t") + threads);
    fs::copy(stopped, d, fs::copy_options::recursive);
    ASSERT_EQ(run_pm2d({"resume", d.string(), "--threads", threads, "--quiet"}, d.string() + ".log"), 0)
        << slurp(d.string() + ".log");
    expect_as_ref(d);
  }
  // Crashed after writing rows, bar rows and frames past its newest remaining checkpoint.
  const fs::path c = kRoot / "bars-crashed";
  fs::copy(r, c, fs::copy_options::recursive);
  fs::remove(ckpt(c, 1200));
  fs::remove(ckpt(c, 900));
  fs::remove(c / "summary.json");
  ASSERT_EQ(run_pm2d({"resume", c.string(), "--threads", "2", "--quiet"}, kRoot / "bars-crashed.log"), 0)
      << slurp(kRoot / "bars-crashed.log");
  expect_as_ref(c);
  // A run begun before bars.csv had its whole-bar columns (five columns, no bar_profile.csv)
  // continues its file in the layout it began with.
  {
    auto five = [](const std::string& text) {
      std::string out;
      for (const auto& row : csv_cells(text)) {
        for (std::size_t k = 0; k < 5; ++k) out += (k ? "," : "") + row[k];
        out += "\n";
      }
      return out;
    };
    const fs::path old = kRoot / "bars-legacy";
    fs::copy(stopped, old, fs::copy_options::recursive);
    std::ofstream(old / "bars.csv", std::ios::trunc) << five(slurp(stopped / "bars.csv"));
    fs::remove(old / "bar_profile.csv");
    ASSERT_EQ(run_pm2d({"resume", old.string(), "--threads", "2", "--quiet"}, kRoot / "bars-legacy.log"), 0)
        << slurp(kRoot / "bars-legacy.log");
    EXPECT_EQ(summary_key(old, "state_hash"), hash);
    EXPECT_TRUE(slurp(old / "bars.csv") == five(bars)) << slurp(old / "bars.csv");
    EXPECT_FALSE(fs::exists(old / "bar_profile.csv"));
  }
  // Run again over the reference: bars.csv is replaced, not appended to.
  ASSERT_EQ(run_pm2d(bar_args(r, {"--overwrite"}), kRoot / "bars-again.log"), 0) << slurp(kRoot / "bars-again.log");
  expect_as_ref(r);
}

TEST_F(Checkpoint, NewRunIntoAFolderHoldingARunIsRefused) {
  // A completed run: nothing to resume; --overwrite or another folder.
  const fs::path d = kRoot / "rerun";
  fs::copy(ref_dir_, d, fs::copy_options::recursive);
  const auto before = snapshot(d);
  EXPECT_EQ(run_pm2d(case_args(d), kRoot / "rerun.log"), 2);
  const std::string log = slurp(kRoot / "rerun.log");
  for (const std::string& s : {d.string(), std::string("already holds a run"), std::string("curve.csv"),
                              std::string("checkpoints/"), std::string("completed at step 1200"),
                              std::string("--overwrite")})
    EXPECT_NE(log.find(s), std::string::npos) << s << " in\n" << log;
  EXPECT_EQ(log.find("pm2d resume"), std::string::npos) << "a completed run has nothing to resume:\n" << log;
  EXPECT_TRUE(snapshot(d) == before) << "a refused run changed the folder";

  // An interrupted one: the message says how to continue it.
  const fs::path s = stopped_copy("rerun-stopped");
  const auto before_s = snapshot(s);
  EXPECT_EQ(run_pm2d(case_args(s), kRoot / "rerun-stopped.log"), 2);
  const std::string log_s = slurp(kRoot / "rerun-stopped.log");
  EXPECT_NE(log_s.find("interrupted at step 600"), std::string::npos) << log_s;
  EXPECT_NE(log_s.find("continue that run with: pm2d resume " + fs::absolute(s).string()), std::string::npos) << log_s;
  EXPECT_TRUE(snapshot(s) == before_s);

  // A folder without run outputs (a case.resolved.toml left by a case error, other files) is fine.
  const fs::path e = kRoot / "rerun-empty";
  fs::create_directories(e);
  spit(e / "case.resolved.toml", "left by a run that stopped at a case error\n");
  spit(e / "notes.txt", "mine\n");
  ASSERT_EQ(run_pm2d(case_args(e, {"--set", "output.vtk=false"}), kRoot / "rerun-empty.log"), 0)
      << slurp(kRoot / "rerun-empty.log");
  EXPECT_EQ(summary_key(e, "state_hash"), ref_.hash);
  EXPECT_EQ(slurp(e / "notes.txt"), "mine\n");
}

TEST_F(Checkpoint, OverwriteReplacesTheEarlierRunAndNothingElse) {
  const fs::path d = stopped_copy("overwrite");
  // Files of the earlier run that the new one would not rewrite itself, and files of the user.
  fs::copy_file(ckpt(d, 600), ckpt(d, 5000));
  spit(ckpt(d, 300).string() + ".rejected", "x");
  fs::copy_file(d / "vtk" / "particles_000000.vtu", d / "vtk" / "particles_000042.vtu");
  spit(d / "notes.txt", "mine\n");
  spit(d / "vtk" / "view.pvsm", "mine\n");
  ASSERT_EQ(run_pm2d(case_args(d, {"--overwrite"}), kRoot / "overwrite.log"), 0) << slurp(kRoot / "overwrite.log");
  expect_same(ref_, outcome(d));
  EXPECT_EQ(summary_key(d, "status"), "completed");
  std::vector<std::uint64_t> steps;
  for (const auto& [step, path] : list_checkpoints(d.string())) steps.push_back(step);
  EXPECT_EQ(steps, (std::vector<std::uint64_t>{1200, 900, 600, 300}));
  EXPECT_FALSE(fs::exists(ckpt(d, 300).string() + ".rejected"));
  EXPECT_FALSE(fs::exists(d / "vtk" / "particles_000042.vtu"));
  EXPECT_EQ(slurp(d / "notes.txt"), "mine\n");
  EXPECT_EQ(slurp(d / "vtk" / "view.pvsm"), "mine\n");
}

// docs/model.md §5: a run stopped by the stability guard writes the diverged state for diagnosis,
// under a name resume never takes, and keeps its last good checkpoint for resume.
TEST_F(Checkpoint, UnstableRunWritesADiagnosisCheckpointAndKeepsTheLastGoodOne) {
  const fs::path d = kRoot / "unstable";
  // Density scaling at s = 1: beyond what the translation–rotation coupling allows (docs/model.md
  // §2.6), caught by the guard at its first check (step 100); a checkpoint every 50 steps
  // gives a good one before.
  ASSERT_EQ(run_pm2d(case_args(d, {"--set", "solver.safety=1", "--set", "checkpoint.every_steps=50",
                                   "--set", "output.vtk=false"}),
                     kRoot / "unstable.log"), 4)  // 4: the simulation failed
      << slurp(kRoot / "unstable.log");
  EXPECT_EQ(summary_key(d, "status"), "failed");
  const std::string msg = slurp(d / "summary.json");
  EXPECT_NE(msg.find("step"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unstable-"), std::string::npos) << "the message names the diagnosis file: " << msg;
  std::vector<fs::path> diag;
  for (const auto& e : fs::directory_iterator(d / "checkpoints"))
    if (e.path().filename().string().rfind("unstable-", 0) == 0) diag.push_back(e.path());
  ASSERT_EQ(diag.size(), 1u);
  // The diagnosis file is a readable checkpoint (inspect-checkpoint accepts it) ...
  EXPECT_EQ(run_pm2d({"inspect-checkpoint", diag[0].string()}, kRoot / "unstable-inspect.log"), 0)
      << slurp(kRoot / "unstable-inspect.log");
  // ... but not one resume takes: it continues from the last good ckpt-*.pm2d, before the
  // divergence.
  const auto good = list_checkpoints(d.string());
  ASSERT_FALSE(good.empty()) << "a checkpoint was due before the guard stopped the run";
  for (const auto& [step, path] : good) EXPECT_EQ(fs::path(path).filename().string().rfind("ckpt-", 0), 0u) << path;
  EXPECT_LT(good.front().first, std::stoull(diag[0].filename().string().substr(9, 12)));
  // A new run over it is refused as for any earlier run, and --overwrite clears the file too.
  EXPECT_EQ(run_pm2d(case_args(d, {"--set", "output.vtk=false"}), kRoot / "unstable-again.log"), 2);
  EXPECT_EQ(run_pm2d(case_args(d, {"--set", "output.vtk=false", "--overwrite"}), kRoot / "unstable-over.log"), 0)
      << slurp(kRoot / "unstable-over.log");
  EXPECT_FALSE(fs::exists(diag[0]));
}

TEST_F(Checkpoint, NewContactsSplitRunResumedAtOneAndTwoThreadsEqualsUninterrupted) {
  // materials.new_contacts: the candidate lists, their shear history and the reference state
  // of the last rebuild travel in the checkpoint, so the resumed run rebuilds at the same
  // steps and ends bitwise where the uninterrupted one does.
  // Crushed to 24 % strain (4.8 mm of 20 mm): new contacts carry force from ≈ step 900 on.
  const std::vector<std::string> nc = {"--set", "materials.new_contacts=true", "--set", "loading.rate=4e-6",
                                       "--set", "loading.max_disp=0.008", "--set", "loading.stop_fraction=0"};
  std::vector<std::string> nc_stop = nc;
  nc_stop.insert(nc_stop.end(), {"--stop-after-step", "900"});
  const fs::path r = kRoot / "newc-ref", stopped = kRoot / "newc-stopped";
  ASSERT_EQ(run_pm2d(case_args(r, nc), kRoot / "newc-ref.log"), 0) << slurp(kRoot / "newc-ref.log");
  EXPECT_NE(summary_key(r, "pairs_in_contact"), "0") << "new contacts carry force at the end";
  ASSERT_EQ(run_pm2d(case_args(stopped, nc_stop), kRoot / "newc-stopped.log"), 3) << slurp(kRoot / "newc-stopped.log");
  {
    World w;
    RunState st;
    load_checkpoint(ckpt(stopped, 900).string(), w, st);
    ASSERT_TRUE(newc_of(w)) << "the checkpoint carries the new-contact lists";
    EXPECT_GT(newc_of(w)->active_pairs() + newc_of(w)->active_walls(), 0u) << "and some are in contact at the split";
    EXPECT_GT(newc_of(w)->rebuilds(), 0u);
  }
  const Outcome want = outcome(r);
  for (const char* threads : {"1", "2"}) {
    const fs::path d = kRoot / (std::string("newc-split-t") + threads);
    fs::copy(stopped, d, fs::copy_options::recursive);
    ASSERT_EQ(run_pm2d({"resume", d.string(), "--threads", threads, "--quiet"}, d.string() + ".log"), 0)
        << slurp(d.string() + ".log");
    expect_same(want, outcome(d));
    // The new contacts' own VTK series (segments of the contacts carrying force).
    for (const char* f : {"vtk/new-contacts.pvd", "vtk/new-contacts_000004.vtu"}) {
      EXPECT_FALSE(slurp(r / f).empty()) << f;
      EXPECT_TRUE(slurp(d / f) == slurp(r / f)) << f << " differs";
    }
  }
  const std::string last = slurp(r / "vtk" / "new-contacts_000004.vtu");
  EXPECT_NE(last.find("normal_force"), std::string::npos);
  EXPECT_EQ(last.find("NumberOfCells=\"0\""), std::string::npos) << "the last frame shows contacts";
}
