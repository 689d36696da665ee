// VTK XML writer (file format: "VTK File Formats", XML section, UnstructuredGrid with
// appended data; header_type UInt64: each appended block is its byte count as UInt64
// followed by the bytes, and a DataArray's offset is the position of its block after '_';
// in base64 the header and the data are encoded separately and offsets count characters).
#include "io/vtk.hpp"

#include <fmt/format.h>

#include <bit>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace pm2d {
namespace {

const char* type_name(VtkType t) {
  switch (t) {
    case VtkType::Float64: return "Float64";
    case VtkType::Int32: return "Int32";
    case VtkType::UInt8: return "UInt8";
  }
  return "?";
}

std::string xml_escape(std::string_view s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string xml_unescape(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '&') {
      static const std::pair<const char*, char> kEnt[] = {{"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}};
      bool done = false;
      for (const auto& [e, ch] : kEnt)
        if (s.compare(i, std::strlen(e), e) == 0) {
          out += ch;
          i += std::strlen(e) - 1;
          done = true;
          break;
        }
      if (done) continue;
    }
    out += s[i];
  }
  return out;
}

std::string base64(std::string_view in) {
  static constexpr char kAlpha[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const auto a = static_cast<unsigned char>(in[i]), b = static_cast<unsigned char>(in[i + 1]),
               c = static_cast<unsigned char>(in[i + 2]);
    out += kAlpha[a >> 2];
    out += kAlpha[((a & 3) << 4) | (b >> 4)];
    out += kAlpha[((b & 15) << 2) | (c >> 6)];
    out += kAlpha[c & 63];
  }
  if (i < in.size()) {
    const auto a = static_cast<unsigned char>(in[i]);
    const auto b = i + 1 < in.size() ? static_cast<unsigned char>(in[i + 1]) : 0u;
    out += kAlpha[a >> 2];
    out += kAlpha[((a & 3) << 4) | (b >> 4)];
    out += i + 1 < in.size() ? kAlpha[(b & 15) << 2] : '=';
    out += '=';
  }
  return out;
}

/// One DataArray: its XML attributes and its values, kept as raw bytes.
struct Array {
  std::string name;  ///< empty: no Name attribute (Points)
  VtkType type;      ///< Float64 / Int32 / UInt8 or, for cells, Int64 via is_int64
  bool is_int64 = false;
  int components = 1;
  std::string bytes;
};

template <class T>
void append_pod(std::string& s, T v) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  s.append(buf, sizeof(T));
}

Array field_array(const VtkField& f, std::size_t n) {
  if (!f.data && n > 0) throw std::invalid_argument(fmt::format("VTK field '{}' has no data", f.name));
  if (f.components < 1 || f.components > 3)
    throw std::invalid_argument(fmt::format("VTK field '{}': {} components", f.name, f.components));
  if (f.type != VtkType::Float64 && f.components != 1)
    throw std::invalid_argument(fmt::format("VTK field '{}': integer vectors are not supported", f.name));
  Array a{f.name, f.type, false, f.components == 1 ? 1 : 3, {}};
  switch (f.type) {
    case VtkType::Float64: {
      const auto* d = static_cast<const double*>(f.data);
      const auto* dy = static_cast<const double*>(f.data_y);
      a.bytes.reserve(n * sizeof(double) * static_cast<std::size_t>(a.components));
      for (std::size_t i = 0; i < n; ++i) {
        if (f.components == 1) {
          append_pod(a.bytes, d[i]);
        } else if (f.components == 2) {
          append_pod(a.bytes, dy ? d[i] : d[2 * i]);
          append_pod(a.bytes, dy ? dy[i] : d[2 * i + 1]);
          append_pod(a.bytes, 0.0);
        } else {
          for (int c = 0; c < 3; ++c) append_pod(a.bytes, d[3 * i + static_cast<std::size_t>(c)]);
        }
      }
      break;
    }
    case VtkType::Int32:
      a.bytes.assign(static_cast<const char*>(f.data), n * sizeof(std::int32_t));
      break;
    case VtkType::UInt8:
      a.bytes.assign(static_cast<const char*>(f.data), n);
      break;
  }
  return a;
}

Array points_array(std::size_t n, const double* x, const double* y) {
  Array a{"", VtkType::Float64, false, 3, {}};
  a.bytes.reserve(n * 3 * sizeof(double));
  for (std::size_t i = 0; i < n; ++i) {
    append_pod(a.bytes, x[i]);
    append_pod(a.bytes, y[i]);
    append_pod(a.bytes, 0.0);
  }
  return a;
}

/// ASCII rendering of an array's values.
std::string ascii_values(const Array& a) {
  std::string out;
  const char* p = a.bytes.data();
  const std::size_t size = a.is_int64 ? 8 : a.type == VtkType::Float64 ? 8 : a.type == VtkType::Int32 ? 4 : 1;
  for (std::size_t off = 0; off < a.bytes.size(); off += size) {
    if (off) out += ' ';
    if (a.is_int64) {
      std::int64_t v;
      std::memcpy(&v, p + off, 8);
      out += fmt::format("{}", v);
    } else if (a.type == VtkType::Float64) {
      double v;
      std::memcpy(&v, p + off, 8);
      out += fmt::format("{}", v);
    } else if (a.type == VtkType::Int32) {
      std::int32_t v;
      std::memcpy(&v, p + off, 4);
      out += fmt::format("{}", v);
    } else {
      out += fmt::format("{}", static_cast<unsigned>(static_cast<unsigned char>(p[off])));
    }
  }
  return out;
}

class VtuWriter {
 public:
  explicit VtuWriter(VtkEncoding enc) : enc_(enc) {}

