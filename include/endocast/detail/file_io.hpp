#pragma once
// File access shared by the readers and writers: size checks before any allocation, reads
// straight into the destination buffer, byte order, and atomic writes (temporary + rename).

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "../error.hpp"
#include "../io/encoding.hpp"
#include "../io/read_progress.hpp"
#include "../voxel_type.hpp"

namespace endocast {

namespace detail {

namespace fs = std::filesystem;

inline std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

/// Size of a regular file; throws for missing files, directories, devices and FIFOs (which
/// would block or never end).
inline std::uint64_t regular_file_size(const fs::path& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw Error(path.string(), "file does not exist");
  if (!fs::is_regular_file(status)) throw Error(path.string(), "not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw Error(path.string(), "cannot read file size: " + ec.message());
  return size;
}

/// RAII read handle.
class InputFile {
public:
  explicit InputFile(const fs::path& path) : path_(path.string()), size_(regular_file_size(path)) {
    file_ = std::fopen(path_.c_str(), "rb");
    if (!file_) throw Error(path_, "cannot open for reading: " + errno_text(errno));
  }
  ~InputFile() {
    if (file_) std::fclose(file_);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }
  [[nodiscard]] const std::string& name() const noexcept { return path_; }

  void seek(std::uint64_t offset) {
    if (offset > size_) throw Error(path_, "data offset " + std::to_string(offset) +
                                               " lies beyond the end of the file (" +
                                               std::to_string(size_) + " bytes)");
    if (std::fseek(file_, static_cast<long>(offset), SEEK_SET) != 0)
      throw Error(path_, "cannot seek: " + errno_text(errno));
  }
  /// Reads exactly `n` bytes into `dst`.
  void read(void* dst, std::uint64_t n) {
    auto* out = static_cast<unsigned char*>(dst);
    while (n > 0) {
      const std::size_t chunk = static_cast<std::size_t>(std::min<std::uint64_t>(n, 1u << 23));
      const std::size_t got = std::fread(out, 1, chunk, file_);
      if (got != chunk) throw Error(path_, "file is truncated: read ended early");
      out += got;
      n -= got;
      advance_read_progress(got);
    }
  }
  /// Reads up to `n` bytes; returns how many were read.
  std::size_t read_some(void* dst, std::size_t n) { return std::fread(dst, 1, n, file_); }
  [[nodiscard]] std::uint64_t tell() const { return static_cast<std::uint64_t>(std::ftell(file_)); }

private:
  std::string path_;
  std::uint64_t size_ = 0;
  std::FILE* file_ = nullptr;
};

/// Swaps the byte order of `count` elements of `width` bytes in place.
inline void swap_bytes(void* data, std::uint64_t count, std::size_t width) noexcept {
  auto* p = static_cast<unsigned char*>(data);
  if (width == 2) {
    for (std::uint64_t i = 0; i < count; ++i, p += 2) std::swap(p[0], p[1]);
  } else if (width == 4) {
    for (std::uint64_t i = 0; i < count; ++i, p += 4) {
      std::swap(p[0], p[3]);
      std::swap(p[1], p[2]);
    }
  }
}

/// A file written to a temporary name beside the target and renamed on `commit()`. Destroyed
/// without commit, it removes the temporary: a failed write leaves no half file.
class AtomicOutputFile {
public:
  explicit AtomicOutputFile(fs::path target) : target_(std::move(target)) {
    std::random_device rd;
    const auto tag = std::to_string(rd()) + std::to_string(rd());
    temp_ = target_;
    temp_ += ".endocast-tmp-" + tag;
    const auto parent = target_.parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
      throw Error(target_.string(), "cannot write: folder " + parent.string() + " does not exist");
    if (fs::is_directory(target_, ec)) throw Error(target_.string(), "cannot write: is a folder");
    file_ = std::fopen(temp_.string().c_str(), "wb");
    if (!file_) throw Error(target_.string(), "cannot open for writing: " + errno_text(errno));
  }
  ~AtomicOutputFile() { abandon(); }
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  void write(const void* data, std::uint64_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    while (n > 0) {
      const std::size_t chunk = static_cast<std::size_t>(std::min<std::uint64_t>(n, 1u << 26));
      if (std::fwrite(p, 1, chunk, file_) != chunk)
        throw Error(target_.string(), "write failed: " + errno_text(errno));
      p += chunk;
      n -= chunk;
    }
  }
  void write(const std::string& s) { write(s.data(), s.size()); }

  /// Flushes and closes the temporary (where a full disk shows), then leaves it ready to rename.
  void close() {
    if (!file_) return;
    const bool flushed = std::fflush(file_) == 0;
    const int e = errno;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (!flushed || !closed) {
      abandon();
      throw Error(target_.string(), "write failed: " + errno_text(flushed ? errno : e));
    }
  }
  /// Closes and renames the temporary onto the target.
  void commit() {
    close();
    std::error_code ec;
    fs::rename(temp_, target_, ec);
    if (ec) {
      abandon();
      throw Error(target_.string(), "cannot rename the finished file into place: " + ec.message());
    }
    committed_ = true;
  }
  [[nodiscard]] const fs::path& target() const noexcept { return target_; }

private:
  void abandon() noexcept {
    if (file_) {
      std::fclose(file_);
      file_ = nullptr;
    }
    if (!committed_) {
      std::error_code ec;
      fs::remove(temp_, ec);
    }
  }
  fs::path target_;
  fs::path temp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

}  // namespace detail
}  // namespace endocast
