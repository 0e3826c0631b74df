#pragma once
// Helpers shared by the tests: a fresh temporary folder per test, and file listing.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <type_traits>
#include <vector>

namespace endocast::test {

/// Names typed tests by their voxel type ("uint8", "int16", "uint16", "float"); also keeps
/// TYPED_TEST_SUITE from the empty variadic argument clang warns about.
struct VoxelTypeNames {
  template <class T>
  static std::string GetName(int) {
    if (std::is_floating_point_v<T>) return sizeof(T) == 4 ? "float" : "double";
    return std::string(std::is_signed_v<T> ? "int" : "uint") + std::to_string(8 * sizeof(T));
  }
};

/// A folder of its own for the running test, emptied at the start.
inline std::filesystem::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = std::filesystem::path(ENDOCAST_TEST_TMP) /
                              (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Names of the files in a folder, sorted.
inline std::vector<std::string> files_in(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

inline void write_file(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

inline std::filesystem::path data_dir() { return ENDOCAST_TEST_DATA; }

}  // namespace endocast::test
