// Crash-safe file output: whole-file atomic replacement and an appending CSV writer.
//
// write_file_atomic follows the usual POSIX recipe (temp file in the same directory, fsync,
// rename, fsync of the directory) so that a reader sees either the old or the new content,
// never a torn file, even after a power loss (docs/architecture.md lesson 9).
//
// CsvWriter appends one row at a time and flushes each row to the OS (no fsync per row: a
// crash may lose the last rows, which resume regenerates — truncate_to_rows drops rows
// written after the checkpoint being resumed). Numbers are formatted with fmt's shortest
// round-trip form, so a value read back is the value written.
#pragma once
#include <cstdint>
#include <cstdio>
#include <stdexcept>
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

namespace pm2d {

/// Another pm2d process holds the lock of an output folder (see DirLock).
struct FolderBusyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The output folder of a run was deleted (or its lock file removed) while the run was going.
struct FolderLostError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Exclusive lock of an output folder, held for the life of the object: every command that
/// writes a folder (run, resume, generate) takes it before it changes anything there, so two
/// writers never share a folder. It is a POSIX record lock (fcntl F_SETLK, also across NFS
/// clients) on DIR/.pm2d.lock, created empty if needed and never written or deleted
/// (unlinking a lock file lets a waiter and a newcomer lock two different inodes), so the
/// kernel releases it when the process dies, however it dies, and a refused writer learns the
/// holder's pid from F_GETLK. POSIX locks belong to the process: a second DirLock of the same
/// folder in the same process is not refused, and closing any other descriptor of the lock
/// file would drop the lock (pm2d opens it only here).
class DirLock {
 public:
  DirLock() = default;
  /// Creates DIR if needed and locks it; throws FolderBusyError (naming the folder and the
  /// holder's pid) if another process holds it, std::runtime_error on a system error.
  /// WHAT names the command for the message ("run", "resume", "generate").
  DirLock(const std::string& dir, const std::string& what);
  ~DirLock();
  DirLock(DirLock&& o) noexcept : dir_(std::move(o.dir_)), fd_(o.fd_) { o.fd_ = -1; }
  DirLock& operator=(DirLock&& o) noexcept;
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

  bool held() const { return fd_ >= 0; }
  /// Throws FolderLostError when the folder or its lock file has been deleted since the lock
  /// was taken (the lock file's link count is 0, or DIR no longer holds that file). One
  /// fstat and one stat: called at output rows and checkpoints, not per step.
  void check_present() const;

 private:
  std::string dir_;
  int fd_ = -1;
};

}  // namespace pm2d
