#pragma once
// Reading the text header at the start of a NRRD or MetaImage file, with a hard size limit so
// that a binary or endless file cannot make the reader load or scan it all.

#include <cstdint>
#include <filesystem>
#include <string>

#include "../../error.hpp"
#include "file_io.hpp"
#include "../../detail/text.hpp"

namespace endocast::detail {

inline constexpr std::uint64_t max_header_bytes = std::uint64_t{1} << 20;

/// The first min(file size, max_header_bytes) bytes of a file, as text.
inline std::string read_header_prefix(const std::filesystem::path& path) {
  InputFile in(path);
  const std::uint64_t n = std::min(in.size(), max_header_bytes);
  std::string text(static_cast<std::size_t>(n), '\0');
  in.read(text.data(), n);
  return text;
}

/// Splits off one line (without its "\n" or "\r\n") starting at `pos`; advances `pos` past it.
/// Returns false at the end of the text.
inline bool next_line(const std::string& text, std::size_t& pos, std::string& line) {
  if (pos >= text.size()) return false;
  const auto nl = text.find('\n', pos);
  const auto end = nl == std::string::npos ? text.size() : nl;
  line.assign(text, pos, end - pos);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  pos = nl == std::string::npos ? text.size() : nl + 1;
  return true;
}

/// Refuses a data file that leaves the header's folder: an `Error` naming the header (`file`)
/// and the data file, since an untrusted header must not make a reader copy /etc/passwd into a
/// volume.
[[noreturn]] inline void refuse_outside(const std::filesystem::path& header, const std::string& name, const std::string& file) {
  throw Error(file.empty() ? header.string() : file,
              "data file '" + name + "' lies outside the header's folder; pass --allow-external-data "
              "(ReadOptions::allow_external_data) if that is meant");
}

/// Resolves a data file name against the folder of the header that names it. Unless
/// `allow_external` is set, a name that leaves that folder by its spelling (absolute, or `..`
/// out of it) is refused (`refuse_outside`). What needs the file system (a symbolic link out of
/// the folder, the header itself as its data) is checked when the file is read
/// (`check_data_file`), so that a pattern of a million names costs nothing before its first file.
inline std::filesystem::path resolve_beside(const std::filesystem::path& header, const std::string& name,
                                            bool allow_external = true, const std::string& file = {}) {
  namespace fs = std::filesystem;
  const fs::path p(name);
  const fs::path resolved = p.is_absolute() ? p : header.parent_path() / p;
  if (allow_external) return resolved;
  if (p.is_absolute()) refuse_outside(header, name, file);
  if (name.find("..") == std::string::npos) return resolved;  // cannot leave the folder by its spelling
  const fs::path rel = p.lexically_normal();
  if (!rel.empty() && *rel.begin() == "..") refuse_outside(header, name, file);
  return resolved;
}

/// The checks of a detached data file that need the file system, made just before it is read:
/// it is not the header (`header_path`, which names it) itself, and (unless `allow_external`) no
/// symbolic link (the file or a folder on its way) takes it out of the header's folder. A
/// missing file passes: opening it then says so.
inline void check_data_file(const std::string& header_path, const std::filesystem::path& data, bool allow_external) {
  namespace fs = std::filesystem;
  const fs::path header(header_path), folder = header.parent_path();
  const std::string name = data.is_absolute() ? data.string() : data.lexically_relative(folder).string();
  std::error_code ec;
  if (fs::equivalent(data, header, ec) && !ec) {
    const std::string ext = lower(header.extension().string());
    throw Error(header_path, "the data file '" + name + "' is this header itself" +
                                 (ext == ".mhd" || ext == ".mha" ? " (write LOCAL for attached data)" : ""));
  }
  if (allow_external) return;
  const fs::path real = fs::weakly_canonical(data, ec), base = fs::weakly_canonical(folder.empty() ? fs::path(".") : folder, ec);
  if (!ec) {
    const fs::path inside = real.lexically_relative(base);
    if (inside.empty() || *inside.begin() == "..") refuse_outside(header, name, header_path);
  }
}

/// A detached write may replace an existing data file only when the header it replaces names
/// that file (`header_names_it`, called only when both exist): otherwise the file is another
/// volume's, and the write stops with an error naming it (the caller's `force` skips this).
template <class NamesIt>
void check_data_file_is_ours(const std::filesystem::path& header, const std::filesystem::path& data, NamesIt&& header_names_it) {
  std::error_code ec;
  if (!std::filesystem::exists(data, ec)) return;
  bool ours = false;
  if (std::filesystem::exists(header, ec)) {
    try {
      ours = header_names_it();
    } catch (const Error&) {
      ours = false;  // an unreadable old header names nothing we can trust
    }
  }
  if (!ours)
    throw Error(header.string(), "writing it would replace " + data.string() +
                                     ", which no header being replaced names (another volume's data?); remove it, or "
                                     "force the write (--force)");
}

inline bool has_extension(const std::filesystem::path& p, const char* ext) {
  return lower(p.extension().string()) == ext;
}
/// The file name ends with `suffix` (lower case, e.g. ".nii.gz"), ignoring case.
inline bool has_suffix(const std::filesystem::path& p, const std::string& suffix) {
  const std::string n = lower(p.filename().string());
  return n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace endocast::detail
