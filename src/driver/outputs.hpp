// The output folder of a run (docs/cases.md §4): curve.csv, summary.json, vtk/.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "driver/measure.hpp"
#include "io/atomic_file.hpp"

namespace pm2d {

class MechanismOutput;  // driver/mechanism.hpp: mechanism.csv

class RunOutputs {
 public:
  RunOutputs(std::string dir, const World& w);
  ~RunOutputs();
  void curve_row(const CurvePoint& p);
  /// bars.csv rows of this step (one per level; nothing without bars) and bar_profile.csv
  /// rows (one per element of every level).
  void bar_rows(const World& w, std::uint64_t step, double disp_mm);
  void vtk_state(World& w, const Solver& s);
  void summary(World& w, const Solver& s, const CurveRecorder& rec, const std::string& status,
               const std::string& message, double wall_seconds, double step_seconds, int threads);
  void generation_summary(World& w);
  static const std::vector<std::string>& curve_columns();

  OutputCursors cursors() const;
  /// Resume at cursor C: curve.csv keeps exactly C.curve_rows rows (rewritten from POINTS,
  /// the checkpointed rows, if the file holds fewer) and the VTK series drop the frames
  /// written after the checkpoint.
  void resume(const OutputCursors& c, const std::vector<CurvePoint>& points);

 private:
  /// DIR/new-contacts_TAG.vtu of the frame (materials.new_contacts only).
  std::string dir_;
  std::unique_ptr<CsvWriter> curve_;
  std::unique_ptr<CsvWriter> bars_;
  std::unique_ptr<CsvWriter> bar_profile_;  ///< bar_profile.csv, at the bars.csv steps
  bool legacy_bars_ = false;  ///< resumed a run whose bars.csv has the original five columns
  std::unique_ptr<MechanismOutput> mech_;  ///< mechanism.csv, row for row with curve.csv
  const World* world_;
  struct Vtk;
  std::unique_ptr<Vtk> vtk_;
};

}  // namespace pm2d
