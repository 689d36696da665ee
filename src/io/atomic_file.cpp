#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pm2d {
namespace {

[[noreturn]] void sys_fail(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(fmt::format("{} '{}': {}", what, path, std::strerror(err)));
}

/// Directory holding PATH ("." for a bare file name).
std::string parent_dir(const std::string& path) {
  const std::string p = std::filesystem::path(path).parent_path().string();
  return p.empty() ? "." : p;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

void write_file_atomic(const std::string& path, std::string_view data) {
  const std::string tmp = fmt::format("{}.tmp.{}", path, ::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) sys_fail("cannot create temporary file for", path, errno);
  auto abandon = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    sys_fail(what, path, err);
  };
  const char* p = data.data();
  std::size_t left = data.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      abandon("cannot write");
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) abandon("cannot fsync");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    sys_fail("cannot close", path, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    sys_fail("cannot rename temporary file onto", path, err);
  }
  // Make the rename itself durable.
  const std::string dir = parent_dir(path);
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) sys_fail("cannot open directory of", path, errno);
  const int rc = ::fsync(dfd);
  const int err = errno;
  ::close(dfd);
  if (rc != 0 && err != EINVAL) sys_fail("cannot fsync directory of", path, err);
}

std::string CsvValue::str() const {
  return std::visit([](auto x) { return fmt::format("{}", x); }, v_);
}

CsvWriter::CsvWriter(std::string path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns)) {
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
  std::error_code ec;
  const bool exists = std::filesystem::exists(path_, ec);
  const std::string old = exists ? read_all(path_) : std::string();
  const auto eol = old.find('\n');
  if (old.empty() || eol == std::string::npos) {
    // New, empty or only a torn header: start afresh.
    f_ = std::fopen(path_.c_str(), "wb");
    if (!f_) sys_fail("cannot create CSV file", path_, errno);
    if (std::fprintf(f_, "%s\n", header.c_str()) < 0 || std::fflush(f_) != 0)
      sys_fail("cannot write", path_, errno);
    return;
  }
  if (old.substr(0, eol) != header)
    throw std::runtime_error(fmt::format("CSV file '{}' has header '{}', expected '{}'", path_,
                                         old.substr(0, eol), header));
  const auto last = old.rfind('\n');
  if (last + 1 != old.size() && ::truncate(path_.c_str(), static_cast<off_t>(last + 1)) != 0)
    sys_fail("cannot cut the torn last line of", path_, errno);
  for (std::size_t i = eol + 1; i <= last; ++i) rows_ += old[i] == '\n';
  open_append();
}

CsvWriter::~CsvWriter() {
  if (f_) std::fclose(f_);
}

void CsvWriter::open_append() {
  f_ = std::fopen(path_.c_str(), "ab");
  if (!f_) sys_fail("cannot open CSV file", path_, errno);
}

void CsvWriter::row(std::initializer_list<CsvValue> values) { write_row(values.begin(), values.size()); }
void CsvWriter::row(const std::vector<CsvValue>& values) { write_row(values.data(), values.size()); }

void CsvWriter::write_row(const CsvValue* v, std::size_t n) {
  if (n != columns_.size())
    throw std::logic_error(fmt::format("CSV '{}': row of {} values for {} columns", path_, n, columns_.size()));
  std::string line;
  for (std::size_t i = 0; i < n; ++i) {
    if (i) line += ',';
    line += v[i].str();
  }
  line += '\n';
  if (std::fwrite(line.data(), 1, line.size(), f_) != line.size() || std::fflush(f_) != 0)
    sys_fail("cannot append to", path_, errno);
  ++rows_;
}

void CsvWriter::truncate_to_rows(std::size_t n) {
  if (n >= rows_) return;
  std::fclose(f_);
  f_ = nullptr;
  const std::string text = read_all(path_);
  std::size_t off = text.find('\n');  // end of header
  for (std::size_t r = 0; r < n; ++r) off = text.find('\n', off + 1);
  if (::truncate(path_.c_str(), static_cast<off_t>(off + 1)) != 0) sys_fail("cannot truncate", path_, errno);
  rows_ = n;
  open_append();
}

}  // namespace pm2d

#include <sys/stat.h>

namespace pm2d {

DirLock::DirLock(const std::string& dir, const std::string& what) : dir_(dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create the output folder '{}': {}", dir, ec.message()));
  const std::string path = (std::filesystem::path(dir) / ".pm2d.lock").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) sys_fail("cannot open the lock file", path, errno);
  struct flock fl {};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;  // l_start = l_len = 0: the whole file
  if (::fcntl(fd, F_SETLK, &fl) != 0) {
    const int err = errno;
    if (err != EACCES && err != EAGAIN) {
      ::close(fd);
      sys_fail("cannot lock", path, err);
    }
    struct flock q {};
    q.l_type = F_WRLCK;
    q.l_whence = SEEK_SET;
    const bool known = ::fcntl(fd, F_GETLK, &q) == 0 && q.l_type != F_UNLCK && q.l_pid > 0;
    ::close(fd);
    throw FolderBusyError(fmt::format(
        "pm2d {}: the output folder {} is in use by another pm2d process{} (it holds the lock {}): two writers "
        "must not share a folder; wait for it to finish, stop it, or choose another folder",
        what, dir, known ? fmt::format(" (pid {})", q.l_pid) : std::string(), path));
  }
  fd_ = fd;
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

DirLock& DirLock::operator=(DirLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    dir_ = std::move(o.dir_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

void DirLock::check_present() const {
  if (fd_ < 0) return;
  struct stat mine {}, there {};
  const std::string path = (std::filesystem::path(dir_) / ".pm2d.lock").string();
  const bool lost = ::fstat(fd_, &mine) != 0 || mine.st_nlink == 0 || ::stat(path.c_str(), &there) != 0 ||
                    there.st_ino != mine.st_ino || there.st_dev != mine.st_dev;
  if (lost)
    throw FolderLostError(fmt::format(
        "the output folder {} was deleted (or replaced) while the run was writing it; the run stops, "
        "its results are gone",
        dir_));
}

}  // namespace pm2d
