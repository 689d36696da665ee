// Randomised robustness of the pm2d binary (PM2D_BINARY) against bad input, with fixed seeds
// so that a failure is reproducible:
// - MutatedCaseFilesNeverCrash: the case files cases/calibration/mortar.toml and
//   cases/quick/tiny.toml, each mutated at random (lines deleted or duplicated, values
//   retyped or nested, tokens truncated, random bytes inserted, '=' swapped for ':'), go
//   through `pm2d info`: the exit code is 0, 1 or 2 (never a signal, never a hang) and a
//   refusal says on stderr which file is wrong.
// - CorruptedCheckpointsNeverCrash: copies of a real checkpoint, corrupted at random (bytes
//   flipped or overwritten, truncated, extended; in half of them the crcs are recomputed so
//   that only the content is wrong, and sections may be dropped, repeated or swapped), go
//   through `pm2d inspect-checkpoint` and `pm2d resume` of a run folder holding only that
//   checkpoint: no signal, no hang; a refusal with a message, or a valid resume.
// Each child runs under a time limit (killed by its pid on expiry, counted as a failure).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "fuzz/checkpoint_bytes.hpp"
#include "support.hpp"

using namespace pm2d::testing;
namespace fs = std::filesystem;

namespace {

const fs::path kRoot = fs::temp_directory_path() / fmt::format("pm2d-robustness-test-{}", ::getpid());


struct Outcome {
  int code = 0;            ///< exit code, or 128 + signal
  bool signalled = false;
  bool timed_out = false;
  std::string out, err;
};

/// Runs pm2d ARGS with stdout and stderr captured; kills it (by pid) after LIMIT seconds.
Outcome pm2d(const std::vector<std::string>& args, double limit) {
  static int n = 0;
  const fs::path out = kRoot / fmt::format("cmd-{}.out", ++n), err = kRoot / fmt::format("cmd-{}.err", n);
  const pid_t pid = spawn_pm2d(args, out, err);
  Outcome o;
  int st = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit);
  for (;;) {
    const pid_t r = ::waitpid(pid, &st, WNOHANG);
    if (r == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      o.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  o.signalled = !o.timed_out && WIFSIGNALED(st);
  o.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  o.out = slurp(out);
  o.err = slurp(err);
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(err, ec);
  return o;
}

std::string histogram(const std::map<int, int>& h) {
  std::string s;
  for (const auto& [code, n] : h) s += fmt::format(" {}:{}", code, n);
  return s;
}
std::string excerpt(const std::string& s, std::size_t n = 600) {
  std::string e = s.substr(0, n);
  for (char& c : e)
    if (static_cast<unsigned char>(c) < 32 && c != '\n') c = '?';
  return e;
}

class Robustness : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { fs::create_directories(kRoot); }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(kRoot, ec);
  }
};

// --- (a) mutated case files ----------------------------------------------------------------

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}
std::string join_lines(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& l : v) s += l + "\n";
  return s;
}

