// Checkpoint framing (header, tagged sections, crc32 per section), atomic file writes and
// the checkpoints/ folder. The sections themselves live in checkpoint_sections.cpp.
//
// The file write does not reuse write_file_atomic: it needs a fault-injection point for the
// disk-full test (PM2D_TEST_CHECKPOINT_FAIL_FROM=K makes the K-th and later checkpoint writes
// of the process fail with ENOSPC after half of the bytes, as a full disk would), and it
// must leave nothing behind that could be mistaken for a checkpoint.
#include "io/checkpoint.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <fmt/format.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "io/checkpoint_sections.hpp"

namespace pm2d {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'P', 'M', '2', 'D', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t kByteOrderMark = 0x01020304u;
constexpr std::size_t kHeaderBytes = 36;  // 32 bytes + their crc
constexpr std::size_t kMaxTag = 64;

std::uint32_t crc(const void* p, std::size_t n) {
  uLong c = crc32(0L, Z_NULL, 0);
  const auto* b = static_cast<const Bytef*>(p);
  while (n > 0) {  // zlib's length is a uInt: feed large payloads in pieces
    const uInt k = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
    c = crc32(c, b, k);
    b += k;
    n -= k;
  }
  return static_cast<std::uint32_t>(c);
}

template <class T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

/// One section as found in a file.
struct RawSection {
  std::string tag;
  std::size_t offset = 0;   ///< of the payload
  std::uint64_t size = 0;
  std::uint32_t crc_stored = 0, crc_actual = 0;
};

struct RawFile {
  std::uint32_t version = 0;
  unsigned real_size = 0, index_size = 0, size_t_size = 0;
  std::uint32_t count = 0;
  std::uint64_t step = 0;
  std::vector<RawSection> sections;
};

/// Checks the header (the first kHeaderBytes of B: magic, byte order, version, its crc, the
/// type sizes) into RAW; throws CheckpointError on the first fault.
void check_header(std::string_view b, const std::string& name, RawFile& raw) {
  auto bad = [&](const std::string& what) { throw CheckpointError(fmt::format("checkpoint '{}': {}", name, what)); };
  if (b.size() < sizeof(kMagic) || std::memcmp(b.data(), kMagic, sizeof(kMagic)) != 0)
    bad("not a pm2d checkpoint (no PM2DCKPT magic at the start)");
  if (b.size() < kHeaderBytes) bad(fmt::format("truncated: {} bytes, shorter than the {}-byte header", b.size(), kHeaderBytes));
  const char* h = b.data();
  const auto mark = load<std::uint32_t>(h + 12);
  if (mark == 0x04030201u) bad("written on a machine of the other byte order");
  if (mark != kByteOrderMark) bad("corrupt header (byte-order mark)");
  raw.version = load<std::uint32_t>(h + 8);
  if (raw.version != kCheckpointFormatVersion)
    bad(fmt::format("format version {}, this pm2d reads version {}", raw.version, kCheckpointFormatVersion));
  if (load<std::uint32_t>(h + 32) != crc(h, 32)) bad("corrupt header (checksum mismatch)");
  raw.real_size = static_cast<unsigned char>(h[16]);
  raw.index_size = static_cast<unsigned char>(h[17]);
  raw.size_t_size = static_cast<unsigned char>(h[18]);
  if (raw.real_size != sizeof(Real) || raw.index_size != sizeof(Index) || raw.size_t_size != sizeof(std::size_t))
    bad(fmt::format("written with sizeof(Real, Index, size_t) = ({}, {}, {}), this pm2d uses ({}, {}, {})",
                    raw.real_size, raw.index_size, raw.size_t_size, sizeof(Real), sizeof(Index), sizeof(std::size_t)));
  raw.count = load<std::uint32_t>(h + 20);
  raw.step = load<std::uint64_t>(h + 24);
}

/// Checks the header and the framing (lengths, header crcs, trailing bytes) and computes each
/// payload's crc; throws CheckpointError on the first structural fault. Payload crc
/// mismatches are recorded, not thrown (inspect_checkpoint reports all of them).
/// RAW receives what was parsed before a fault.
void walk(std::string_view b, const std::string& name, RawFile& raw) {
  auto bad = [&](const std::string& what) { throw CheckpointError(fmt::format("checkpoint '{}': {}", name, what)); };
  check_header(b, name, raw);
  std::size_t pos = kHeaderBytes;
  for (std::uint32_t k = 0; k < raw.count; ++k) {
    const std::string which = fmt::format("section {} of {}", k + 1, raw.count);
    const std::size_t start = pos;
    if (b.size() - pos < 4) bad(fmt::format("truncated at byte {}: {} is missing", b.size(), which));
    const auto tl = load<std::uint32_t>(b.data() + pos);
    if (tl == 0 || tl > kMaxTag) bad(fmt::format("corrupt header of {} (tag length {})", which, tl));
    if (b.size() - pos < 4 + tl + 16) bad(fmt::format("truncated at byte {} in the header of {}", b.size(), which));
    RawSection s;
    s.tag.assign(b.data() + pos + 4, tl);
    pos += 4 + tl;
    s.size = load<std::uint64_t>(b.data() + pos);
    s.crc_stored = load<std::uint32_t>(b.data() + pos + 8);
    if (load<std::uint32_t>(b.data() + pos + 12) != crc(b.data() + start, pos + 12 - start))
      bad(fmt::format("corrupt header of {} (checksum mismatch)", which));
    pos += 16;
    s.offset = pos;
    if (s.size > b.size() - pos)
      bad(fmt::format("truncated: section '{}' needs {} bytes, the file ends {} bytes after its start", s.tag,
                      s.size, b.size() - pos));
    s.crc_actual = crc(b.data() + pos, s.size);
    pos += s.size;
    raw.sections.push_back(std::move(s));
  }
  if (pos != b.size()) bad(fmt::format("{} unexpected bytes after the last section", b.size() - pos));
}

/// The bytes of the checkpoint file PATH, its header read and checked first: a path that is
/// not a regular file (a directory, /dev/zero, a FIFO) or whose first kHeaderBytes are not a
/// valid header is refused before the rest is read, so that a 10 GB file that is not a
/// checkpoint is refused at once (and never allocated). *SIZE (when given) receives the
/// file's size once it is known to be a regular file, else stays -1.
std::string read_bytes(const std::string& path, std::int64_t* size = nullptr) {
  auto bad = [&](const std::string& what) { throw CheckpointError(fmt::format("checkpoint '{}': {}", path, what)); };
  if (size) *size = -1;
  // O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) bad(fmt::format("cannot open: {}", std::strerror(errno)));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) bad(fmt::format("cannot stat: {}", std::strerror(errno)));
  if (S_ISDIR(st.st_mode)) bad("is a directory, not a checkpoint file");
  if (!S_ISREG(st.st_mode)) bad("is not a regular file (a device, FIFO or socket), not a checkpoint");
  if (size) *size = static_cast<std::int64_t>(st.st_size);
  std::string bytes;
  auto read_upto = [&](std::size_t n) {  // appends up to N bytes; false at the end of the file
    const std::size_t at = bytes.size();
    bytes.resize(at + n);
    std::size_t got = 0;
    while (got < n) {
      const ssize_t r = ::read(fd, bytes.data() + at + got, n - got);
      if (r < 0) {
        if (errno == EINTR) continue;
        bad(fmt::format("cannot read: {}", std::strerror(errno)));
      }
      if (r == 0) break;
      got += static_cast<std::size_t>(r);
    }
    bytes.resize(at + got);
    return got == n;
  };
  read_upto(kHeaderBytes);
  RawFile header;
  check_header(bytes, path, header);  // throws for anything that is not a checkpoint of this pm2d
  const auto rest = static_cast<std::size_t>(std::max<off_t>(st.st_size, 0));
  constexpr std::size_t kProbe = 1 << 16;
  bytes.reserve(std::max(rest, kHeaderBytes) + kProbe);
  if (rest > bytes.size()) read_upto(rest - bytes.size());
  while (read_upto(kProbe)) {  // the file grew since fstat: read to its end
  }
  return bytes;
}

std::atomic<int> g_writes{0};

[[noreturn]] void write_fail(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(fmt::format("{} '{}': {}", what, path, std::strerror(err)));
}

}  // namespace

