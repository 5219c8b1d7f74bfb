// What the fuzz targets share: an oracle failure that aborts (libFuzzer and the replay main
// both report an abort with the input that caused it), a reader of the fuzzer's bytes, and a
// per-process scratch directory for targets whose entry point takes a file path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <system_error>
#include <unistd.h>

namespace softwalk::fuzz {

[[noreturn]] inline void oracleFailed(const char* target, const char* what, const char* detail = "") {
  std::fprintf(stderr, "%s: oracle failed: %s%s%s\n", target, what, detail[0] ? ": " : "", detail);
  std::abort();
}

/// SOFTWALK_FUZZ_VERBOSE=1: targets say why an input was refused (for writing seeds).
inline void note(const char* target, const char* what) {
  static const bool on = std::getenv("SOFTWALK_FUZZ_VERBOSE") != nullptr;
  if (on) std::fprintf(stderr, "%s: %s\n", target, what);
}

/// Takes bytes from the front of the input; past the end every read gives zeros, so any
/// input is a complete program for the target.
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : p_(data), n_(size) {}
  bool empty() const { return n_ == 0; }
  size_t left() const { return n_; }
  uint8_t u8() {
    if (n_ == 0) return 0;
    --n_;
    return *p_++;
  }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  uint32_t u32() { return static_cast<uint32_t>(u16()) | (static_cast<uint32_t>(u16()) << 16); }
  /// Copies up to `count` bytes (zeros past the end).
  void copy(void* out, size_t count) {
    auto* o = static_cast<uint8_t*>(out);
    for (size_t i = 0; i < count; ++i) o[i] = u8();
  }
  /// The next `count` bytes, fewer at the end.
  const uint8_t* take(size_t& count) {
    if (count > n_) count = n_;
    const uint8_t* at = p_;
    p_ += count;
    n_ -= count;
    return at;
  }

 private:
  const uint8_t* p_;
  size_t n_;
};

/// A command or sensor value: NaN, +-inf, far out of range, or ordinary (raw * 1e-4).
inline double fuzzValue(Bytes& in) {
  const uint8_t kind = in.u8();
  const auto raw = static_cast<int16_t>(in.u16());
  switch (kind % 8) {
    case 0: return std::numeric_limits<double>::quiet_NaN();
    case 1: return (kind & 8) ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
    case 2: return raw * 1.0;
    default: return raw * 1e-4;
  }
}

/// A joint command from the input: any servo mode, positions (and, as the mode byte's bits
/// 2 and 3 say, velocity and torque feed-forward) from fuzzValue(). Command is the HAL's
/// JointCommand, sized.
template <class Command>
void fuzzCommand(Bytes& in, Command& command) {
  const uint8_t mode = in.u8();
  command.mode = static_cast<decltype(command.mode)>(mode % 4);
  for (int j = 0; j < static_cast<int>(command.position.size()); ++j) {
    command.position[j] = fuzzValue(in);
    command.velocity_ff[j] = (mode & 4) ? fuzzValue(in) : 0.0;
    command.torque_ff[j] = (mode & 8) ? fuzzValue(in) : 0.0;
  }
}

/// /tmp/softwalk_fuzz_<tag>_<pid>, created on first use, removed at exit.
inline const std::filesystem::path& scratchDir(const char* tag) {
  static const std::filesystem::path dir = [tag] {
    std::filesystem::path d = std::filesystem::temp_directory_path() /
                              ("softwalk_fuzz_" + std::string(tag) + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  static const bool registered = [] {
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    });
    return true;
  }();
  (void)registered;
  return dir;
}

inline void writeFile(const std::filesystem::path& path, const void* data, size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) oracleFailed("fuzz", "cannot write the scratch file", path.c_str());
  if (size > 0 && std::fwrite(data, 1, size, f) != size) oracleFailed("fuzz", "short write", path.c_str());
  std::fclose(f);
}

/// The repository's config/ directory (robots, scenarios) the targets take their fixed
/// files from.
inline std::filesystem::path configDir() { return SOFTWALK_FUZZ_CONFIG_DIR; }

}  // namespace softwalk::fuzz
