// Fuzz targets of pm2d (tests/fuzz/, after SQLite's testing: the same targets run briefly in
// every test suite and for hours on demand).
//
// Each target (fuzz_case_file.cpp, fuzz_checkpoint.cpp) defines the libFuzzer entry points
// LLVMFuzzerTestOneInput (and LLVMFuzzerInitialize) plus its seeds and dictionary below. It is
// built two ways (tests/CMakeLists.txt):
//  - with clang and -DPM2D_FUZZ=ON: linked with -fsanitize=fuzzer,address, a libFuzzer binary
//    for long coverage-guided runs (bench/fuzz);
//  - otherwise (GCC, the normal build): linked with fuzz_driver.cpp, a standalone driver that
//    runs the seeds and a fixed number of deterministic pseudo-random mutations of them
//    (bit flips, bytes, dictionary tokens, boundary values, splices, truncation), registered
//    in ctest: seconds, the same inputs every run, so that a failure reproduces.
// A target returns normally for every input: refusing it with pm2d's own error (InputError,
// CheckpointError, InstabilityError) is fine, anything else — a signal, an ASan report, another
// exception, a broken round trip (abort()) — is a bug.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace pm2d::fuzz {

/// The seed inputs of the target (standalone driver; bench/fuzz writes the same into the
/// corpus folder through PM2D_FUZZ_WRITE_SEEDS).
std::vector<std::string> seeds();
/// Tokens the mutator inserts (keys, literals, boundary values).
std::vector<std::string> dictionary();
/// The target's name in messages and file names.
const char* name();
/// What the inputs run so far did (accepted / refused counts), for the driver's last line.
std::string summary();

/// The whole content of a file ("" when it cannot be read).
std::string slurp(const std::filesystem::path& p);

/// A temporary folder of this process, in /dev/shm when there is one (created on first use,
/// removed at exit).
const std::string& scratch_dir();

/// bench/fuzz support, called from LLVMFuzzerInitialize: PM2D_FUZZ_WRITE_SEEDS=DIR writes
/// seeds() into DIR and PM2D_FUZZ_WRITE_DICT=FILE writes dictionary() as a libFuzzer
/// dictionary; either exits the process afterwards.
void export_if_asked();

}  // namespace pm2d::fuzz
