// The output folder of a run (CASES.md §4): curve.csv, summary.json, vtk/.
#pragma once
#include <memory>
#include <string>

#include "driver/measure.hpp"
#include "io/atomic_file.hpp"

namespace pm2d {

class RunOutputs {
 public:
  RunOutputs(std::string dir, const World& w);
  ~RunOutputs();
  void curve_row(const CurvePoint& p);
  void vtk_state(World& w, const Solver& s);
  void summary(World& w, const Solver& s, const CurveRecorder& rec, const std::string& status,
               const std::string& message, double wall_seconds, double step_seconds, int threads);
  void generation_summary(World& w);
  static const std::vector<std::string>& curve_columns();

 private:
  std::string dir_;
  std::unique_ptr<CsvWriter> curve_;
  struct Vtk;
  std::unique_ptr<Vtk> vtk_;
};

}  // namespace pm2d