// --- ByteReader ---------------------------------------------------------------------------

void ByteReader::fail(const std::string& what) const {
  throw CheckpointError(fmt::format("section '{}': {}", sec_, what));
}
const char* ByteReader::take(std::size_t n) {
  if (n > d_.size() - pos_) fail(fmt::format("ends early (needs {} more bytes, {} left)", n, d_.size() - pos_));
  const char* p = d_.data() + pos_;
  pos_ += n;
  return p;
}
const char* ByteReader::take_array(std::uint64_t n, std::size_t elem) {
  if (elem == 0 || n > (d_.size() - pos_) / elem) fail(fmt::format("ends early ({} items of {} bytes)", n, elem));
  return take(static_cast<std::size_t>(n) * elem);
}
std::uint64_t ByteReader::count(std::size_t elem_size) {
  const auto n = get<std::uint64_t>();
  if (elem_size > 0 && n > (d_.size() - pos_) / elem_size) fail(fmt::format("corrupt length {}", n));
  return n;
}

// --- encode / decode ----------------------------------------------------------------------

std::string encode_checkpoint(World& w, const RunState& st) {
  std::vector<std::pair<const char*, std::string>> payloads;
  for (const CheckpointSectionDef& d : checkpoint_sections()) {
    if (d.present && !d.present(w)) continue;
    ByteWriter sw;
    d.write(w, st, sw);
    payloads.emplace_back(d.tag, std::move(sw.buffer()));
  }
  ByteWriter out;
  out.bytes(kMagic, sizeof(kMagic));
  out.put(kCheckpointFormatVersion);
  out.put(kByteOrderMark);
  const std::uint8_t sizes[4] = {sizeof(Real), sizeof(Index), sizeof(std::size_t), 0};
  out.bytes(sizes, 4);
  out.put<std::uint32_t>(static_cast<std::uint32_t>(payloads.size()));
  out.put<std::uint64_t>(w.step);
  out.put(crc(out.buffer().data(), out.buffer().size()));
  for (const auto& [tag, p] : payloads) {
    const std::size_t start = out.buffer().size();
    const auto tl = static_cast<std::uint32_t>(std::strlen(tag));
    out.put(tl);
    out.bytes(tag, tl);
    out.put<std::uint64_t>(p.size());
    out.put(crc(p.data(), p.size()));
    out.put(crc(out.buffer().data() + start, out.buffer().size() - start));
    out.bytes(p.data(), p.size());
  }
  return std::move(out.buffer());
}

