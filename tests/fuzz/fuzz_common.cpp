// What both builds of a fuzz target share (fuzz.hpp): the scratch folder and the export of
// seeds and dictionary for bench/fuzz.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "fuzz.hpp"

namespace fs = std::filesystem;

namespace pm2d::fuzz {

namespace {

struct Scratch {
  std::string path;
  Scratch() {
    // In memory when the machine has /dev/shm: the targets write their input to a file
    // (load_case and read_stones_file read paths), and ext4 flushes a file truncated and
    // rewritten on close, which would make a run wait on the disk.
    std::error_code ec;
    const fs::path base = ::access("/dev/shm", W_OK) == 0 && fs::is_directory("/dev/shm", ec)
                              ? fs::path("/dev/shm")
                              : fs::temp_directory_path();
    std::string tmpl = (base / "pm2d-fuzz-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) {
      std::perror("pm2d fuzz: mkdtemp");
      std::abort();
    }
    path = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

/// dictionary() as a libFuzzer dictionary: one "token" a line, \" \\ and \xNN escaped.
void write_dictionary(const char* file) {
  std::ofstream out(file, std::ios::binary);  // closed on return: std::exit would not flush it
  for (const std::string& t : dictionary()) {
    out << '"';
    for (const char ch : t) {
      const auto c = static_cast<unsigned char>(ch);
      if (c == '"' || c == '\\') {
        out << '\\' << ch;
      } else if (c < 0x20 || c >= 0x7f) {
        char b[5];
        std::snprintf(b, sizeof b, "\\x%02X", c);
        out << b;
      } else {
        out << ch;
      }
    }
    out << "\"\n";
  }
}

}  // namespace

const std::string& scratch_dir() {
  static Scratch s;
  return s.path;
}

void export_if_asked() {
  if (const char* dir = std::getenv("PM2D_FUZZ_WRITE_SEEDS"); dir && *dir) {
    fs::create_directories(dir);
    int k = 0;
    for (const std::string& s : seeds())
      std::ofstream(fs::path(dir) / (std::string(name()) + "-seed-" + std::to_string(++k)), std::ios::binary) << s;
    std::printf("%s: %d seeds written to %s\n", name(), k, dir);
    std::exit(0);
  }
  if (const char* file = std::getenv("PM2D_FUZZ_WRITE_DICT"); file && *file) {
    write_dictionary(file);
    std::printf("%s: dictionary of %zu tokens written to %s\n", name(), dictionary().size(), file);
    std::exit(0);
  }
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace pm2d::fuzz
