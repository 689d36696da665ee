// Crash-safe file output: whole-file atomic replacement and an appending CSV writer.
//
// write_file_atomic follows the usual POSIX recipe (temp file in the same directory, fsync,
// rename, fsync of the directory) so that a reader sees either the old or the new content,
// never a torn file, even after a power loss (STYLE.md lesson 9).
//
// CsvWriter appends one row at a time and flushes each row to the OS (no fsync per row: a
// crash may lose the last rows, which resume regenerates — truncate_to_rows drops rows
// written after the checkpoint being resumed). Numbers are formatted with fmt's shortest
// round-trip form, so a value read back is the value written.
#pragma once
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

namespace pm2d {

/// Replaces PATH with DATA atomically. On failure throws std::runtime_error naming the path
/// and the system error, removes the temporary file and leaves the old PATH intact.
void write_file_atomic(const std::string& path, std::string_view data);

/// One CSV cell: a double, a signed or an unsigned integer.
class CsvValue {
 public:
  template <class T, std::enable_if_t<std::is_arithmetic_v<T>, int> = 0>
  CsvValue(T v) {  // NOLINT: implicit by design, rows are written as {a, b, c}
    if constexpr (std::is_floating_point_v<T>) v_ = static_cast<double>(v);
    else if constexpr (std::is_signed_v<T>) v_ = static_cast<std::int64_t>(v);
    else v_ = static_cast<std::uint64_t>(v);
  }
  std::string str() const;

 private:
  std::variant<double, std::int64_t, std::uint64_t> v_;
};

class CsvWriter {
 public:
  /// Opens PATH for appending. A new or empty file gets the header line; an existing file
  /// must start with the same header (std::runtime_error otherwise) and a torn last line
  /// (no final newline, e.g. after a crash) is cut off.
  CsvWriter(std::string path, std::vector<std::string> columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// Appends one row (must have one value per column) and flushes it.
  void row(std::initializer_list<CsvValue> values);
  void row(const std::vector<CsvValue>& values);

  /// Keeps the header and the first N data rows, drops the rest (for resume).
  void truncate_to_rows(std::size_t n);

  std::size_t rows() const { return rows_; }
  const std::string& path() const { return path_; }

 private:
  void write_row(const CsvValue* v, std::size_t n);
  void open_append();

  std::string path_;
  std::vector<std::string> columns_;
  std::FILE* f_ = nullptr;
  std::size_t rows_ = 0;
};

}  // namespace pm2d