/// One random mutation of the case text LINES; returns what it did.
std::string mutate_case(std::vector<std::string>& lines, std::mt19937_64& rng) {
  auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  if (lines.empty()) lines.push_back("");
  // Lines holding `key = value` (the ones worth retyping).
  std::vector<std::size_t> kv;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto eq = lines[i].find('=');
    if (eq != std::string::npos && lines[i][0] != '#' && lines[i][0] != '[') kv.push_back(i);
  }
  auto value_of = [&](std::size_t i, std::string& key, std::string& comment) {
    const std::string& l = lines[i];
    const auto eq = l.find('=');
    key = l.substr(0, eq + 1);
    std::string v = l.substr(eq + 1);
    const auto hash = v.find('#');
    comment = hash == std::string::npos ? "" : v.substr(hash);
    if (hash != std::string::npos) v = v.substr(0, hash);
    return v;
  };
  static const char* kRetype[] = {" \"text\"", " true", " false", " [1, 2, 3]", " []", " {x = 1}", " {}",
                                  " \"\"", " -1", " 0", " nan", " inf", " -inf", " 1e308", " -0.0",
                                  " 99999999999999999999999", " 1979-05-27T07:32:00Z", " 0x7fffffff",
                                  " \"unterminated", " [1, \"a\"]", " 'lit'", " 1__0", " +1e-400"};
  const int op = std::uniform_int_distribution<int>(0, 7)(rng);
  switch (op) {
    case 0: {
      const std::size_t i = pick(lines.size());
      lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(i));
      return fmt::format("delete line {}", i + 1);
    }
    case 1: {
      const std::size_t i = pick(lines.size());
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(i), lines[i]);
      return fmt::format("duplicate line {}", i + 1);
    }
    case 2:
    case 3: {
      if (kv.empty()) return "no value to retype";
      const std::size_t i = kv[pick(kv.size())];
      std::string key, comment;
      const std::string v = value_of(i, key, comment);
      std::string nv;
      if (op == 2) {
        nv = kRetype[pick(std::size(kRetype))];
      } else {
        static const char* kNest[] = {" [[[{}]]]", " {{a={{b={}}}}}", " [{}]", " {{v = {}}}", " [{}, {}]"};
        const std::string trimmed = v.empty() ? "1" : v;
        nv = fmt::format(fmt::runtime(kNest[pick(std::size(kNest))]), trimmed, trimmed);
      }
      lines[i] = key + nv + (comment.empty() ? "" : " " + comment);
      return fmt::format("line {}: value '{}' -> '{}'", i + 1, v, nv);
    }
    case 4: {  // truncate a token: cut the line somewhere
      const std::size_t i = pick(lines.size());
      if (lines[i].empty()) return "truncate an empty line";
      const std::size_t at = pick(lines[i].size());
      lines[i].resize(at);
      return fmt::format("truncate line {} at {}", i + 1, at);
    }
    case 5: {  // random bytes into a line
      const std::size_t i = pick(lines.size());
      const std::size_t at = lines[i].empty() ? 0 : pick(lines[i].size() + 1);
      std::string b(1 + pick(6), '\0');
      for (char& c : b) c = static_cast<char>(pick(256));
      lines[i].insert(at, b);
      return fmt::format("{} random bytes into line {} at {}", b.size(), i + 1, at);
    }
    case 6: {
      if (kv.empty()) return "no '=' to swap";
      const std::size_t i = kv[pick(kv.size())];
      lines[i][lines[i].find('=')] = ':';
      return fmt::format("'=' -> ':' in line {}", i + 1);
    }
    default: {  // a table header damaged or repeated
      std::vector<std::size_t> hdr;
      for (std::size_t i = 0; i < lines.size(); ++i)
        if (!lines[i].empty() && lines[i][0] == '[') hdr.push_back(i);
      if (hdr.empty()) return "no table header";
      const std::size_t i = hdr[pick(hdr.size())];
      static const char* kHdr[] = {"[{}]", "[[{}]]", "{}", "[{}.x]", "[{}"};
      const std::string name = lines[i].substr(1, lines[i].find(']') == std::string::npos ? std::string::npos
                                                                                         : lines[i].find(']') - 1);
      lines[i] = fmt::format(fmt::runtime(kHdr[pick(std::size(kHdr))]), name);
      return fmt::format("header line {} -> '{}'", i + 1, lines[i]);
    }
  }
}

