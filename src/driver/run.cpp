#include "driver/run.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <omp.h>
#include <regex>
#include <sstream>

#include "driver/measure.hpp"
#include "driver/outputs.hpp"
#include "generate/wall.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/checkpoint.hpp"
#include "io/json.hpp"
#include "scene/assemble.hpp"
#include "solver/solver.hpp"

namespace pm2d {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig); }

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void set_threads(const Case& cs, const RunOptions& opt) {
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  else if (cs.run.threads > 0) omp_set_num_threads(cs.run.threads);
}

double max_disp(const Case& cs) { return max_displacement(cs); }

/// Progress on a terminal (\r line), a one-line status every 30 s in logs (docs/cases.md §3).
class Progress {
 public:
  Progress(bool quiet, double target) : quiet_(quiet), tty_(isatty(STDERR_FILENO)), target_(target) {}
  void update(const Solver& s, double step_seconds, bool force = false) {
    if (quiet_) return;
    const double now = seconds_since(start_);
    const double every = tty_ ? 0.5 : 30.0;
    if (!force && now - last_ < every) return;
    last_ = now;
    const auto& w = s.world();
    const double sps = step_seconds > 0 ? static_cast<double>(w.step - step0_) / step_seconds : 0.0;
    const double frac = target_ > 0 ? s.disp() / target_ : 0.0;
    double eta = (frac > 1e-9 && frac < 1) ? now * (1 - frac) / frac : 0.0;
    const std::string line = fmt::format(
        "step {:>9}  disp {:8.4f} mm  stress {:8.4f} MPa  peak {:8.4f} MPa  {:8.0f} steps/s  ETA {}",
        w.step, s.disp() * 1e3, s.stress() * 1e-6, s.ctl.peak_stress * 1e-6, sps, format_eta(eta));
    if (tty_) fmt::print(stderr, "\r{}", line);
    else fmt::print(stderr, "{}\n", line);
  }
  void done() { if (!quiet_ && tty_) fmt::print(stderr, "\n"); }
  void set_step0(std::uint64_t s) { step0_ = s; }
  static std::string format_eta(double s) {
    if (s <= 0) return "--";
    if (s < 120) return fmt::format("{:.0f} s", s);
    if (s < 7200) return fmt::format("{:.1f} min", s / 60);
    return fmt::format("{:.1f} h", s / 3600);
  }

 private:
  bool quiet_, tty_;
  double target_;
  Clock::time_point start_ = Clock::now();
  double last_ = -1e9;
  std::uint64_t step0_ = 0;
};

}  // namespace

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGHUP, on_signal);  // a closed terminal or ssh session: checkpoint, exit 3
}
bool stop_requested() { return g_signal.load() != 0; }

namespace {

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=+:,@") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string resume_command(const std::string& dir) {
  return "pm2d resume " + shell_quote(fs::absolute(dir).lexically_normal().string());
}

/// Writes checkpoints when due (every N steps, every T minutes, on request) and keeps the
/// newest K. A failed write (disk full, permissions) is a warning: the previous checkpoint
/// is still valid, and losing the computation that can still complete would be worse than
/// a longer replay after a later crash. The failures are reported in summary.json.
class Checkpointer {
 public:
  Checkpointer(std::string dir, const CheckpointSection& cfg, bool quiet)
      : dir_(std::move(dir)), cfg_(cfg), quiet_(quiet) {}

  bool due(std::uint64_t step) const {
    if (cfg_.every_steps > 0 && step % cfg_.every_steps == 0) return true;
    return cfg_.every_minutes > 0 && seconds_since(last_) >= 60.0 * cfg_.every_minutes;
  }

  /// True when the checkpoint was written.
  bool write(World& w, const RunState& st) {
    last_ = Clock::now();
    const std::string path = checkpoint_path(dir_, w.step);
    try {
      const auto t0 = Clock::now();
      fs::create_directories(fs::path(path).parent_path());
      write_checkpoint(path, w, st);
      prune_checkpoints(dir_, cfg_.keep);
      last_path_ = path;
      if (!quiet_ && !isatty(STDERR_FILENO))
        fmt::print(stderr, "pm2d: checkpoint {} ({:.1f} MB, {:.0f} ms)\n", path,
                   static_cast<double>(fs::file_size(path)) / 1e6, seconds_since(t0) * 1e3);
      return true;
    } catch (const std::exception& e) {
      ++failures_;
      last_error_ = e.what();
      fmt::print(stderr, "\npm2d: warning: checkpoint at step {} failed ({}); {}; the run continues\n", w.step,
                 e.what(), last_path_.empty() ? "there is no earlier checkpoint" : "the previous one, " + last_path_ + ", is still valid");
      return false;
    }
  }
  void set_last(std::string p) { last_path_ = std::move(p); }
  const std::string& last_path() const { return last_path_; }
  int failures() const { return failures_; }
  const std::string& last_error() const { return last_error_; }

