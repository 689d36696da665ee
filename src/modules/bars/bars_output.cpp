// The bars module's row files (docs/outputs.md): bars.csv, one row per level per curve row, and
// bar_profile.csv, one row per element of every level at the same steps. bars.csv's first
// five columns are the original contract; the whole-bar summary and the ties' load share
// are appended, so that readers by column position keep working.
#include <filesystem>
#include <fstream>

#include "io/atomic_file.hpp"
#include "modules/bars/bars_module.hpp"
#include "scene/world.hpp"

namespace pm2d {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kBarsLegacyColumns = {"step", "disp_mm", "level", "height_m", "axial_stress_MPa"};
const std::vector<std::string>& bars_columns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c = kBarsLegacyColumns;
    c.insert(c.end(), {"max_axial_stress_MPa", "max_fibre_stress_MPa", "sum_N_over_load"});
    return c;
  }();
  return cols;
}
const std::vector<std::string>& bar_profile_columns() {
  static const std::vector<std::string> cols = {"step", "disp_mm", "level", "element", "x_mid_m", "N_kN", "M_kNm",
                                                "axial_stress_MPa", "extreme_fibre_stress_MPa"};
  return cols;
}
std::string first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  return line;
}

class BarsRows final : public ModuleRowOutput {
 public:
  explicit BarsRows(const std::string& dir) : dir_(dir) {}

  void resume(const World& w, std::size_t curve_rows) override {
    const FrameModule& bars = *w.modules.find<FrameModule>();
    if (fs::exists(dir_ / "bars.csv")) {  // one row per level per curve row
      // A run started before the whole-bar columns existed continues its file as it began
      // (five columns, no bar_profile.csv): rows of one file never change their layout.
      std::string header;
      for (const std::string& col : kBarsLegacyColumns) header += (header.empty() ? "" : ",") + col;
      legacy_ = first_line(dir_ / "bars.csv") == header;
      bars_ = std::make_unique<CsvWriter>((dir_ / "bars.csv").string(), legacy_ ? kBarsLegacyColumns : bars_columns());
      const std::size_t levels = bars.bar_rows(w).size();
      if (bars_->rows() >= curve_rows * levels) bars_->truncate_to_rows(curve_rows * levels);
    }
    if (!legacy_ && fs::exists(dir_ / "bar_profile.csv")) {  // one row per element
      profile_ = std::make_unique<CsvWriter>((dir_ / "bar_profile.csv").string(), bar_profile_columns());
      const std::size_t elements = static_cast<std::size_t>(bars.frame.elements.size());
      if (profile_->rows() >= curve_rows * elements) profile_->truncate_to_rows(curve_rows * elements);
    }
  }

  void row(const World& w, std::uint64_t step, double disp_mm) override {
    const FrameModule& bars = *w.modules.find<FrameModule>();
    if (!bars_) bars_ = std::make_unique<CsvWriter>((dir_ / "bars.csv").string(), bars_columns());
    for (const BarRow& r : bars.bar_rows(w)) {
      if (legacy_) bars_->row({step, disp_mm, r.level, r.height_m, r.axial_stress_MPa});
      else bars_->row({step, disp_mm, r.level, r.height_m, r.axial_stress_MPa, r.max_axial_stress_MPa,
                       r.max_fibre_stress_MPa, r.sum_N_over_load});
    }
    if (legacy_) return;
    if (!profile_) profile_ = std::make_unique<CsvWriter>((dir_ / "bar_profile.csv").string(), bar_profile_columns());
    for (const BarProfileRow& r : bars.bar_profile())
      profile_->row({step, disp_mm, r.level, r.element, r.x_mid_m, r.N_kN, r.M_kNm, r.axial_stress_MPa,
                     r.extreme_fibre_stress_MPa});
  }

 private:
  fs::path dir_;
  std::unique_ptr<CsvWriter> bars_, profile_;
  bool legacy_ = false;  ///< resumed a run whose bars.csv has the original five columns
};

}  // namespace

std::unique_ptr<ModuleRowOutput> FrameModule::row_output(const std::string& dir) const {
  return std::make_unique<BarsRows>(dir);
}

}  // namespace pm2d