  void array(const Array& a, int indent) {
    std::string attrs = fmt::format("type=\"{}\"", a.is_int64 ? "Int64" : type_name(a.type));
    if (!a.name.empty()) attrs += fmt::format(" Name=\"{}\"", xml_escape(a.name));
    if (a.components != 1) attrs += fmt::format(" NumberOfComponents=\"{}\"", a.components);
    const std::string pad(static_cast<std::size_t>(indent), ' ');
    if (enc_ == VtkEncoding::Ascii) {
      xml_ += fmt::format("{}<DataArray {} format=\"ascii\">\n{}{}\n{}</DataArray>\n", pad, attrs, pad,
                          ascii_values(a), pad);
      return;
    }
    xml_ += fmt::format("{}<DataArray {} format=\"appended\" offset=\"{}\"/>\n", pad, attrs, appended_.size());
    std::string header;
    append_pod(header, static_cast<std::uint64_t>(a.bytes.size()));
    if (enc_ == VtkEncoding::Raw) {
      appended_ += header;
      appended_ += a.bytes;
    } else {
      // The length header is encoded on its own, then the data (the convention VTK's
      // readers accept for base64 blocks; offsets count encoded characters).
      appended_ += base64(header);
      appended_ += base64(a.bytes);
    }
  }

  void open(const std::string& tag, int indent) { xml_ += fmt::format("{}<{}>\n", std::string(static_cast<std::size_t>(indent), ' '), tag); }
  void close(const std::string& tag, int indent) { xml_ += fmt::format("{}</{}>\n", std::string(static_cast<std::size_t>(indent), ' '), tag); }
  void raw(const std::string& s) { xml_ += s; }

