// Optional physics as modules (docs/architecture.md, "Modules").
//
// Everything a scene may or may not have — today the bars (frame elements, links, end plates)
// and the new contacts — is a Module. A scene holds the modules its case asked for in
// World::modules, in registry order (src/modules/registry.cpp); "off" is absence from that
// list, as in LAMMPS's per-phase fix lists. The step (src/solver/step.cpp) calls each hook
// once per step and phase; the loops inside a hook are the module's own, so there is no
// virtual call inside a hot loop.
//
// A module owns: its build (ModuleType::build), its stiffness bounds and masses, its hooks
// in the step, its energy terms, its guard check, its checkpoint sections (written and read
// in the module's own folder), its VTK series and its output files, and its part of the
// state hash. Adding a module is one folder under src/modules/ and one line in
// src/modules/registry.cpp.
//
// Hooks named *_omp are called by every thread inside the step's OpenMP parallel region
// (orphaned work-sharing); *_single ones by one thread (omp single, implicit barrier after).
// Accumulation orders must be fixed, so results stay bitwise the same at any thread count.
#pragma once
#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "scene/case.hpp"

namespace pm2d {

struct World;
struct Monitor;
struct Hasher;
struct CheckpointSectionDef;
class JsonObject;

/// A VTK file a module wrote for one frame: the series (its .pvd name) and the file name
/// relative to the vtk/ folder.
struct VtkFile {
  std::string series, file;
};

/// A module's own files beside curve.csv (the bars' bars.csv and bar_profile.csv), written
/// a block of rows per curve row. Made by Module::row_output, owned by the run's outputs
/// (src/driver/outputs.cpp), which calls it in step with curve.csv.
class ModuleRowOutput {
 public:
  virtual ~ModuleRowOutput() = default;
  /// Resume: curve.csv keeps CURVE_ROWS rows; cut the module's files to the rows that match.
  virtual void resume(const World& w, std::size_t curve_rows) = 0;
  /// The rows for the curve row at STEP (top platen displacement DISP_MM).
  virtual void row(const World& w, std::uint64_t step, double disp_mm) = 0;
};

class Module {
 public:
  virtual ~Module() = default;
  /// A deep copy (Worlds are copyable: benchmarks and tests copy them).
  virtual std::unique_ptr<Module> clone() const = 0;
  /// The registry name ("bars", "new-contacts").
  virtual const char* name() const = 0;
  /// What `pm2d info` lists as assembled (e.g. {"frame", "links", "plates"}).
  virtual std::vector<std::string> parts() const { return {name()}; }

  // --- set-up (Solver::setup, modules in list order) -------------------------------------
  /// After the particles' own bounds from pair and wall contacts: add the module's.
  virtual void add_stiffness_bounds(World&) {}
  /// Masses of the module's own bodies: density scaling (DT the step) or real (DT = 0).
  virtual void set_masses(const World&, double /*dt*/, double /*safety*/, MassMode) {}
  /// Real masses: the module's smallest critical timestep (INFINITY: none) and who sets it.
  virtual double critical_dt(std::string* /*who*/) const { return INFINITY; }
  /// After every mass and Δt is final.
  virtual void after_masses(World&) {}

  // --- phases of the step (src/solver/step.cpp, in this order) ---------------------------
  // The *_omp hooks run on every thread of the step's team: a hook's loops are `omp for`
  // worksharing, and the hook returns after a barrier (team_barrier(), core/spin_barrier.hpp,
  // or an OpenMP one), so that the next phase sees everything it wrote.
  /// Serial, before the parallel region (e.g. bodies slaved to the module's nodes).
  virtual void before_step(World&) {}
  /// Before the contact forces (e.g. rebuild a neighbour list).
  virtual void before_forces_omp(World&) {}
  /// After the pair and wall-contact batches: the module's forces on the particles.
  virtual void forces_omp(World&, bool /*energy*/) {}
  /// After the wall contacts' reactions are summed, before the loading control reads them.
  virtual void wall_reactions_single(World&) {}
  /// After the walls moved (e.g. plate reactions handed to nodes).
  virtual void after_walls_single(World&) {}
  /// After the particles are integrated: the module's own bodies.
  virtual void integrate_omp(World&, double /*damping*/, double /*dt*/) {}

