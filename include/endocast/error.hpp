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
  Error(std::string file, std::string reason)
      : std::runtime_error(file.empty() ? reason : file + ": " + reason),
        file_(std::move(file)), reason_(std::move(reason)) {}

  /// The file (or argument) the error is about; empty when none.
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  /// What was wrong, without the file name.
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

private:
  std::string file_;
  std::string reason_;
};

}  // namespace endocast