 private:
  std::string dir_;
  CheckpointSection cfg_;
  bool quiet_;
  Clock::time_point last_ = Clock::now();
  std::string last_path_, last_error_;
  int failures_ = 0;
};

/// The step loop shared by `run` and `resume`. PREV holds the clocks of earlier sessions.
int drive(World& w, Solver& s, RunOutputs& out, CurveRecorder& rec, const RunOptions& opt, const RunState& prev,
          std::string last_checkpoint, const DirLock& lock) {
  const Case& cs = w.cs;
  const auto t_wall = Clock::now();
  Progress prog(opt.quiet, max_disp(cs));
  prog.set_step0(w.step);
  Checkpointer ck(opt.out_dir, cs.checkpoint, opt.quiet);
  ck.set_last(std::move(last_checkpoint));
  double step_seconds = 0;
  auto state = [&](bool completed) {
    RunState st;
    st.solver = s.ctl;
    st.curve = rec.points();
    st.out = out.cursors();
    st.wall_seconds = prev.wall_seconds + seconds_since(t_wall);
    st.step_seconds = prev.step_seconds + step_seconds;
    st.completed = completed;
    return st;
  };
  std::string status = "completed", message;
  int code = kExitCompleted;
  bool unstable = false;
  bool lost = false;  // the output folder was deleted under the run: nothing more can be written
  const std::uint64_t every = std::max<std::uint64_t>(1, cs.output.every_steps);
  const std::uint64_t guard_every = guard_interval(cs);
  try {
    // A resumed run whose stop condition already holds (e.g. run.max_steps reached by an
    // interrupted final step) takes no further step.
    bool stop_now = w.step > 0 && s.check_stop() != StopReason::None;
    out.start_frames(s);
    while (!stop_now) {
      const auto t0 = Clock::now();
      s.step();
      step_seconds += seconds_since(t0);
      const StopReason stop = s.check_stop();
      if (stop == StopReason::PlatenOverrun)
        message = fmt::format("stopped past the peak, at {:.4g} MPa ({:.0f} % of the peak) and {:.4g} mm: {}; beyond "
                              "this state the model does not hold (materials.new_contacts = true lets the particles "
                              "behind bear on the platen)",
                              s.stress() * 1e-6, 100 * s.stress() / s.peak_for_stop(), s.disp() * 1e3, s.platen_overrun());
      // The guard also runs on the last step, with the full energy tally: a run must not
      // report "completed" from a state the guard has not seen (check_stop only reads).
      if (stop != StopReason::None) s.guard(true);
      else if (w.step % guard_every == 0) s.guard();
      if (w.step % every == 0 || stop != StopReason::None) {
        lock.check_present();
        const CurvePoint& row = rec.record(s);
        out.curve_row(row);
        s.check_energy(row.m);  // the row's tally is already computed: free
        out.peak_row(w, s, row);
      }
      out.frame_if_due(w, s);
      prog.update(s, step_seconds);
      if (stop != StopReason::None) break;
      const bool asked = opt.stop_after_step > 0 && w.step >= opt.stop_after_step;
      if (stop_requested() || asked) {
        // Checkpoint first: its cursors exclude the extra row and frame written below for
        // the user, which a resume therefore drops again (the held peak frame is written
        // before, so that the cursors count it).
        out.flush_peak();
        const bool saved = ck.write(w, state(false));
        const std::string why = asked ? fmt::format("stopped after step {} (--stop-after-step)", w.step)
                                      : fmt::format("interrupted by signal {} at step {}", g_signal.load(), w.step);
        if (rec.points().empty() || rec.points().back().m.step != w.step) out.curve_row(rec.record(s));
        if (saved) {
          status = "interrupted";
          code = kExitInterrupted;
          message = fmt::format("{}; checkpoint {} written; resume with: {}", why, ck.last_path(), resume_command(opt.out_dir));
        } else {
          status = "failed";
          code = kExitBadInput;  // an output that cannot be written, not a numerical failure
          message = fmt::format("{}; the checkpoint could not be written ({}); {}", why, ck.last_error(),
                                ck.last_path().empty() ? "there is no checkpoint to resume from"
                                                       : "resume with: " + resume_command(opt.out_dir) +
                                                             " continues from the older " + ck.last_path());
        }
        break;
      }
      if (ck.due(w.step)) {
        lock.check_present();
        out.flush_peak();
        ck.write(w, state(false));
      }
    }
  } catch (const FolderLostError& e) {
    status = "failed";
    code = kExitBadInput;
    message = fmt::format("{} (at step {})", e.what(), w.step);
    lost = true;
  } catch (const InstabilityError& e) {
    status = "failed";
    code = kExitFailed;
    message = e.what();
    unstable = true;  // no resumable checkpoint, no final VTK frame of a diverged state
    // For diagnosis (docs/model.md §5): the diverged state, under a name resume and pruning
    // never take (the last good ckpt-*.pm2d stays the one to resume from).
    const fs::path diag = fs::path(opt.out_dir) / "checkpoints" / fmt::format("unstable-{:012d}.pm2d", w.step);
    try {
      fs::create_directories(diag.parent_path());
      write_checkpoint(diag.string(), w, state(false));
      message += fmt::format("; the state at that step is in {} (pm2d inspect-checkpoint; not resumable)", diag.string());
    } catch (const std::exception& we) {
      message += fmt::format("; the diagnosis checkpoint could not be written ({})", we.what());
    }
  }
  prog.update(s, step_seconds, true);
  prog.done();
  if (!lost) {
    try {
      lock.check_present();
    } catch (const FolderLostError& e) {
      status = "failed";
      code = kExitBadInput;
      message = fmt::format("{} (at step {})", e.what(), w.step);
      lost = true;
    }
  }
  if (lost) {
    fmt::print(stderr, "pm2d: run failed: {}\n", message);
    return code;
  }
  if (unstable) {
    out.drop_peak();
  } else {
    out.vtk_state(w, s);
    out.flush_peak();
  }
  if (code == kExitCompleted) ck.write(w, state(true));
  if (ck.failures() > 0 && code == kExitCompleted)
    message = fmt::format("{}{}warning: {} checkpoint write(s) failed, the last with: {}", message, message.empty() ? "" : "; ",
                          ck.failures(), ck.last_error());
  const RunState fin = state(code == kExitCompleted);
  out.summary(w, s, rec, status, message, fin.wall_seconds, fin.step_seconds, omp_get_max_threads());
  if (code == kExitFailed || code == kExitBadInput) fmt::print(stderr, "pm2d: run failed: {}\n", message);
  else if (code == kExitInterrupted) fmt::print(stderr, "pm2d: {}\n", message);
  else if (!opt.quiet) fmt::print(stderr, "pm2d: completed {} steps; results in {}{}{}\n", w.step, opt.out_dir,
                                  message.empty() ? "" : "; ", message);
  return code;
}

}  // namespace

