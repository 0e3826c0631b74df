#pragma once
// File access shared by the readers and writers: size checks before any allocation, reads
// straight into the destination buffer, byte order, and atomic writes (temporary + rename).

#include <algorithm>
#include <atomic>
#include <csignal>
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

#include <unistd.h>

#include "../../error.hpp"
#include "../encoding.hpp"
#include "../read_progress.hpp"
#include "../../voxel_type.hpp"

// Declares a writer `fn(path, volume, options)` for an owning volume or a mutable view, which
// forwards to its overload for a read-only view (the one that does the work). `const_view` is
// volume.hpp's; a type it does not take (an AnyVolume) leaves this overload out.
#define ENDOCAST_DETAIL_WRITE_ANY_VIEW(fn, Options, default_options)                                     \
  template <class V>                                                                                     \
  auto fn(const std::filesystem::path& path, const V& volume, const Options& options = default_options) \
      -> decltype(void(::endocast::const_view(volume))) {                                                \
    fn(path, ::endocast::const_view(volume), options);                                                   \
  }

namespace endocast {

namespace detail {

namespace fs = std::filesystem;

inline std::string errno_text(int e) {
  std::string text = std::error_code(e, std::generic_category()).message();
  if (e == EFBIG) text += " (beyond the file-size limit of this process, ulimit -f, or of the file system)";
  return text;
}

/// Refuses to write a volume view with no voxels or an invalid geometry (Geometry::validate),
/// naming the file (`name`) it was to be written to.
template <class View>
void check_writable(const View& volume, const std::string& name) {
  if (!volume.data()) throw Error(name, "cannot write an empty volume");
  volume.geometry().validate(name, volume.type());
}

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
  } else if (width == 8) {
    for (std::uint64_t i = 0; i < count; ++i, p += 8)
      for (int k = 0; k < 4; ++k) std::swap(p[k], p[7 - k]);
  }
}

/// Unfinished temporary files, for removal when a signal ends the process: fixed slots of
/// plain characters, so that a signal handler may walk them (async-signal-safe).
struct TempRegistry {
  static constexpr int slots = 64;
  std::atomic<bool> used[slots] = {};
  char path[slots][4096] = {};
};
inline TempRegistry& temp_registry() noexcept {
  static TempRegistry registry;
  return registry;
}
inline int register_temp(const fs::path& p) noexcept {
  const std::string s = p.string();
  if (s.size() >= sizeof(TempRegistry::path[0])) return -1;
  TempRegistry& r = temp_registry();
  for (int i = 0; i < TempRegistry::slots; ++i) {
    bool expected = false;
    if (r.used[i].compare_exchange_strong(expected, true)) {
      std::memcpy(r.path[i], s.c_str(), s.size() + 1);
      return i;
    }
  }
  return -1;
}
inline void unregister_temp(int slot) noexcept {
  if (slot >= 0) temp_registry().used[slot].store(false);
}
inline void remove_registered_temps() noexcept {
  TempRegistry& r = temp_registry();
  for (int i = 0; i < TempRegistry::slots; ++i)
    if (r.used[i].load()) ::unlink(r.path[i]);
}

/// Throws unless `target` may be replaced by a write: absent, or a regular file in an existing
/// folder (a device, FIFO, socket or folder there is an error, never replaced).
inline void check_replaceable(const fs::path& target) {
  const auto parent = target.parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw Error(target.string(), "cannot write: folder " + parent.string() + " does not exist");
  const fs::file_status st = fs::status(target, ec);
  if (ec || st.type() == fs::file_type::not_found) return;
  if (st.type() == fs::file_type::directory) throw Error(target.string(), "cannot write: is a folder");
  if (st.type() != fs::file_type::regular)
    throw Error(target.string(), "cannot write: not a regular file (a device, FIFO or socket); endocast replaces only regular files");
}

/// A temporary name beside `target` whose length does not grow with the target's (a legal
/// 250-character name must not become an illegal temporary).
inline fs::path temp_beside(const fs::path& target) {
  std::random_device rd;
  char tag[32];
  std::snprintf(tag, sizeof tag, ".endocast-%08x%08x.tmp", unsigned(rd()), unsigned(rd()));
  return target.parent_path() / tag;
}

/// Gives the finished temporary the replaced file's permissions (a 0600 file stays 0600) and
/// renames it onto the target.
inline void commit_temp(const fs::path& temp, const fs::path& target) {
  std::error_code ec;
  const fs::file_status old = fs::status(target, ec);
  if (!ec && old.type() == fs::file_type::regular) fs::permissions(temp, old.permissions(), fs::perm_options::replace, ec);
  ec.clear();
  fs::rename(temp, target, ec);
  if (ec) throw Error(target.string(), "cannot rename the finished file into place: " + ec.message());
}

/// A file written to a temporary name beside the target and renamed on `commit()`. Destroyed
/// without commit, it removes the temporary: a failed write leaves no half file.
class AtomicOutputFile {
public:
  explicit AtomicOutputFile(fs::path target) : target_(std::move(target)) {
    check_replaceable(target_);
    temp_ = temp_beside(target_);
    slot_ = register_temp(temp_);
    file_ = std::fopen(temp_.string().c_str(), "wb");
    if (!file_) {
      unregister_temp(slot_);
      throw Error(target_.string(), "cannot open for writing: " + errno_text(errno));
    }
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
    try {
      commit_temp(temp_, target_);
    } catch (...) {
      abandon();
      throw;
    }
    committed_ = true;
    unregister_temp(slot_);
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
      unregister_temp(slot_);
      slot_ = -1;
    }
  }
  fs::path target_;
  fs::path temp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
  int slot_ = -1;
};

/// Writes `text` to `path` atomically (`AtomicOutputFile`): the whole text or, on a failure, no
/// change.
inline void write_text_file(const fs::path& path, const std::string& text) {
  AtomicOutputFile out(path);
  out.write(text);
  out.commit();
}

}  // namespace detail

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove endocast's unfinished temporary
/// files and then end the process as the signal would have, and ignores SIGXFSZ, so that a write
/// beyond the file-size limit (ulimit -f) fails with EFBIG and is reported like any failed write
/// (its temporary removed, the old file intact) instead of killing the process without a word.
/// For programs: the command-line tool and the viewer call it; the library never installs
/// handlers by itself.
inline void remove_temporaries_on_signals() {
  static const auto handler = +[](int sig) {
    detail::remove_registered_temps();
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  };
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, handler);
  std::signal(SIGXFSZ, SIG_IGN);
}
}  // namespace endocast
