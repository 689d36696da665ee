// ParaView output: VTK XML UnstructuredGrid (.vtu) files and .pvd time series.
//
// Two geometries cover pm2d's needs: point clouds (particles, as VTK_VERTEX cells, drawn
// with ParaView's point gaussian or glyph filters using a "radius" field) and line segments
// (contacts, bar elements; VTK_LINE cells). Data are written appended and uncompressed,
// raw binary by default (the smallest and fastest uncompressed form ParaView reads; base64
// keeps the file pure XML, ASCII is for debugging). Every file is written with
// write_file_atomic, so ParaView never sees a half-written frame.
//
// Fields point at the caller's arrays (no copies until encoding): SoA 2D vectors are passed
// as two arrays and written as 3-component vectors with z = 0.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pm2d {

enum class VtkType : std::uint8_t { Float64, Int32, UInt8 };
enum class VtkEncoding : std::uint8_t { Raw, Base64, Ascii };

struct VtkField {
  std::string name;
  VtkType type = VtkType::Float64;
  const void* data = nullptr;    ///< n × components values, interleaved (or x of a SoA pair)
  const void* data_y = nullptr;  ///< SoA 2D vector: the y array (components == 2)
  int components = 1;            ///< 1, 2 (written as 3 with z = 0) or 3

  static VtkField scalar(std::string name, const double* v) { return {std::move(name), VtkType::Float64, v, nullptr, 1}; }
  static VtkField scalar(std::string name, const std::int32_t* v) { return {std::move(name), VtkType::Int32, v, nullptr, 1}; }
  static VtkField scalar(std::string name, const std::uint8_t* v) { return {std::move(name), VtkType::UInt8, v, nullptr, 1}; }
  /// 2D vector from two arrays (x[i], y[i]).
  static VtkField vector2(std::string name, const double* x, const double* y) { return {std::move(name), VtkType::Float64, x, y, 2}; }
  /// Interleaved vector of 2 or 3 doubles per item.
  static VtkField interleaved(std::string name, const double* v, int components) { return {std::move(name), VtkType::Float64, v, nullptr, components}; }
};

/// N points at (x[i], y[i], 0), one VTK_VERTEX cell each, with per-point fields.
void write_vtu_points(const std::string& path, std::size_t n, const double* x, const double* y,
                      const std::vector<VtkField>& point_fields, VtkEncoding enc = VtkEncoding::Raw);

/// NPTS points (px, py), NLINES segments conn[2k] – conn[2k+1] (VTK_LINE), with per-cell and
/// optional per-point fields.
void write_vtu_lines(const std::string& path, std::size_t npts, const double* px, const double* py,
                     std::size_t nlines, const std::int32_t* conn,
                     const std::vector<VtkField>& cell_fields,
                     const std::vector<VtkField>& point_fields = {},
                     VtkEncoding enc = VtkEncoding::Raw);

/// A .pvd collection DIR/NAME.pvd, rewritten atomically on every add. Opening an existing
/// series keeps its entries (resume); drop_after removes frames past a checkpoint.
class PvdSeries {
 public:
  PvdSeries(std::string dir, std::string name);
  /// Adds a frame at TIME; FILE is relative to DIR.
  void add(double time, const std::string& file);
  /// Removes the entries with time > T and rewrites the file.
  void drop_after(double t);
  const std::vector<std::pair<double, std::string>>& entries() const { return entries_; }
  const std::string& path() const { return path_; }

 private:
  void rewrite() const;
  std::string path_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace pm2d
