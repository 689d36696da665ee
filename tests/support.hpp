// Helpers shared by the system and physics tests: hand-built scenes and small runs.
#pragma once
#include <cmath>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "io/case_file.hpp"
#include "modules/bars/bars_module.hpp"
#include "modules/new_contacts/new_contacts.hpp"
#include "scene/assemble.hpp"
#include "solver/solver.hpp"

namespace pm2d::testing {

/// A file's bytes, and a file written from bytes (the system tests' file helpers).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
inline void spit(const std::filesystem::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

#ifdef PM2D_BINARY
/// Starts the pm2d binary with ARGS, stdout into OUT and stderr into ERR (the same file when
/// ERR is empty), with the extra environment ENV ("KEY=value"); returns the pid.
inline pid_t spawn_pm2d(const std::vector<std::string>& args, const std::filesystem::path& out,
                        const std::filesystem::path& err = {}, const std::vector<std::string>& env = {}) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fo = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = err.empty() ? fo : ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fo, 1);
    ::dup2(fe, 2);
    for (const std::string& e : env) ::putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(PM2D_BINARY));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(PM2D_BINARY, argv.data());
    ::_exit(127);
  }
  return pid;
}
/// Waits for PID: its exit code, or 128 + the signal that ended it.
inline int wait_code(pid_t pid) {
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}
#endif

/// A scene's bars module or new-contact module, or null when it has none.
inline FrameModule* bars_of(const World& w) { return w.modules.find<FrameModule>(); }
inline NewContacts* newc_of(const World& w) { return w.modules.find<NewContacts>(); }

inline std::string case_path(const std::string& rel) { return std::string(PM2D_CASES_DIR) + "/" + rel; }

/// Two discs of radius r1, r2 touching along x, one m–m contact of width L, no platens.
inline World two_discs(const Case& cs, double r1, double r2, double L, double gap = 0.0) {
  World w;
  w.cs = cs;
  w.P.add(0.0, 0.0, r1, Material::Mortar, kNone);
  w.P.add(r1 + r2 + gap, 0.0, r2, Material::Mortar, kNone);
  resize_store(w.C, 1);
  const double d = r1 + r2 + gap;
  w.C.a[0] = 0; w.C.b[0] = 1;
  w.C.L[0] = L;
  w.C.A[0] = L * cs.specimen.thickness;
  w.C.d0[0] = d;
  w.C.fa[0] = (d * d + r1 * r1 - r2 * r2) / (2 * d) / d;
  w.C.type[0] = ContactType::MM;
  colour_contacts(w);
  return w;
}

/// Sets an OpenMP thread count for the scope.
struct Threads {
  int old;
  explicit Threads(int n);
  ~Threads();
};

}  // namespace pm2d::testing

#include <omp.h>
inline pm2d::testing::Threads::Threads(int n) : old(omp_get_max_threads()) { omp_set_num_threads(n); }
inline pm2d::testing::Threads::~Threads() { omp_set_num_threads(old); }