TEST_F(Robustness, MutatedCaseFilesNeverCrash) {
  constexpr int kPerCase = 200;
  std::mt19937_64 rng(0x5eed'ca5e'0001ull);
  std::map<int, int> hist;
  int tried = 0, failures = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* rel : {"calibration/mortar.toml", "quick/tiny.toml"}) {
    const std::string base = slurp(case_path(rel));
    ASSERT_FALSE(base.empty()) << rel;
    for (int k = 0; k < kPerCase; ++k) {
      std::vector<std::string> lines = split_lines(base);
      std::string what;
      const int n_ops = 1 + static_cast<int>(rng() % 3);
      for (int j = 0; j < n_ops; ++j) what += (j ? "; " : "") + mutate_case(lines, rng);
      const std::string text = join_lines(lines);
      const fs::path file = kRoot / fmt::format("mutant-{}.toml", tried);
      spit(file, text);
      const Outcome o = pm2d({"info", file.string()}, 10);
      ++tried;
      ++hist[o.timed_out ? -1 : o.code];
      const bool ok_code = !o.timed_out && !o.signalled && (o.code == 0 || o.code == 1 || o.code == 2);
      const bool ok_msg = o.code == 0 || o.err.find(file.string()) != std::string::npos;
      if (!ok_code || !ok_msg) {
        ++failures;
        ADD_FAILURE() << rel << " mutation #" << k << " (" << what << "): "
                      << (o.timed_out ? "timed out" : fmt::format("exit {}", o.code))
                      << (ok_msg ? "" : ", stderr does not name the file") << "\nstderr: " << excerpt(o.err)
                      << "\nmutated file:\n" << excerpt(text, 2000);
      } else {
        std::error_code ec;
        fs::remove(file, ec);
      }
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("mutated case files: {} tried in {:.1f} s, {} failed; exit codes (-1 = timeout):{}\n", tried, secs,
             failures, histogram(hist));
  EXPECT_GT(hist[1], tried / 4) << "most mutations should be refused as bad input";
  EXPECT_GT(hist[0], 0) << "some mutations (comments, defaults) should still load";
}

// --- (b) corrupted checkpoints ---------------------------------------------------------------

using namespace pm2d::ckpt_bytes;  // crc, load, store

/// A checkpoint taken apart (format of src/io/checkpoint.hpp): the 32 header bytes before
/// their crc, and each section's tag and payload.
struct Parsed {
  std::string head;
  std::vector<std::pair<std::string, std::string>> sections;
};
Parsed parse(const std::string& b) {
  Parsed p;
  p.head = b.substr(0, 32);
  std::size_t pos = 36;
  for (std::uint32_t k = 0, n = load<std::uint32_t>(b, 20); k < n; ++k) {
    const auto tl = load<std::uint32_t>(b, pos);
    std::string tag = b.substr(pos + 4, tl);
    const auto size = load<std::uint64_t>(b, pos + 4 + tl);
    p.sections.emplace_back(tag, b.substr(pos + 4 + tl + 16, size));
    pos += 4 + tl + 16 + size;
  }
  return p;
}
/// Writes P back with every count, length and crc consistent with its content.
std::string encode(Parsed p) {
  store<std::uint32_t>(p.head, 20, static_cast<std::uint32_t>(p.sections.size()));
  std::string out = p.head;
  const std::uint32_t hc = crc(out, 0, 32);
  out.append(reinterpret_cast<const char*>(&hc), 4);
  for (const auto& [tag, payload] : p.sections) {
    const std::size_t start = out.size();
    const auto tl = static_cast<std::uint32_t>(tag.size());
    const auto size = static_cast<std::uint64_t>(payload.size());
    const std::uint32_t pc = crc(payload, 0, payload.size());
    out.append(reinterpret_cast<const char*>(&tl), 4);
    out += tag;
    out.append(reinterpret_cast<const char*>(&size), 8);
    out.append(reinterpret_cast<const char*>(&pc), 4);
    const std::uint32_t sc = crc(out, start, out.size() - start);
    out.append(reinterpret_cast<const char*>(&sc), 4);
    out += payload;
  }
  return out;
}

/// Corrupts S in place: bytes flipped, overwritten (random or boundary values), removed,
/// inserted, the end cut or extended. Returns what it did.
std::string damage(std::string& s, std::mt19937_64& rng, bool aligned_values) {
  auto pick = [&](std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  const int op = std::uniform_int_distribution<int>(0, aligned_values ? 6 : 5)(rng);
  switch (op) {
    case 0: {
      const int flips = 1 + static_cast<int>(pick(8));
      for (int k = 0; k < flips && !s.empty(); ++k) s[pick(s.size())] ^= static_cast<char>(1u << pick(8));
      return fmt::format("{} bit flips", flips);
    }
    case 1: {
      if (s.empty()) return "nothing to overwrite";
      const std::size_t at = pick(s.size()), n = std::min<std::size_t>(1 + pick(64), s.size() - at);
      for (std::size_t k = 0; k < n; ++k) s[at + k] = static_cast<char>(pick(256));
      return fmt::format("{} random bytes at {}", n, at);
    }
    case 2: {
      if (s.empty()) return "nothing to fill";
      const std::size_t at = pick(s.size()), n = std::min<std::size_t>(1 + pick(256), s.size() - at);
      std::memset(s.data() + at, pick(2) ? 0xff : 0, n);
      return fmt::format("{} bytes filled at {}", n, at);
    }
    case 3: {
      const std::size_t n = pick(s.size() + 1);
      s.resize(n);
      return fmt::format("cut to {} bytes", n);
    }
    case 4: {
      const std::size_t n = 1 + pick(300);
      for (std::size_t k = 0; k < n; ++k) s.push_back(static_cast<char>(pick(256)));
      return fmt::format("extended by {} bytes", n);
    }
    case 5: {
      const std::size_t at = pick(s.size() + 1);
      if (pick(2) && at < s.size()) {
        const std::size_t n = std::min<std::size_t>(1 + pick(40), s.size() - at);
        s.erase(at, n);
        return fmt::format("{} bytes removed at {}", n, at);
      }
      const std::size_t n = 1 + pick(40);
      std::string b(n, '\0');
      for (char& c : b) c = static_cast<char>(pick(256));
      s.insert(at, b);
      return fmt::format("{} bytes inserted at {}", n, at);
    }
    default: {  // a boundary value over an aligned 1/2/4/8-byte field: counts, indices, enums
      static const std::size_t kWidth[] = {1, 2, 4, 8};
      const std::size_t w = kWidth[pick(4)];
      if (s.size() < w) return "too short for a value";
      const std::size_t at = pick(s.size() / w) * w;
      static const std::uint64_t kValues[] = {0, 1, 2, 3, 5, 7, 8, 255, 256, 65535, 0x7fffffffull, 0x80000000ull,
                                              0xffffffffull, 0x7fffffffffffffffull, ~0ull, ~1ull, 1000000};
      const std::uint64_t v = pick(4) == 0 ? rng() : kValues[pick(std::size(kValues))];
      std::memcpy(s.data() + at, &v, w);  // little-endian: the low bytes
      return fmt::format("{}-byte value {:#x} at {}", w, v, at);
    }
  }
}

TEST_F(Robustness, CorruptedCheckpointsNeverCrash) {
  constexpr int kCorruptions = 200;
  const fs::path run = kRoot / "run";
  const Outcome made = pm2d({"run", case_path("calibration/mortar.toml"), "--out", run.string(), "--quiet", "--set",
                             "run.max_steps=200", "--set", "checkpoint.every_steps=100", "--set", "output.vtk=false"},
                            120);
  ASSERT_EQ(made.code, 0) << made.err;
  const fs::path ck_name = "ckpt-000000000100.pm2d";  // the mid-run one: a valid resume runs on
  const std::string good = slurp(run / "checkpoints" / ck_name);
  ASSERT_GT(good.size(), 1000u);
  const Parsed pristine = parse(good);
  ASSERT_EQ(encode(pristine), good) << "the test's reading of the checkpoint format is out of date";
  // The folder to copy for every resume: everything but the checkpoints.
  const fs::path base = kRoot / "base";
  fs::create_directories(base / "checkpoints");
  for (const auto& e : fs::directory_iterator(run))
    if (e.is_regular_file() && e.path().filename() != ".pm2d.lock") fs::copy_file(e.path(), base / e.path().filename());

  std::mt19937_64 rng(0x5eed'c4ec'0002ull);
  std::map<int, int> hist_inspect, hist_resume;
  int crc_valid = 0, failures = 0, accepted = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < kCorruptions; ++k) {
    std::string bytes, what;
    const bool fix_crc = k % 2 == 1;
    if (!fix_crc) {
      bytes = good;
      what = "raw: " + damage(bytes, rng, false);
    } else {
      ++crc_valid;
      Parsed p = pristine;
      auto& secs = p.sections;
      const int op = static_cast<int>(rng() % 12);
      if (op == 0 && secs.size() > 1) {
        const std::size_t i = rng() % secs.size();
        what = "crc-valid: section '" + secs[i].first + "' dropped";
        secs.erase(secs.begin() + static_cast<std::ptrdiff_t>(i));
      } else if (op == 1) {
        const std::size_t i = rng() % secs.size();
        what = "crc-valid: section '" + secs[i].first + "' repeated";
        secs.insert(secs.begin() + static_cast<std::ptrdiff_t>(i), secs[i]);
      } else if (op == 2 && secs.size() > 1) {
        const std::size_t i = rng() % (secs.size() - 1);
        what = "crc-valid: sections '" + secs[i].first + "' and '" + secs[i + 1].first + "' swapped";
        std::swap(secs[i], secs[i + 1]);
      } else if (op == 3) {
        const std::uint64_t step = rng() % 2 ? rng() : 100 + rng() % 3 - 1;
        store<std::uint64_t>(p.head, 24, step);
        what = fmt::format("crc-valid: header step {}", step);
      } else if (op <= 8) {
        // One element of one column of a field-table store (the layout of write_columns):
        // an index, a count, an enum or a value overwritten with a boundary value.
        static const char* kStores[] = {"particles", "contacts", "wall_contacts"};
        const std::string want = kStores[rng() % 3];
        auto it = std::find_if(secs.begin(), secs.end(), [&](const auto& x) { return x.first == want; });
        ASSERT_NE(it, secs.end()) << want;
        std::string& pl = it->second;
        struct Col { std::string name; std::uint32_t elem; std::size_t at; };
        std::vector<Col> cols, small;
        const auto rows = load<std::uint64_t>(pl, 0);
        std::size_t q = 12;
        for (std::uint32_t c = 0, nc = load<std::uint32_t>(pl, 8); c < nc; ++c) {
          const auto len = load<std::uint64_t>(pl, q);
          Col col{pl.substr(q + 8, len), load<std::uint32_t>(pl, q + 8 + len), q + 8 + len + 12};
          q = col.at + col.elem * rows;
          cols.push_back(col);
          if (col.elem <= 4) small.push_back(col);
        }
        ASSERT_TRUE(rows > 0 && !cols.empty()) << want;
        const Col& col = !small.empty() && rng() % 4 != 0 ? small[rng() % small.size()] : cols[rng() % cols.size()];
        const std::size_t row = rng() % rows;
        static const std::uint64_t kValues[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 16, 127, 128, 255, 0x7fff, 0x8000,
                                                0xffff, 0x7fffffff, 0x80000000, 0xffffffff, ~0ull};
        std::uint64_t v = rng() % 4 == 0 ? rng() : kValues[rng() % std::size(kValues)];
        if (rng() % 5 == 0) v = rows + rng() % 3 - 1;  // just past the store
        std::memcpy(pl.data() + col.at + row * col.elem, &v, std::min<std::size_t>(col.elem, 8));
        what = fmt::format("crc-valid: {}.{}[{}] = {:#x}", want, col.name, row, v);
      } else {
        // The payload of one section; the bigger stores get more of the hits.
        const std::size_t i = rng() % 3 == 0 ? rng() % secs.size() : [&] {
          std::uint64_t total = 0;
          for (const auto& s : secs) total += s.second.size();
          std::uint64_t at = rng() % total;
          std::size_t j = 0;
          while (at >= secs[j].second.size()) at -= secs[j++].second.size();
          return j;
        }();
        what = "crc-valid: section '" + secs[i].first + "': " + damage(secs[i].second, rng, true);
        if (rng() % 4 == 0) what += ", " + damage(secs[i].second, rng, true);
      }
      bytes = encode(std::move(p));
    }
    const fs::path dir = kRoot / fmt::format("corrupt-{}", k);
    fs::copy(base, dir, fs::copy_options::recursive);
    spit(dir / "checkpoints" / ck_name, bytes);

    const Outcome in = pm2d({"inspect-checkpoint", (dir / "checkpoints" / ck_name).string()}, 15);
    const Outcome re = pm2d({"resume", dir.string(), "--quiet"}, 30);
    ++hist_inspect[in.timed_out ? -1 : in.code];
    ++hist_resume[re.timed_out ? -1 : re.code];
    std::vector<std::string> bad;
    if (in.timed_out || in.signalled || (in.code != 0 && in.code != 1))
      bad.push_back(in.timed_out ? "inspect-checkpoint timed out" : fmt::format("inspect-checkpoint exit {}", in.code));
    else if (in.code == 1 && in.out.find("INVALID") == std::string::npos && in.out.find("error") == std::string::npos)
      bad.push_back("inspect-checkpoint refused without saying why");
    if (re.timed_out || re.signalled || re.code == 3 || re.code > 4)
      bad.push_back(re.timed_out ? "resume timed out" : fmt::format("resume exit {}", re.code));
    else if (re.code != 0 && re.err.empty())
      bad.push_back("resume refused without a message");
    if (in.code == 1 && re.code == 0) bad.push_back("resume accepted a checkpoint that inspect-checkpoint rejects");
    accepted += re.code == 0;
    if (!bad.empty()) {
      ++failures;
      std::string why;
      for (const auto& b : bad) why += (why.empty() ? "" : "; ") + b;
      ADD_FAILURE() << "corruption #" << k << " (" << what << "): " << why << "\ninspect-checkpoint:\n"
                    << excerpt(in.out + in.err, 1500) << "\nresume stderr:\n" << excerpt(re.err, 1500);
      spit(kRoot / fmt::format("failed-{}.pm2d", k), bytes);
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("corrupted checkpoints: {} tried ({} with valid crcs) in {:.1f} s, {} failed, {} resumed; "
             "exit codes (-1 = timeout) inspect-checkpoint:{}, resume:{}\n",
             kCorruptions, crc_valid, secs, failures, accepted, histogram(hist_inspect), histogram(hist_resume));
  EXPECT_GT(hist_inspect[1], kCorruptions / 2) << "most corruptions should be detected";
}

}  // namespace