namespace {

// --- an earlier run in the output folder ---------------------------------------------------
// curve.csv, bars.csv and the .pvd series are appended to, and resume takes the newest
// checkpoint of the folder: a new run into a folder that holds an earlier one would continue
// its files and mix its checkpoints. It is refused, unless --overwrite, which deletes exactly
// the files a run writes (docs/cases.md §4) — nothing else of the folder (a user's notes, plots).
// case.resolved.toml alone (a run that stopped at a case error) holds no result: it is
// simply rewritten.

bool is_run_vtk_file(const std::string& f) {
  static const std::regex re(R"(^[A-Za-z0-9-]+(_[0-9]+\.vtu|_peak\.vtu|\.pvd)$)");
  return std::regex_match(f, re);
}
bool is_run_checkpoint_file(const std::string& f) {  // incl. rejected and temporary ones
  static const std::regex re(R"(^\.?(ckpt|unstable)-[0-9]{12}\.pm2d(\.rejected|\.tmp\.[0-9]+)?$)");
  return std::regex_match(f, re);
}

struct EarlierRun {
  std::vector<fs::path> files;     ///< what --overwrite deletes
  std::vector<std::string> what;   ///< for the message
  std::size_t checkpoints = 0;     ///< loadable ones (ckpt-*.pm2d)
  bool empty() const { return files.empty(); }
};

EarlierRun find_earlier_run(const fs::path& dir) {
  EarlierRun r;
  std::error_code ec;
  for (const char* f : {"curve.csv", "bars.csv", "bar_profile.csv", "mechanism.csv", "summary.json"})
    if (fs::is_regular_file(dir / f, ec)) {
      r.files.push_back(dir / f);
      r.what.push_back(f);
    }
  const auto scan = [&](const char* sub, bool (*mine)(const std::string&)) {
    std::size_t n = 0;
    if (!fs::is_directory(dir / sub, ec)) return n;
    for (const auto& e : fs::directory_iterator(dir / sub, ec))
      if (mine(e.path().filename().string()) && !e.is_directory(ec)) {
        r.files.push_back(e.path());
        ++n;
      }
    return n;
  };
  const auto files = [](std::size_t n) { return fmt::format("{} file{}", n, n == 1 ? "" : "s"); };
  if (const std::size_t n = scan("vtk", is_run_vtk_file)) r.what.push_back("vtk/ (" + files(n) + ")");
  if (const std::size_t n = scan("checkpoints", is_run_checkpoint_file)) {
    r.checkpoints = list_checkpoints(dir.string()).size();
    r.what.push_back("checkpoints/ (" + files(n) + ")");
  }
  std::sort(r.files.begin(), r.files.end());
  return r;
}

/// status and steps of DIR/summary.json ("" when there is none).
std::pair<std::string, std::string> earlier_status(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string j = ss.str();
  std::smatch st, steps;
  std::pair<std::string, std::string> r;
  if (std::regex_search(j, st, std::regex(R"re("status"\s*:\s*"([a-z]+)")re"))) r.first = st[1];
  if (std::regex_search(j, steps, std::regex(R"re("steps"\s*:\s*([0-9]+))re"))) r.second = steps[1];
  return r;
}

/// Refuses (UsageError) or, with opt.overwrite, clears an earlier run in opt.out_dir.
void prepare_run_dir(const RunOptions& opt) {
  const fs::path dir(opt.out_dir);
  const EarlierRun r = find_earlier_run(dir);
  if (r.empty()) return;
  if (!opt.overwrite) {
    const auto [status, steps] = earlier_status(dir);
    std::string state;
    if (!status.empty()) state = "; " + status + (steps.empty() ? "" : " at step " + steps);
    const bool resumable = r.checkpoints > 0 && status != "completed";
    throw UsageError(fmt::format(
        "the output folder {} already holds a run ({}{}). A new run there would append to its curve.csv, "
        "bars.csv and VTK series and mix its checkpoints with its own: {}add --overwrite to delete that run's "
        "files and start again, or choose another folder with --out",
        opt.out_dir, fmt::join(r.what, ", "), state,
        resumable ? "continue that run with: " + resume_command(opt.out_dir) + "; or " : std::string()));
  }
  for (const fs::path& f : r.files) {
    std::error_code ec;
    if (!fs::remove(f, ec) && ec)
      throw InputError(fmt::format("--overwrite: cannot delete {} of the earlier run: {}", f.string(), ec.message()));
  }
  for (const char* sub : {"vtk", "checkpoints"}) {  // only if nothing else is left in them
    std::error_code ec;
    if (fs::is_directory(dir / sub, ec) && fs::is_empty(dir / sub, ec)) fs::remove(dir / sub, ec);
  }
  if (!opt.quiet)
    fmt::print(stderr, "pm2d: --overwrite: deleted the earlier run in {} ({})\n", opt.out_dir, fmt::join(r.what, ", "));
}

}  // namespace

