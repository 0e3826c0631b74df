#pragma once
// Text from files and command lines made safe to print on a terminal (see `printable`).

#include <cstddef>
#include <string>
#include <string_view>

namespace endocast::detail {

/// `text` as a terminal may show it: valid UTF-8 passes, while C0 control bytes (but a tab, and a
/// newline when `keep_newlines`), DEL, the C1 controls (U+0080..U+009F, which some terminals take
/// as escapes) and bytes that are not UTF-8 (a raw 0x9b is CSI to an 8-bit terminal) are written
/// as \xNN, byte by byte. Text longer than `max_bytes` is cut at a character boundary and ends in
/// "... (N more bytes)", so that a 100,000-character value does not flood the terminal.
inline std::string printable(std::string_view text, std::size_t max_bytes = std::string_view::npos,
                             bool keep_newlines = true) {
  std::string out;
  out.reserve(text.size() < max_bytes ? text.size() : max_bytes + 32);
  auto escape = [&out](unsigned char u) {
    static constexpr char hex[] = "0123456789abcdef";
    out += "\\x";
    out += hex[u >> 4];
    out += hex[u & 15];
  };
  std::size_t i = 0;
  while (i < text.size() && i < max_bytes) {
    const auto u = static_cast<unsigned char>(text[i]);
    if (u < 0x80) {
      if ((u < 0x20 && u != '\t' && (u != '\n' || !keep_newlines)) || u == 0x7f) escape(u);
      else out += char(u);
      ++i;
      continue;
    }
    // the length of a UTF-8 sequence, and the smallest code point it may encode (no overlongs)
    const std::size_t length = u >= 0xc2 && u <= 0xdf ? 2 : u >= 0xe0 && u <= 0xef ? 3 : u >= 0xf0 && u <= 0xf4 ? 4 : 0;
    char32_t code = length == 2 ? u & 0x1f : length == 3 ? u & 0x0f : u & 0x07;
    bool valid = length != 0 && i + length <= text.size();
    for (std::size_t k = 1; valid && k < length; ++k) {
      const auto c = static_cast<unsigned char>(text[i + k]);
      valid = (c & 0xc0) == 0x80;
      code = (code << 6) | (c & 0x3f);
    }
    constexpr char32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
    valid = valid && code >= smallest[length] && code <= 0x10ffff && !(code >= 0xd800 && code <= 0xdfff);
    if (!valid) {
      escape(u);
      ++i;
    } else if (code <= 0x9f) {  // a C1 control
      for (std::size_t k = 0; k < length; ++k) escape(static_cast<unsigned char>(text[i + k]));
      i += length;
    } else {
      out.append(text.substr(i, length));
      i += length;
    }
  }
  if (i < text.size()) out += "... (" + std::to_string(text.size() - i) + " more bytes)";
  return out;
}

}  // namespace endocast::detail
