// The standalone driver of a fuzz target (fuzz.hpp), for builds without libFuzzer (GCC):
//
//   fuzz_<target> [--iterations N] [--seed S] [FILE...]
//
// Runs every seed (FILEs, else the target's own seeds()) unchanged, then N inputs, each a seed
// (round robin) changed by 1–4 pseudo-random mutations drawn from a generator seeded with S:
// the same inputs on every run and machine. A crash (signal) writes the input to
// fuzz-crash-<target>.bin in the current folder and says so before the process dies; the
// file reproduces it (`fuzz_<target> --iterations 0 fuzz-crash-<target>.bin`, or the
// libFuzzer binary given the file).
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz.hpp"

namespace fs = std::filesystem;

namespace {

/// splitmix64: small, fast and the same everywhere (std:: distributions are not).
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

/// One mutation of S (libFuzzer's repertoire, plus dictionary tokens and TOML-aware value
/// replacement, since most pm2d inputs are text or framed binary).
void mutate_once(std::string& s, Rng& r, const std::vector<std::string>& dict, const std::vector<std::string>& seeds) {
  static const std::uint64_t kValues[] = {0,          1,          2,          3,          7,
                                          8,          16,         127,        128,        255,
                                          256,        0x7fff,     0x8000,     0xffff,     0x7fffffffull,
                                          0x80000000, 0xffffffff, ~0ull,      ~1ull,      0x7fffffffffffffffull,
                                          0x8000000000000000ull};
  const std::size_t n = s.size();
  switch (r.below(11)) {
    case 0:  // flip a bit
      if (n) s[r.below(n)] ^= static_cast<char>(1u << r.below(8));
      return;
    case 1:  // a random byte
      if (n) s[r.below(n)] = static_cast<char>(r.below(256));
      return;
    case 2: {  // insert random bytes
      std::string b(1 + r.below(8), '\0');
      for (char& c : b) c = static_cast<char>(r.below(256));
      s.insert(r.below(n + 1), b);
      return;
    }
    case 3:  // erase a range
      if (n) {
        const std::size_t at = r.below(n);
        s.erase(at, 1 + r.below(std::min<std::size_t>(32, n - at)));
      }
      return;
    case 4:  // insert a dictionary token
    case 5:
      if (!dict.empty()) s.insert(r.below(n + 1), dict[r.below(dict.size())]);
      return;
    case 6: {  // replace a value (the text after an '=' up to the end of its line) by a token
      if (dict.empty() || !n) return;
      const std::size_t eq = s.find('=', r.below(n));
      if (eq == std::string::npos) return;
      const std::size_t end = std::min(s.find('\n', eq), s.size());
      s.replace(eq + 1, end - eq - 1, " " + dict[r.below(dict.size())]);
      return;
    }
    case 7: {  // a boundary value over 1, 2, 4 or 8 aligned bytes
      const std::size_t w = std::size_t{1} << r.below(4);
      if (n < w) return;
      const std::uint64_t v = r.below(4) == 0 ? r.next() : kValues[r.below(std::size(kValues))];
      std::memcpy(s.data() + r.below(n / w) * w, &v, w);
      return;
    }
    case 8: {  // copy a chunk elsewhere
      if (!n) return;
      const std::size_t from = r.below(n), len = 1 + r.below(std::min<std::size_t>(64, n - from));
      s.insert(r.below(n + 1), s.substr(from, len));
      return;
    }
    case 9: {  // splice: this input's head, another seed's tail
      const std::string& o = seeds[r.below(seeds.size())];
      const std::size_t a = r.below(n + 1), b = r.below(o.size() + 1);
      s = s.substr(0, a) + o.substr(b);
      return;
    }
    default:  // truncate
      s.resize(r.below(n + 1));
      return;
  }
}

// The input being run, for the crash handler (written with async-signal-safe calls only).
const std::string* g_input = nullptr;
char g_crash_file[512];
long g_iteration = -1;

void on_crash(int sig) {
  if (g_input) {
    const int fd = ::open(g_crash_file, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      const char* p = g_input->data();
      std::size_t left = g_input->size();
      while (left > 0) {
        const ssize_t w = ::write(fd, p, left);
        if (w <= 0) break;
        p += w;
        left -= static_cast<std::size_t>(w);
      }
      ::close(fd);
    }
    static const char msg[] = "\n*** fuzz driver: crash; the input is in ";
    ssize_t ignored = ::write(2, msg, sizeof msg - 1);
    ignored = ::write(2, g_crash_file, std::strlen(g_crash_file));
    ignored = ::write(2, "\n", 1);
    (void)ignored;
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

using pm2d::fuzz::slurp;

}  // namespace

int main(int argc, char** argv) {
  long iterations = 2000;
  std::uint64_t seed = 1;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iterations" && i + 1 < argc) iterations = std::atol(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 0);
    else if (a == "--help" || a == "-h") {
      std::printf("usage: %s [--iterations N] [--seed S] [FILE|DIR...]\n", argv[0]);
      return 0;
    } else files.push_back(a);
  }
  LLVMFuzzerInitialize(&argc, &argv);
  const char* target = pm2d::fuzz::name();
  std::snprintf(g_crash_file, sizeof g_crash_file, "%s/fuzz-crash-%s.bin", fs::current_path().c_str(), target);
  for (const int sig : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL}) ::signal(sig, on_crash);

  std::vector<std::string> seeds;
  for (const std::string& f : files) {
    if (fs::is_directory(f)) {
      std::vector<fs::path> in;
      for (const auto& e : fs::recursive_directory_iterator(f))
        if (e.is_regular_file()) in.push_back(e.path());
      std::sort(in.begin(), in.end());
      for (const auto& p : in) seeds.push_back(slurp(p));
    } else {
      seeds.push_back(slurp(f));
    }
  }
  if (files.empty()) seeds = pm2d::fuzz::seeds();
  if (seeds.empty()) {
    std::fprintf(stderr, "%s: no seed inputs\n", target);
    return 1;
  }
  const std::vector<std::string> dict = pm2d::fuzz::dictionary();
  Rng rng{seed};
  const auto t0 = std::chrono::steady_clock::now();
  std::string input;
  auto run = [&](long it) {
    g_iteration = it;
    g_input = &input;
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
    g_input = nullptr;
  };
  for (const std::string& s : seeds) {
    input = s;
    run(-1);
  }
  for (long it = 0; it < iterations; ++it) {
    input = seeds[static_cast<std::size_t>(it) % seeds.size()];
    for (std::size_t k = 0, m = 1 + rng.below(4); k < m; ++k) mutate_once(input, rng, dict, seeds);
    if (input.size() > (1u << 22)) input.resize(1u << 22);  // splices of big seeds: keep it bounded
    run(it);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu seeds and %ld mutated inputs (generator seed %llu) in %.1f s, no crash; %s\n", target,
              seeds.size(), iterations, static_cast<unsigned long long>(seed), secs, pm2d::fuzz::summary().c_str());
  return 0;
}