namespace {

/// Smallest particle radius of the case (rectangle: radius_min; wall: stone or mortar).
double smallest_radius(const Case& cs) {
  const SpecimenSection& sp = cs.specimen;
  return sp.kind == SpecimenKind::Wall ? std::min(sp.stone_radius_min, sp.mortar_radius_min) : sp.radius_min;
}

/// A model that cannot be loaded: no particles (the radii do not fit the domain).
void check_assembly(const World& w) {
  const SpecimenSection& sp = w.cs.specimen;
  if (w.P.size() == 0)
    throw InputError(fmt::format(
        "{}: the model has no particles: the particle radii (specimen.{} = {:g} … {:g} m) do not fit the "
        "{:g} × {:g} m specimen; give smaller radii (specimen.radius_min / radius_max) or a larger specimen",
        w.cs.source_file, sp.kind == SpecimenKind::Wall ? "stone/mortar_radius_min/max" : "radius_min/max",
        sp.kind == SpecimenKind::Wall ? std::min(sp.stone_radius_min, sp.mortar_radius_min) : sp.radius_min,
        sp.kind == SpecimenKind::Wall ? std::max(sp.stone_radius_max, sp.mortar_radius_max) : sp.radius_max,
        sp.width, sp.height));
}

/// Refuses (InputError) a case whose estimated size exceeds the machine's memory, unless
/// FORCE; prints nothing. Called before anything is packed.
void check_size(const Case& cs, bool force) {
  const SizeEstimate e = estimate_size(cs);
  if (force || !e.too_large()) return;
  throw InputError(fmt::format(
      "{}: the model would need ≈ {:.3g} GB ({:.3g} particles estimated from specimen.width × specimen.height "
      "and the particle radii), more than this machine's {:.3g} GB of memory; reduce the specimen or enlarge "
      "the radii, or give --force to try anyway",
      cs.source_file, e.bytes / 1e9, e.particles, e.machine_bytes / 1e9));
}

/// Removes temporary files (NAME.tmp.PID) left in DIR, DIR/checkpoints and DIR/vtk by a
/// process that died between writing and renaming them. Called under the folder lock, so
/// no other pm2d process is writing them.
void remove_stale_temporaries(const fs::path& dir, bool quiet) {
  static const std::regex re(R"(^.+\.tmp\.[0-9]+$)");
  for (const fs::path& d : {dir, dir / "checkpoints", dir / "vtk"}) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) continue;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string f = e.path().filename().string();
      if (!std::regex_match(f, re) || !e.is_regular_file(ec)) continue;
      if (fs::remove(e.path(), ec) && !quiet) fmt::print(stderr, "pm2d: removed the stale temporary file {}\n", e.path().string());
    }
  }
}

}  // namespace