void decode_checkpoint(std::string_view bytes, const std::string& name, World& w, RunState& st) {
  RawFile raw;
  walk(bytes, name, raw);
  World fw;  // fresh: the caller's World changes only after every check has passed
  RunState fs;
  const auto defs = checkpoint_sections();
  std::vector<bool> seen(defs.size(), false);
  std::size_t next = 0;  // sections appear in registry order
  try {
    for (const RawSection& s : raw.sections) {
      if (s.crc_stored != s.crc_actual)
        throw CheckpointError(fmt::format("section '{}': checksum mismatch (stored {:08x}, computed {:08x}): the file is corrupt",
                                          s.tag, s.crc_stored, s.crc_actual));
      std::size_t k = next;
      while (k < defs.size() && s.tag != defs[k].tag) ++k;
      if (k == defs.size()) {
        const bool known = std::any_of(defs.begin(), defs.end(), [&](const auto& d) { return s.tag == d.tag; });
        throw CheckpointError(known ? fmt::format("section '{}' is repeated or out of order", s.tag)
                                    : fmt::format("unknown section '{}' (written by another pm2d version?)", s.tag));
      }
      ByteReader in(std::span<const char>(bytes.data() + s.offset, s.size), s.tag);
      defs[k].read(fw, fs, in);
      if (!in.done()) in.fail("has unread bytes at its end");
      seen[k] = true;
      next = k + 1;
    }
    for (std::size_t k = 0; k < defs.size(); ++k)
      if (!seen[k] && !defs[k].optional && (!defs[k].present || defs[k].present(fw)))
        throw CheckpointError(fmt::format("section '{}' is missing{}", defs[k].tag,
                                          defs[k].needed_because ? fmt::format(" ({})", defs[k].needed_because) : ""));
    if (fw.step != raw.step)
      throw CheckpointError(fmt::format("header says step {}, run section says {}", raw.step, fw.step));
  } catch (const CheckpointError& e) {
    throw CheckpointError(fmt::format("checkpoint '{}': {}", name, e.what()));
  }
  w = std::move(fw);
  st = std::move(fs);
}

// --- files --------------------------------------------------------------------------------

void write_checkpoint(const std::string& path, World& w, const RunState& st) {
  const std::string data = encode_checkpoint(w, st);
  const int nth = ++g_writes;
  const char* fault = std::getenv("PM2D_TEST_CHECKPOINT_FAIL_FROM");
  const bool fail = fault && *fault && nth >= std::atoi(fault);

  // The temporary name does not match the checkpoint pattern: a crash mid-write leaves a
  // file that resume never considers.
  const fs::path p(path);
  const std::string tmp = (p.parent_path() / fmt::format(".{}.tmp.{}", p.filename().string(), ::getpid())).string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) write_fail("cannot create a temporary file for checkpoint", path, errno);
  auto abandon = [&](const char* what, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    write_fail(what, path, err);
  };
  const char* q = data.data();
  std::size_t left = fail ? data.size() / 2 : data.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, q, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      abandon("cannot write checkpoint", errno);
    }
    q += n;
    left -= static_cast<std::size_t>(n);
  }
  if (fail) abandon("cannot write checkpoint (test fault injection)", ENOSPC);
  if (::fsync(fd) != 0) abandon("cannot fsync checkpoint", errno);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    write_fail("cannot close checkpoint", path, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    write_fail("cannot rename the temporary file onto checkpoint", path, err);
  }
  const std::string dir = p.parent_path().empty() ? "." : p.parent_path().string();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {  // make the rename durable; a failure here does not make the file invalid
    ::fsync(dfd);
    ::close(dfd);
  }
}

