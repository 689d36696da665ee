// The run driver behind `pm2d run` / `info` / `generate`: case → World → steps → outputs
// (CASES.md §3–4). Kept out of src/cli so that system tests can call it in-process.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "scene/case.hpp"

namespace pm2d {

enum ExitCode : int { kExitCompleted = 0, kExitFailed = 1, kExitUsage = 2, kExitInterrupted = 3 };

struct RunOptions {
  std::string out_dir;     ///< output folder (created)
  int threads = 0;         ///< 0: case value, then OpenMP default
  bool quiet = false;      ///< no progress output at all (tests)
  /// Behave as if SIGTERM arrived during this step (checkpoint, exit 3); 0: never. For
  /// split-run tests (`--stop-after-step`, hidden from --help).
  std::uint64_t stop_after_step = 0;
  /// `pm2d run --overwrite`: out_dir may hold an earlier run, whose files are deleted first.
  bool overwrite = false;
};

/// A command line that cannot be carried out as given (exit code 2, kExitUsage), e.g. a
/// `pm2d run` into a folder that holds an earlier run, without --overwrite.
struct UsageError : InputError {
  using InputError::InputError;
};

/// Runs the case; returns the exit code of CASES.md §3. Writes everything into out_dir.
/// A folder that already holds a run (curve.csv, bars.csv, summary.json, VTK series or
/// checkpoints) is refused with UsageError — a new run must neither append to its files nor
/// mix checkpoints with it — unless opt.overwrite, which deletes those files first.
int run_case(const Case& cs, const RunOptions& opt);

/// `pm2d resume DIR`: continues the run in DIR from its newest valid checkpoint (falling
/// back to older ones, each rejection explained), with the case stored in the checkpoint,
/// which must equal DIR/case.resolved.toml. opt.out_dir is ignored (DIR is the output).
/// Throws InputError when no checkpoint can be used; DIR is then unchanged.
int resume_case(const std::string& dir, const RunOptions& opt);

/// `pm2d inspect-checkpoint FILE`: prints header, sections, sizes, checksums; 0 if valid.
int inspect_checkpoint_file(const std::string& path);

/// `pm2d info`: model size, modules, stiffness bounds, estimated steps. Returns the text.
std::string info_case(const Case& cs);

/// `pm2d generate`: the assembly only (summary.json + VTK), no step.
int generate_case(const Case& cs, const RunOptions& opt);

/// Set by SIGINT/SIGTERM; the step loop checks it after each step, then writes a
/// checkpoint and returns kExitInterrupted with the resume command in its message.
void install_signal_handlers();
bool stop_requested();

}  // namespace pm2d
