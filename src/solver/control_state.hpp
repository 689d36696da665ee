// The run's control and monitor state outside the stores: the loading controller's rate and
// adaptive average, the peak trackers, the external-work tally and the energy put in. One
// field table, like the stores' (core/field_table.hpp), so the checkpoint writes and reads
// it from this one list (src/io/checkpoint_sections.cpp: write_values / read_values), and a
// member added here cannot be forgotten by the restart.
//
// The fields are split between two checkpoint sections for compatibility with files written
// before the post-peak rule existed: "solver" (always present) and "stop" (optional).
#pragma once
#include <cstdint>

#include "core/types.hpp"

namespace pm2d {

/// Which checkpoint section a control field belongs to.
enum ControlSection : unsigned { kSolverSection = 1u << 8, kStopSection = 1u << 9 };

struct ControlState {
  double rate = 0;          ///< current platen speed, m/step (or m/s with real masses)
  double peak_stress = 0;   ///< Pa, largest σ_v so far
  double disp_at_peak = 0;  ///< m
  double work_ext = 0;      ///< J, work of the imposed platen motion
  V2 prev_top_force;        ///< N, for the trapezoidal work increment
  bool energy = true;       ///< tally dissipation per contact (template flag of the kernels)
  double energy_in0 = 0;    ///< J, kinetic + strain energy at set-up (for the guard)
  double last_ratio = 0;    ///< unbalanced ratio at the last adaptive update
  double ratio_avg = 0;     ///< its exponential average (adaptive control state)
  /// The post-peak stop's reference (loading.stop_kinetic_ratio > 0): the largest σ_v seen
  /// in a quasi-static state, sampled every solver.guard_every_steps. A peak reached in a
  /// dynamic state (kinetic/strain above the limit) does not count. < 0 after reading a
  /// checkpoint without the "stop" section: not known.
  double qs_peak_stress = 0;   ///< Pa
  double qs_disp_at_peak = 0;  ///< m

  /// f(name, value, section) for every field, in checkpoint order.
  template <class F>
  void for_each_field(F&& f) {
    f("rate", rate, kSolverSection);
    f("peak_stress", peak_stress, kSolverSection);
    f("disp_at_peak", disp_at_peak, kSolverSection);
    f("work_ext", work_ext, kSolverSection);
    f("prev_top_force", prev_top_force, kSolverSection);
    f("energy", energy, kSolverSection);
    f("energy_in0", energy_in0, kSolverSection);
    f("last_ratio", last_ratio, kSolverSection);
    f("ratio_avg", ratio_avg, kSolverSection);
    f("qs_peak_stress", qs_peak_stress, kStopSection);
    f("qs_disp_at_peak", qs_disp_at_peak, kStopSection);
  }
};

}  // namespace pm2d