SizeEstimate estimate_size(const Case& cs) {
  const SpecimenSection& sp = cs.specimen;
  auto finite = [&](const char* key, double v) {
    if (!std::isfinite(v) || !(v > 0))
      throw InputError(fmt::format("{}: key '{}' = {} is not a finite positive length", cs.source_file, key, v));
  };
  finite("specimen.width", sp.width);
  finite("specimen.height", sp.height);
  finite("specimen.thickness", sp.thickness);
  const double area = sp.width * sp.height;
  if (!std::isfinite(area))
    throw InputError(fmt::format("{}: specimen.width × specimen.height = {:g} × {:g} m overflows", cs.source_file,
                                 sp.width, sp.height));
  // Radii are uniform in [a, b] (src/generate/packing.hpp): E[πr²] = π (a² + ab + b²) / 3;
  // the packer reaches a packing fraction of ≈ 0.85.
  const auto disc = [](double a, double b) { return M_PI * (a * a + a * b + b * b) / 3.0; };
  constexpr double kPacking = 0.85;
  SizeEstimate e;
  if (sp.kind == SpecimenKind::Wall) {
    const double f = sp.stone_area_fraction;
    e.particles = kPacking * area * (f / disc(sp.stone_radius_min, sp.stone_radius_max) +
                                     (1 - f) / disc(sp.mortar_radius_min, sp.mortar_radius_max));
  } else {
    e.particles = kPacking * area / disc(sp.radius_min, sp.radius_max);
  }
  // Peak memory per particle: the stores (≈ 160 B a particle, ≈ 3 contacts of ≈ 100 B each),
  // the packer's and the Laguerre tessellation's working sets, and during a run the
  // checkpoint buffer and the VTK frames. `pm2d info cases/bench/rect50k.toml` (46,767
  // particles; this estimate: 46,790) peaks at 44 MB RSS, ≈ 770 B a particle above the
  // process; 2000 B leaves room for the checkpoint buffer (≈ 450 B a particle) and the walls'
  // stone tessellation. The point is to refuse a case 100× too large, not to budget 10 %.
  constexpr double kBytesPerParticle = 2000;
  constexpr double kBaseBytes = 16e6;  // the process itself
  e.bytes = kBaseBytes + e.particles * kBytesPerParticle;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  e.machine_bytes = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
  return e;
}

