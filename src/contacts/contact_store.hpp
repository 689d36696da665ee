// Structure-of-arrays stores of contacts (docs/model.md §2) and of particle–wall contacts
// (platens §3.2, later end plates §4.4).
//
// Contacts are stored in batch order: the colouring (src/contacts/colouring.*) permutes the
// columns once at set-up so that every batch is a contiguous index range; the serial
// reference loop then visits contacts in the same order as the coloured loop, which makes
// the two bitwise identical (docs/architecture.md lessons 2 and 8).
#pragma once
#include <cstdint>
#include <vector>

#include "contacts/colouring.hpp"
#include "core/column.hpp"
#include "core/field_table.hpp"
#include "core/types.hpp"

namespace pm2d {

/// History of the contact law (docs/model.md §2.4) as columns: 6 doubles + 1 B = 49 B/contact.
struct HistoryColumns {
  Column<Real> Fn, Fs;          ///< N; Fn > 0 tension, Fs in the contact's tangent frame
  Column<Real> un, us;          ///< accumulated opening / slip at the contact point, m
  Column<Real> un_max, us_max;  ///< largest opening, largest |slip|
  Column<std::uint8_t> crack;   ///< 0 intact, 1 cracked tensile, 2 cracked shear
  Column<Real> dissipated;      ///< J, cumulative damage/friction work of the contact

  template <class F>
  void for_each_history(F&& f) {
    f("Fn", Fn, kHot | kCheckpoint | kHash | kVtk);
    f("Fs", Fs, kHot | kCheckpoint | kHash);
    f("un", un, kHot | kCheckpoint | kHash);
    f("us", us, kHot | kCheckpoint | kHash);
    f("un_max", un_max, kHot | kCheckpoint | kHash);
    f("us_max", us_max, kHot | kCheckpoint | kHash);
    f("crack", crack, kHot | kCheckpoint | kHash | kVtk);
    f("dissipated", dissipated, kHot | kCheckpoint);
  }
};

/// Particle–particle contacts. Per contact: a, b (8 B), A, d0, fa (24 B), type (1 B),
/// L (8 B, cold) + history (57 B) ≈ 98 B/contact.
struct ContactStore : HistoryColumns {
  Column<Index> a, b;       ///< particle indices
  Column<Real> A;           ///< A_c = L_c t, m²
  Column<Real> d0;          ///< initial centre distance d, m
  Column<Real> fa;          ///< d_A / d: contact point on the line of centres
  Column<ContactType> type; ///< s–s, m–s, m–m
  Column<Real> L;           ///< L_c, m (cold)
  std::vector<Batch> batches;    ///< contiguous ranges, in execution order

  std::size_t size() const { return a.size(); }

  template <class F>
  void for_each_field(F&& f) {
    f("a", a, kHot | kCheckpoint);
    f("b", b, kHot | kCheckpoint);
    f("A", A, kHot | kCheckpoint);
    f("d0", d0, kHot | kCheckpoint);
    f("fa", fa, kHot | kCheckpoint);
    f("type", type, kCheckpoint | kVtk);
    f("L", L, kCheckpoint);
    for_each_history(f);
  }
};

/// Particle–wall contacts: the wall is a rigid body (platen or plate) whose surface is a
/// line; the contact point is the particle centre's projection on it (docs/model.md §3.2).
/// Per contact: p (4 B), wall, type (2 B), A, h0 (16 B), contact point xc, yc (16 B, written by the
/// kernel for the wall's reaction) + history (57 B) ≈ 94 B/contact.
struct WallContactStore : HistoryColumns {
  Column<Index> p;                 ///< particle
  Column<std::uint8_t> wall;       ///< index into the wall table of the World
  Column<ContactType> type;        ///< Platen or Plate (selects the law)
  Column<Real> A;                  ///< m²
  Column<Real> h0;                 ///< initial centre-to-surface distance, m
  Column<Real> xc, yc;             ///< current contact point
  std::vector<Batch> batches;

  std::size_t size() const { return p.size(); }

  template <class F>
  void for_each_field(F&& f) {
    f("p", p, kHot | kCheckpoint);
    f("wall", wall, kHot | kCheckpoint);
    f("type", type, kCheckpoint | kVtk);
    f("A", A, kHot | kCheckpoint);
    f("h0", h0, kHot | kCheckpoint);
    f("xc", xc, kHot);
    f("yc", yc, kHot);
    for_each_history(f);
  }
};

}  // namespace pm2d
