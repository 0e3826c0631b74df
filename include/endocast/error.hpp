#pragma once
/// @file error.hpp
/// @brief The one error type of endocast.

#include <stdexcept>
#include <string>
#include <utility>

namespace endocast {

/// Every failure that endocast reports raises an `Error`.
///
/// `file()` names the file (or the command-line argument, or is empty when no file is
/// involved) and `reason()` says what was wrong. `what()` is "file: reason", ready to print.
/// Readers never return half-filled volumes and writers never leave half-written files when
/// they throw.
class Error : public std::runtime_error {
public:
  /// Control bytes (a NUL, a terminal escape, ...) in either part are written as \\xNN, so
  /// that a message about a hostile file neither stops short nor reaches the terminal raw;
  /// newlines and tabs stay (compiler logs span lines).
  Error(std::string file, std::string reason)
      : std::runtime_error(file.empty() ? escaped(reason) : escaped(file) + ": " + escaped(reason)),
        file_(escaped(file)), reason_(escaped(reason)) {}

  /// The file (or argument) the error is about; empty when none.
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  /// What was wrong, without the file name.
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

private:
  static std::string escaped(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (const char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && c != '\n' && c != '\t') || u == 0x7f) {
        static const char hex[] = "0123456789abcdef";
        out += "\\x";
        out += hex[u >> 4];
        out += hex[u & 15];
      } else {
        out += c;
      }
    }
    return out;
  }

  std::string file_;
  std::string reason_;
};

}  // namespace endocast
