// The reinforced scene of the connector tests: a World with its FrameModule driven by the
// real Solver (src/solver/solver.cpp), plus the energy accessors the tests assert on.
#pragma once
#include <memory>
#include <string>

#include "support.hpp"

namespace pm2d::testing {

struct Reinforced {
  World w;
  FrameModule* fm = nullptr;
  std::unique_ptr<Solver> solver;
  bool parallel = false;  ///< force the parallel region even for a small scene (tests)
  std::string dt_who;

  explicit Reinforced(const Case& cs) : w(assemble(cs)) {
    fm = bars_of(w);
    solver = std::make_unique<Solver>(w);
    dt_who = solver->critical_entity();
  }
  void step() {
    if (parallel) solver->set_parallel(true);
    solver->step();
  }
  double kinetic() const { return solver->measure().kinetic; }
  double strain() const { return solver->measure().strain; }
  double damping() const { return solver->measure().damping; }
  double dissipated() const { return solver->measure().dissipated; }
  double external() const { return solver->measure().work_ext; }
  std::string hash() { return state_hash(w); }
};

}  // namespace pm2d::testing