void check_loading(const Case& cs, double dt) {
  const LoadingSection& L = cs.loading;
  const double h = cs.specimen.height;
  if (L.max_disp > h)
    throw InputError(fmt::format(
        "{}: key 'loading.max_disp' = {:g} m exceeds the specimen height {:g} m (specimen.height): the platens "
        "would pass through each other",
        cs.source_file, L.max_disp, h));
  // The platen may move at most 0.1 r_min per step: the contact law integrates the platen's
  // displacement increment explicitly, and at 0.1 r a step the platen crosses a particle in
  // 10 steps — faster than the assembly can react (under density scaling a disturbance
  // travels about one particle per few steps), so the loading is no longer quasi-static and
  // the particles next to the platen can be overrun. Working rates are 1e-5 … 1e-3 of that.
  constexpr double kMaxStepFraction = 0.1;
  const double r = smallest_radius(cs);
  const bool real = cs.solver.mass == MassMode::Real;
  const auto check = [&](const char* key, double rate) {
    const double per_step = rate * (real ? dt : 1.0);
    if (per_step > kMaxStepFraction * r)
      throw InputError(fmt::format(
          "{}: key '{}' = {:g} {} moves the platen {:g} m per step, more than {} × the smallest particle radius "
          "({:g} m): the platen would overrun the particles; give a rate ≤ {:g} {}",
          cs.source_file, key, rate, real ? "m/s" : "m/step", per_step, kMaxStepFraction, r,
          kMaxStepFraction * r / (real ? dt : 1.0), real ? "m/s" : "m/step"));
  };
  check("loading.rate", L.rate);
  if (L.mode == LoadingMode::Adaptive) check("loading.rate_max", L.rate_max);
}

int run_case(const Case& cs, const RunOptions& opt) {
  set_threads(cs, opt);
  check_loading(cs, 1.0);
  check_size(cs, opt.force);
  const DirLock lock(opt.out_dir, "run");  // before anything in the folder is looked at or changed
  prepare_run_dir(opt);
  write_file_atomic((fs::path(opt.out_dir) / "case.resolved.toml").string(), resolved_toml(cs));

  World w = assemble(cs);
  check_assembly(w);
  Solver s(w);
  check_loading(cs, w.dt);
  RunOutputs out(opt.out_dir, w);
  CurveRecorder rec(w);
  out.vtk_state(w, s);
  return drive(w, s, out, rec, opt, RunState{}, "", lock);
}

int resume_case(const std::string& dir, const RunOptions& opt_in) {
  RunOptions opt = opt_in;
  opt.out_dir = dir;
  const std::string resolved = (fs::path(dir) / "case.resolved.toml").string();
  if (!fs::is_directory(dir)) throw InputError(fmt::format("{} is not a folder (resume takes a run's output folder)", dir));
  if (!fs::exists(resolved))
    throw InputError(fmt::format("{} is not a pm2d run folder (no case.resolved.toml)", dir));
  const DirLock lock(dir, "resume");  // refuses while the run (or another resume) is going
  const Case ref = load_case(resolved);
  const auto all = list_checkpoints(dir);
  if (all.empty())
    throw InputError(fmt::format("no checkpoint in {}/checkpoints: nothing to resume (checkpoint.every_steps "
                                 "and checkpoint.every_minutes set how often a run writes one)", dir));

  // Newest valid checkpoint; each rejected one is named with its reason. Nothing in DIR is
  // changed until one has been accepted.
  World w;
  RunState st;
  std::string used;
  std::vector<std::string> rejected;
  for (const auto& [step, path] : all) {
    try {
      World cand;
      RunState cst;
      load_checkpoint(path, cand, cst);
      const auto diff = diff_cases(cand.cs, ref);
      if (!diff.empty())
        throw CheckpointError(fmt::format("checkpoint '{}' belongs to another case: {} differ(s) from {}", path,
                                          fmt::join(diff, ", "), resolved));
      w = std::move(cand);
      st = std::move(cst);
      used = path;
      break;
    } catch (const CheckpointError& e) {
      fmt::print(stderr, "pm2d: rejected: {}\n", e.what());
      rejected.push_back(path);
    }
  }
  if (used.empty())
    throw InputError(fmt::format("no valid checkpoint in {}/checkpoints ({} rejected, see above); nothing was changed",
                                 dir, rejected.size()));
  if (!rejected.empty())
    fmt::print(stderr, "pm2d: falling back to the previous valid checkpoint {} (step {})\n", used, w.step);
  remove_stale_temporaries(dir, opt.quiet);
  // A completed run killed between its final checkpoint and summary.json: the summary is
  // missing, or an earlier session's (interrupted, another step). It is written again from
  // the final state below; a complete summary means there is nothing to do.
  bool summary_only = false;
  if (st.completed) {
    const auto [status, steps] = earlier_status(dir);
    if (status == "completed" && steps == std::to_string(w.step)) {
      if (!opt.quiet) fmt::print(stderr, "pm2d: the run in {} already completed at step {}; nothing to resume\n", dir, w.step);
      return kExitCompleted;
    }
    summary_only = true;
  }
  // Rejected files leave the rotation (renamed, kept for inspection): a newer broken file
  // must not count as one of the K newest and push valid ones out.
  for (const std::string& r : rejected) {
    std::error_code ec;
    fs::rename(r, r + ".rejected", ec);
  }

  set_threads(w.cs, opt);
  // The resumed Solver takes the stored state as it is (masses, wall inertias, Δt): the
  // resumed run is exactly the checkpointed one.
  ControlState ctl = st.solver;
  if (ctl.qs_peak_stress < 0) {  // written before the "stop" section: the peak counts as quasi-static
    ctl.qs_peak_stress = ctl.peak_stress;
    ctl.qs_disp_at_peak = ctl.disp_at_peak;
  }
  Solver s(w, ctl);
  RunOutputs out(dir, w);
  out.resume(st.out, st.curve);
  CurveRecorder rec(w);
  rec.restore(st.curve);
  if (summary_only) {
    const bool stale = fs::exists(fs::path(dir) / "summary.json");
    out.summary(w, s, rec, "completed", "", st.wall_seconds, st.step_seconds, omp_get_max_threads());
    fmt::print(stderr, "pm2d: the run in {} completed at step {} but its summary.json was {}; written again from the "
               "final checkpoint {}\n", dir, w.step, stale ? "stale" : "missing", used);
    return kExitCompleted;
  }
  if (!opt.quiet) fmt::print(stderr, "pm2d: resuming {} from step {} ({})\n", dir, w.step, used);
  return drive(w, s, out, rec, opt, st, used, lock);
}