  // --- monitors ---------------------------------------------------------------------------
  /// Adds the module's kinetic, strain, damping and dissipated energy to M.
  virtual void add_energy(Monitor&) const {}
  /// Kinetic energy alone (the stability guard), J.
  virtual double kinetic_energy() const { return 0.0; }
  /// Cumulative work done on the model by the module's prescribed motions, J.
  virtual double external_work() const { return 0.0; }
  /// Guard: a description of the first entity with a non-finite state, or "".
  virtual std::string non_finite() const { return {}; }
  /// The module's part of the state hash.
  virtual void hash(Hasher&) const {}

  // --- output -----------------------------------------------------------------------------
  /// One VTK frame: writes the module's files into DIR with TAG and lists them in FILES.
  virtual void vtk(const World&, const std::string& /*dir*/, const std::string& /*tag*/,
                   std::vector<VtkFile>& /*files*/) const {}
  /// The module's entries of summary.json.
  virtual void summary(const World&, JsonObject&) const {}
  /// The module's row files in the output folder DIR (null: none). Creates no file yet.
  virtual std::unique_ptr<ModuleRowOutput> row_output(const std::string& /*dir*/) const { return nullptr; }
};

/// A module with value semantics (copying deep-copies).
class ModulePtr {
 public:
  ModulePtr() = default;
  ModulePtr(std::unique_ptr<Module> p) : p_(std::move(p)) {}  // NOLINT: implicit by design
  ModulePtr(const ModulePtr& o) : p_(o.p_ ? o.p_->clone() : nullptr) {}
  ModulePtr(ModulePtr&&) noexcept = default;
  ModulePtr& operator=(const ModulePtr& o) {
    if (this != &o) p_ = o.p_ ? o.p_->clone() : nullptr;
    return *this;
  }
  ModulePtr& operator=(ModulePtr&&) noexcept = default;
  Module* get() const { return p_.get(); }
  Module* operator->() const { return p_.get(); }
  Module& operator*() const { return *p_; }

 private:
  std::unique_ptr<Module> p_;
};

/// The modules of a scene, in registry order.
class ModuleList {
 public:
  void add(std::unique_ptr<Module> m) { list_.emplace_back(std::move(m)); }
  std::size_t size() const { return list_.size(); }
  bool empty() const { return list_.empty(); }
  auto begin() const { return list_.begin(); }
  auto end() const { return list_.end(); }
  /// The module of type M, or null: for what only that module has (its own outputs).
  template <class M>
  M* find() const {
    for (const ModulePtr& p : list_)
      if (auto* m = dynamic_cast<M*>(p.get())) return m;
    return nullptr;
  }
  /// Calls F(Module&) for each module in order.
  template <class F>
  void each(F&& f) const {
    for (const ModulePtr& p : list_) f(*p);
  }

 private:
  std::vector<ModulePtr> list_;
};

/// One kind of module in the registry (src/modules/registry.cpp).
struct ModuleType {
  const char* name;
  /// Checks the module's case keys against each other and the specimen (InputError naming
  /// the key); called before the (slow) generation. nullptr: nothing to check.
  void (*validate)(const Case& cs);
  /// Builds the module when the case asks for it, else returns null. May add wall
  /// contacts and walls to W (the caller colours them afterwards).
  std::unique_ptr<Module> (*build)(const Case& cs, World& w);
  /// Built after the contacts are coloured (it refers to contacts by their final index).
  bool after_colouring;
  /// Whether the case asks for the module (a checkpoint without its sections is incomplete).
  bool (*wanted)(const Case& cs);
  /// Its checkpoint sections, in file order (src/io/checkpoint_sections.hpp).
  std::span<const CheckpointSectionDef> (*sections)();
};

/// Every module kind, in the order a scene holds them.
std::span<const ModuleType> module_types();

}  // namespace pm2d