void load_checkpoint(const std::string& path, World& w, RunState& st) {
  decode_checkpoint(read_bytes(path), path, w, st);
}

CheckpointInfo inspect_checkpoint(const std::string& path) {
  CheckpointInfo info;
  std::string& o = info.text;
  std::string bytes;
  std::int64_t size = -1;
  try {
    bytes = read_bytes(path, &size);
  } catch (const CheckpointError& e) {
    // Unreadable, or not a checkpoint by its header: refused before the rest was read.
    o = size < 0 ? fmt::format("error     {}\n", e.what())
                 : fmt::format("file      {} ({} bytes)\nresult    INVALID: {}\n", path, size, e.what());
    return info;
  }
  o += fmt::format("file      {} ({} bytes)\n", path, bytes.size());
  RawFile raw;
  std::string fault;
  try {
    walk(bytes, path, raw);
  } catch (const CheckpointError& e) {
    fault = e.what();
  }
  if (raw.version)
    o += fmt::format("format    PM2DCKPT version {}, {}-endian, Real {} B, Index {} B, size_t {} B\n", raw.version,
                     std::endian::native == std::endian::little ? "little" : "big", raw.real_size, raw.index_size,
                     raw.size_t_size);
  if (raw.count) {
    o += fmt::format("step      {}\n", raw.step);
    o += fmt::format("sections  {}\n", raw.count);
    o += fmt::format("  {:<16} {:>12} {:>10}  {}\n", "tag", "bytes", "crc32", "checksum");
    for (const RawSection& s : raw.sections)
      o += fmt::format("  {:<16} {:>12} {:>10}  {}\n", s.tag, s.size, fmt::format("{:08x}", s.crc_stored),
                       s.crc_stored == s.crc_actual ? "ok" : fmt::format("MISMATCH (computed {:08x})", s.crc_actual));
  }
  if (fault.empty()) {
    try {
      World w;
      RunState st;
      decode_checkpoint(bytes, path, w, st);
      o += fmt::format("content   {} particles, {} contacts, {} wall contacts, {} walls, {} curve points, "
                       "curve rows {}, VTK frames {}{}\n",
                       w.P.size(), w.C.size(), w.WC.size(), w.walls.size(), st.curve.size(), st.out.curve_rows,
                       st.out.vtk_frames, st.completed ? ", run completed" : "");
      w.modules.each([&](const Module& m) { o += fmt::format("module    {}: {}\n", m.name(), fmt::join(m.parts(), ", ")); });
      o += fmt::format("case      {} ({})\n", w.cs.run.name, w.cs.source_file);
      info.valid = true;
    } catch (const CheckpointError& e) {
      fault = e.what();
    }
  }
  o += info.valid ? "result    valid\n" : fmt::format("result    INVALID: {}\n", fault);
  return info;
}

// --- the checkpoints/ folder ----------------------------------------------------------------

std::string checkpoint_path(const std::string& run_dir, std::uint64_t step) {
  return (fs::path(run_dir) / "checkpoints" / fmt::format("ckpt-{:012d}.pm2d", step)).string();
}

std::vector<std::pair<std::uint64_t, std::string>> list_checkpoints(const std::string& run_dir) {
  std::vector<std::pair<std::uint64_t, std::string>> out;
  const fs::path dir = fs::path(run_dir) / "checkpoints";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  static const std::regex re(R"(ckpt-(\d{12})\.pm2d)");
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    std::smatch m;
    if (e.is_regular_file(ec) && std::regex_match(f, m, re)) out.emplace_back(std::stoull(m[1]), e.path().string());
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  return out;
}

void prune_checkpoints(const std::string& run_dir, int keep) {
  const auto all = list_checkpoints(run_dir);
  for (std::size_t i = static_cast<std::size_t>(std::max(keep, 1)); i < all.size(); ++i) {
    std::error_code ec;
    fs::remove(all[i].second, ec);
  }
}

}  // namespace pm2d
