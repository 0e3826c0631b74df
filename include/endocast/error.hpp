#pragma once
/// @file error.hpp
/// @brief The one error type of endocast.

#include <stdexcept>
#include <string>
#include <utility>

#include "detail/printable.hpp"

namespace endocast {

/// Every failure that endocast reports raises an `Error`.
///
/// `file()` names the file (or the command-line argument, or is empty when no file is
/// involved) and `reason()` says what was wrong. `what()` is "file: reason", ready to print.
/// Readers never return half-filled volumes and writers never leave half-written files when
/// they throw.
class Error : public std::runtime_error {
public:
  /// Control bytes (a NUL, a terminal escape, a C1 control, bytes that are not UTF-8) in either
  /// part are written as \\xNN (`detail::printable`), so that a message about a hostile file
  /// neither stops short nor reaches the terminal raw; newlines and tabs stay (compiler logs span
  /// lines).
  Error(std::string file, std::string reason)
      : std::runtime_error(file.empty() ? escaped(reason) : escaped(file) + ": " + escaped(reason)),
        file_(escaped(file)), reason_(escaped(reason)) {}

  /// The file (or argument) the error is about; empty when none.
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  /// What was wrong, without the file name.
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

private:
  static std::string escaped(const std::string& s) { return detail::printable(s); }

  std::string file_;
  std::string reason_;
};

}  // namespace endocast
