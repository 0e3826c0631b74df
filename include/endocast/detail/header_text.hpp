#pragma once
// Reading the text header at the start of a NRRD or MetaImage file, with a hard size limit so
// that a binary or endless file cannot make the reader load or scan it all.

#include <cstdint>
#include <filesystem>
#include <string>

#include "file_io.hpp"
#include "text.hpp"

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

/// Resolves a data file name against the folder of the header that names it.
inline std::filesystem::path resolve_beside(const std::filesystem::path& header,
                                            const std::string& name) {
  std::filesystem::path p(name);
  return p.is_absolute() ? p : header.parent_path() / p;
}

inline bool has_extension(const std::filesystem::path& p, const char* ext) {
  return lower(p.extension().string()) == ext;
}

}  // namespace endocast::detail