int inspect_checkpoint_file(const std::string& path) {
  const CheckpointInfo info = inspect_checkpoint(path);
  fmt::print("{}", info.text);
  return info.valid ? kExitCompleted : kExitBadInput;
}

std::size_t write_stones_file(const Case& cs, const std::string& path, bool overwrite) {
  const SpecimenSection& sp = cs.specimen;
  if (sp.kind != SpecimenKind::Wall)
    throw InputError(fmt::format("{}: --write-stones: the specimen is a rectangle (specimen.kind = \"rectangle\"), "
                                 "which has no stones; a wall case (specimen.kind = \"wall\") has",
                                 cs.source_file));
  std::string input;  // the case's own stones file, if any
  const std::vector<Stone> stones = wall_stones(cs, &input);
  std::error_code ec;
  if (!input.empty() && fs::exists(path, ec) && fs::equivalent(input, path, ec))
    throw UsageError(fmt::format("--write-stones {}: that is the case's own stones file (specimen.stones_file); "
                                 "write the stones to another file", path));
  if (fs::exists(path, ec) && !overwrite)
    throw UsageError(fmt::format("--write-stones {}: the file exists; add --overwrite to replace it, or give "
                                 "another name", path));
  if (fs::is_directory(path, ec)) throw InputError(fmt::format("--write-stones {}: is a folder, not a file", path));
  std::vector<std::string> header = {
      "pm2d stones file (specimen.stones_file; format: src/generate/stone_file.cpp)",
      fmt::format("written by pm2d {} generate --write-stones from {}: domain {} × {} m (specimen.width × "
                  "specimen.height)", PM2D_VERSION, cs.source_file.empty() ? cs.run.name : cs.source_file,
                  sp.width, sp.height),
      input.empty() ? fmt::format("{} generated stones (specimen.layout = \"{}\", run.seed = {}), numbered 1 to {}",
                                  stones.size(), sp.layout == StoneLayout::Blocky ? "blocky" : "rubble",
                                  cs.run.seed, stones.size())
                    : fmt::format("{} stones of {}, with their ids", stones.size(), input),
      "each stone: its id and vertices x, y in m, counter-clockwise, the ring closed (the last vertex repeats the "
      "first); use it with specimen.stones_file"};
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw InputError(fmt::format("--write-stones {}: the folder {} does not exist", path, parent.string()));
  write_file_atomic(path, stones_file_text(stones, header));
  return stones.size();
}