  std::string finish() {
    std::string out;
    out.reserve(xml_.size() + appended_.size() + 256);
    out += "<?xml version=\"1.0\"?>\n";
    out += fmt::format(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\">\n",
        std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian");
    out += xml_;
    if (enc_ != VtkEncoding::Ascii) {
      out += fmt::format("  <AppendedData encoding=\"{}\">\n   _", enc_ == VtkEncoding::Raw ? "raw" : "base64");
      out += appended_;
      out += "\n  </AppendedData>\n";
    }
    out += "</VTKFile>\n";
    return out;
  }

 private:
  VtkEncoding enc_;
  std::string xml_;
  std::string appended_;
};

void check_field_names(const std::vector<VtkField>& fields) {
  for (std::size_t i = 0; i < fields.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (fields[i].name == fields[j].name)
        throw std::invalid_argument(fmt::format("VTK field '{}' given twice", fields[i].name));
}

/// Shared body: points, optional fields, cells of one type with NV vertices each.
void write_vtu(const std::string& path, std::size_t npts, const double* px, const double* py,
               std::size_t ncells, int nv, std::uint8_t cell_type, const std::int32_t* conn,
               const std::vector<VtkField>& point_fields, const std::vector<VtkField>& cell_fields,
               VtkEncoding enc) {
  check_field_names(point_fields);
  check_field_names(cell_fields);
  VtuWriter w(enc);
  w.open("UnstructuredGrid", 2);
  w.raw(fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", npts, ncells));
  if (!point_fields.empty()) {
    w.open("PointData", 6);
    for (const VtkField& f : point_fields) w.array(field_array(f, npts), 8);
    w.close("PointData", 6);
  }
  if (!cell_fields.empty()) {
    w.open("CellData", 6);
    for (const VtkField& f : cell_fields) w.array(field_array(f, ncells), 8);
    w.close("CellData", 6);
  }
  w.open("Points", 6);
  w.array(points_array(npts, px, py), 8);
  w.close("Points", 6);

  Array connectivity{"connectivity", VtkType::Int32, true, 1, {}};
  Array offsets{"offsets", VtkType::Int32, true, 1, {}};
  Array types{"types", VtkType::UInt8, false, 1, std::string(ncells, static_cast<char>(cell_type))};
  const std::size_t nidx = ncells * static_cast<std::size_t>(nv);
  connectivity.bytes.reserve(nidx * 8);
  offsets.bytes.reserve(ncells * 8);
  for (std::size_t k = 0; k < nidx; ++k) {
    const std::int64_t v = conn ? conn[k] : static_cast<std::int64_t>(k);
    if (v < 0 || static_cast<std::size_t>(v) >= npts)
      throw std::invalid_argument(fmt::format("VTK '{}': cell {} uses point {} of {}", path, k / static_cast<std::size_t>(nv), v, npts));
    append_pod(connectivity.bytes, v);
  }
  for (std::size_t c = 1; c <= ncells; ++c) append_pod(offsets.bytes, static_cast<std::int64_t>(c * static_cast<std::size_t>(nv)));
  w.open("Cells", 6);
  w.array(connectivity, 8);
  w.array(offsets, 8);
  w.array(types, 8);
  w.close("Cells", 6);
  w.close("Piece", 4);
  w.close("UnstructuredGrid", 2);
  write_file_atomic(path, w.finish());
}

constexpr std::uint8_t kVtkVertex = 1;
constexpr std::uint8_t kVtkLine = 3;

}  // namespace

void write_vtu_points(const std::string& path, std::size_t n, const double* x, const double* y,
                      const std::vector<VtkField>& point_fields, VtkEncoding enc) {
  write_vtu(path, n, x, y, n, 1, kVtkVertex, nullptr, point_fields, {}, enc);
}

void write_vtu_lines(const std::string& path, std::size_t npts, const double* px, const double* py,
                     std::size_t nlines, const std::int32_t* conn,
                     const std::vector<VtkField>& cell_fields,
                     const std::vector<VtkField>& point_fields, VtkEncoding enc) {
  if (nlines > 0 && !conn) throw std::invalid_argument(fmt::format("VTK '{}': lines without connectivity", path));
  write_vtu(path, npts, px, py, nlines, 2, kVtkLine, conn, point_fields, cell_fields, enc);
}

PvdSeries::PvdSeries(std::string dir, std::string name)
    : path_((dir.empty() ? std::string(".") : dir) + "/" + name + ".pvd") {
  std::ifstream in(path_);
  if (!in) return;
  static const std::regex ds(R"re(<DataSet\s+timestep="([^"]*)"[^>]*\sfile="([^"]*)")re");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, ds))
      entries_.emplace_back(std::strtod(m[1].str().c_str(), nullptr), xml_unescape(m[2]));
  }
}

void PvdSeries::add(double time, const std::string& file) {
  entries_.emplace_back(time, file);
  rewrite();
}

void PvdSeries::drop_after(double t) {
  std::erase_if(entries_, [t](const auto& e) { return e.first > t; });
  rewrite();
}

void PvdSeries::rewrite() const {
  std::string out = "<?xml version=\"1.0\"?>\n";
  out += fmt::format("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"{}\">\n  <Collection>\n",
                     std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian");
  for (const auto& [t, f] : entries_)
    out += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", t, xml_escape(f));
  out += "  </Collection>\n</VTKFile>\n";
  write_file_atomic(path_, out);
}

}  // namespace pm2d
