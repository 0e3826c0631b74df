#pragma once
// Messages of the endocast tools on stderr: formatted as printf does, then made safe for the
// terminal (control bytes escaped, cut to a readable length), whatever file name or value a user
// or a hostile file put into them.

#include <cstdarg>
#include <cstdio>
#include <string>

#include <endocast/detail/printable.hpp>

namespace endocast::cli {

/// The longest message printed, in bytes; the rest is counted, not shown.
inline constexpr std::size_t max_message_bytes = 4000;

/// `text` escaped and cut for the terminal (see `detail::printable`).
inline std::string printable_message(const std::string& text) { return detail::printable(text, max_message_bytes); }

/// Prints a printf-formatted message to stderr through `printable_message`.
[[gnu::format(printf, 1, 2)]] inline void print_message(const char* format, ...) {
  std::va_list args, again;
  va_start(args, format);
  va_copy(again, args);
  const int length = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  std::string text(length > 0 ? std::size_t(length) : 0, '\0');
  if (length > 0) std::vsnprintf(text.data(), text.size() + 1, format, again);
  va_end(again);
  std::fputs(printable_message(text).c_str(), stderr);
}

}  // namespace endocast::cli