int generate_case(const Case& cs, const RunOptions& opt) {
  set_threads(cs, opt);
  if (!opt.write_stones.empty()) {
    const std::size_t n = write_stones_file(cs, opt.write_stones, opt.overwrite);
    if (!opt.quiet)
      fmt::print(stderr, "pm2d: {} stones written to {}; a case reads them with specimen.stones_file (a relative "
                 "path is taken from the case file's folder)\n", n, opt.write_stones);
  }
  if (!opt.assemble) return kExitCompleted;
  check_size(cs, opt.force);
  const DirLock lock(opt.out_dir, "generate");
  prepare_run_dir(opt);  // a folder holding a run is refused as by `pm2d run` (--overwrite)
  write_file_atomic((fs::path(opt.out_dir) / "case.resolved.toml").string(), resolved_toml(cs));
  World w = assemble(cs);
  check_assembly(w);
  Solver s(w);
  RunOutputs out(opt.out_dir, w);
  out.vtk_state(w, s);
  out.generation_summary(w);
  if (!opt.quiet) fmt::print(stderr, "pm2d: assembly written to {}\n", opt.out_dir);
  return kExitCompleted;
}

std::string info_case(const Case& cs, bool force) {
  const auto t0 = Clock::now();
  std::string o;
  o += fmt::format("case        {} ({})\n", cs.run.name, cs.source_file);
  // The estimate comes first and needs no assembly: a case too large for this machine is
  // described, not packed.
  const SizeEstimate est = estimate_size(cs);
  o += fmt::format("estimate    ≈ {:.4g} particles, ≈ {:.3g} MB peak memory (machine: {:.3g} MB){}\n", est.particles,
                   est.bytes / 1e6, est.machine_bytes / 1e6,
                   est.too_large() ? (force ? " — too large, assembled anyway (--force)"
                                            : " — too large for this machine: not assembled (--force assembles)")
                                   : "");
  if (est.too_large() && !force) return o;
  World w = assemble(cs);
  check_assembly(w);
  Solver s(w);
  o += fmt::format("modules     {}\n", fmt::join(w.assembled, ", "));
  o += fmt::format("particles   {} (stone {}, mortar {})\n", w.P.size(), w.stats.stone_particles, w.stats.mortar_particles);
  o += fmt::format("contacts    {} pair + {} wall:", w.C.size(), w.WC.size());
  for (int k = 0; k < kContactTypes; ++k)
    if (w.stats.contacts_by_type[k]) o += fmt::format(" {} {}", contact_type_name(static_cast<ContactType>(k)), w.stats.contacts_by_type[k]);
  o += fmt::format("\ncolouring   {} colours, {} batches, {} contacts in the serial overflow\n",
                   w.stats.colours, w.C.batches.size(), w.stats.overflow);
  double kmin = INFINITY, kmax = 0;
  for (std::size_t i = 0; i < w.P.size(); ++i) {
    if (w.P.k_t[i] > 0) kmin = std::min(kmin, w.P.k_t[i]);
    kmax = std::max(kmax, w.P.k_t[i]);
  }
  o += fmt::format("stiffness   translational bounds {:.3g} … {:.3g} N/m (ratio {:.3g})\n", kmin, kmax, kmax / kmin);
  o += fmt::format("timestep    {} Δt = {:.4g}{} (critical {:.4g})\n",
                   cs.solver.mass == MassMode::DensityScaling ? "density scaling," : "real masses,",
                   w.dt, cs.solver.mass == MassMode::DensityScaling ? " step" : " s", s.critical_dt());
  const double md = max_disp(cs);
  // The start-up ramp (loading.ramp_steps = n) moves the platen rate × n / 2: n / 2 steps more.
  const double steps = md / std::max(cs.loading.rate, 1e-300) / (cs.solver.mass == MassMode::Real ? w.dt : 1.0) +
                       0.5 * static_cast<double>(cs.loading.ramp_steps);
  o += fmt::format("loading     {:.3g} m/step to {:.4g} mm → ≈ {:.3g} steps{}\n", cs.loading.rate, md * 1e3, steps,
                   cs.run.max_steps ? fmt::format(" (run.max_steps = {})", cs.run.max_steps) : "");
  const double mem = static_cast<double>(w.P.size()) * 161 + static_cast<double>(w.C.size()) * 98 + static_cast<double>(w.WC.size()) * 96;
  o += fmt::format("memory      ≈ {:.1f} MB in the stores\n", mem / 1e6);
  o += fmt::format("assembly    {:.2f} s\n", seconds_since(t0));
  return o;
}

}  // namespace pm2d
