#include "driver/run.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <omp.h>

#include "driver/measure.hpp"
#include "driver/outputs.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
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

double max_disp(const Case& cs) {
  return cs.loading.max_disp > 0 ? cs.loading.max_disp : 0.02 * cs.specimen.height;
}

/// Progress on a terminal (\r line), a one-line status every 30 s in logs (CASES.md §3).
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
        w.step, s.disp() * 1e3, s.stress() * 1e-6, s.peak_stress * 1e-6, sps, format_eta(eta));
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
}
bool stop_requested() { return g_signal.load() != 0; }

int run_case(const Case& cs, const RunOptions& opt) {
  const auto t_wall = Clock::now();
  set_threads(cs, opt);
  fs::create_directories(opt.out_dir);
  write_file_atomic((fs::path(opt.out_dir) / "case.resolved.toml").string(), resolved_toml(cs));

  World w = assemble(cs);
  Solver s(w);
  RunOutputs out(opt.out_dir, w);
  CurveRecorder rec(w);
  out.vtk_state(w, s);

  Progress prog(opt.quiet, max_disp(cs));
  double step_seconds = 0;
  std::string status = "completed", message;
  int code = kExitCompleted;
  const std::uint64_t every = std::max<std::uint64_t>(1, cs.output.every_steps);
  const std::uint64_t guard_every = std::max<std::uint64_t>(1, cs.solver.guard_every_steps);
  try {
    for (;;) {
      const auto t0 = Clock::now();
      s.step();
      step_seconds += seconds_since(t0);
      if (w.step % guard_every == 0) s.guard();
      const StopReason stop = s.check_stop();
      if (w.step % every == 0 || stop != StopReason::None) out.curve_row(rec.record(s));
      if (cs.output.vtk_every_steps > 0 && w.step % cs.output.vtk_every_steps == 0) out.vtk_state(w, s);
      prog.update(s, step_seconds);
      if (stop != StopReason::None) break;
      if (stop_requested()) {
        out.curve_row(rec.record(s));
        status = "interrupted";
        code = kExitInterrupted;
        message = fmt::format("interrupted by signal {} at step {}", g_signal.load(), w.step);
        break;
      }
    }
  } catch (const InstabilityError& e) {
    status = "failed";
    code = kExitFailed;
    message = e.what();
  }
  prog.update(s, step_seconds, true);
  prog.done();
  if (code != kExitFailed) out.vtk_state(w, s);
  out.summary(w, s, rec, status, message, seconds_since(t_wall), step_seconds, omp_get_max_threads());
  if (code == kExitFailed) fmt::print(stderr, "pm2d: run failed: {}\n", message);
  else if (code == kExitInterrupted) fmt::print(stderr, "pm2d: {}; results so far are in {}\n", message, opt.out_dir);
  else if (!opt.quiet) fmt::print(stderr, "pm2d: completed {} steps; results in {}\n", w.step, opt.out_dir);
  return code;
}

int generate_case(const Case& cs, const RunOptions& opt) {
  set_threads(cs, opt);
  fs::create_directories(opt.out_dir);
  write_file_atomic((fs::path(opt.out_dir) / "case.resolved.toml").string(), resolved_toml(cs));
  World w = assemble(cs);
  Solver s(w);
  RunOutputs out(opt.out_dir, w);
  out.vtk_state(w, s);
  out.generation_summary(w);
  if (!opt.quiet) fmt::print(stderr, "pm2d: assembly written to {}\n", opt.out_dir);
  return kExitCompleted;
}

std::string info_case(const Case& cs) {
  const auto t0 = Clock::now();
  World w = assemble(cs);
  Solver s(w);
  std::string o;
  o += fmt::format("case        {} ({})\n", cs.run.name, cs.source_file);
  o += fmt::format("modules     {}\n", fmt::join(w.modules, ", "));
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
  const double steps = md / std::max(cs.loading.rate, 1e-300) / (cs.solver.mass == MassMode::Real ? w.dt : 1.0);
  o += fmt::format("loading     {:.3g} m/step to {:.4g} mm → ≈ {:.3g} steps{}\n", cs.loading.rate, md * 1e3, steps,
                   cs.run.max_steps ? fmt::format(" (run.max_steps = {})", cs.run.max_steps) : "");
  const double mem = static_cast<double>(w.P.size()) * 161 + static_cast<double>(w.C.size()) * 98 + static_cast<double>(w.WC.size()) * 96;
  o += fmt::format("memory      ≈ {:.1f} MB in the stores\n", mem / 1e6);
  o += fmt::format("assembly    {:.2f} s\n", seconds_since(t0));
  return o;
}

}  // namespace pm2d
