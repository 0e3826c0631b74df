#pragma once
// Overflow-checked size arithmetic shared by volumes and readers.

#include <cstdint>
#include <limits>
#include <string>

#include "../error.hpp"

namespace endocast::detail {

inline std::uint64_t checked_mul(std::uint64_t a, std::uint64_t b, const std::string& file,
                                 const char* what) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a)
    throw Error(file, std::string(what) + " overflows 64 bits");
  return a * b;
}

inline std::uint64_t checked_add(std::uint64_t a, std::uint64_t b, const std::string& file,
                                 const char* what) {
  if (b > std::numeric_limits<std::uint64_t>::max() - a)
    throw Error(file, std::string(what) + " overflows 64 bits");
  return a + b;
}

}  // namespace endocast::detail
