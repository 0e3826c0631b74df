#pragma once
// Strict, locale-independent parsing and printing for the text headers of NRRD and MetaImage.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "../error.hpp"

namespace endocast::detail {

inline std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

inline std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

inline std::vector<std::string_view> split_ws(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t start = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

/// Parses the whole token as a double; "nan", "inf" are accepted so callers can reject them
/// with a specific message.
inline double parse_double(std::string_view token, const std::string& file, const char* field) {
  token = trim(token);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double v = 0;
  const auto lt = lower(token);
  if (lt == "nan" || lt == "-nan") return std::nan("");
  if (lt == "inf" || lt == "+inf") return INFINITY;
  if (lt == "-inf") return -INFINITY;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec != std::errc() || end != token.data() + token.size() || token.empty())
    throw Error(file, std::string("field '") + field + "': '" + std::string(token) +
                          "' is not a number");
  return v;
}

inline std::int64_t parse_int(std::string_view token, const std::string& file, const char* field) {
  token = trim(token);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec == std::errc::result_out_of_range)
    throw Error(file, std::string("field '") + field + "': '" + std::string(token) +
                          "' is out of range");
  if (ec != std::errc() || end != token.data() + token.size() || token.empty())
    throw Error(file, std::string("field '") + field + "': '" + std::string(token) +
                          "' is not an integer");
  return v;
}

/// Parses exactly `n` whitespace-separated doubles.
inline std::vector<double> parse_doubles(std::string_view s, std::size_t n, const std::string& file,
                                         const char* field) {
  const auto tokens = split_ws(s);
  if (tokens.size() != n)
    throw Error(file, std::string("field '") + field + "' needs " + std::to_string(n) +
                          " numbers, has " + std::to_string(tokens.size()));
  std::vector<double> out;
  for (auto t : tokens) out.push_back(parse_double(t, file, field));
  return out;
}

/// Shortest text that reads back to the same double.
inline std::string format_double(double v) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;
  return std::string(buf, end);
}

/// "1 level", "2 levels": a count with its noun, plural by an "s" unless `many` is given.
inline std::string counted(std::uint64_t n, std::string_view one, std::string_view many = {}) {
  return std::to_string(n) + " " + std::string(n == 1 ? one : many.empty() ? std::string(one) + "s" : std::string(many));
}

/// A number as a message shows it: six significant digits, as printf's %g ("1e+300", "0.3").
inline std::string format_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// Expands a printf-style integer pattern such as "slice.%03d" with one value. Only "%d" with
/// an optional '0' flag and width is accepted (a file must not smuggle in other conversions).
inline std::string expand_index_pattern(std::string_view pattern, std::int64_t value,
                                        const std::string& file) {
  const auto pct = pattern.find('%');
  if (pct == std::string_view::npos || pattern.find('%', pct + 1) != std::string_view::npos)
    throw Error(file, "data file pattern '" + std::string(pattern) + "' needs exactly one %d");
  std::size_t i = pct + 1;
  bool zero = false;
  if (i < pattern.size() && pattern[i] == '0') zero = true, ++i;
  int width = 0;
  while (i < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[i])))
    width = std::min(width * 10 + (pattern[i++] - '0'), 64);
  if (i >= pattern.size() || pattern[i] != 'd')
    throw Error(file, "data file pattern '" + std::string(pattern) + "' supports only %d");
  // the magnitude in unsigned arithmetic: -INT64_MIN does not fit an int64
  std::string digits = std::to_string(value < 0 ? std::uint64_t(0) - std::uint64_t(value) : std::uint64_t(value));
  const std::size_t sign = value < 0 ? 1 : 0;
  std::string number;
  if (digits.size() + sign < static_cast<std::size_t>(width)) {
    const std::size_t pad = static_cast<std::size_t>(width) - digits.size() - sign;
    number = zero ? std::string(sign, '-') + std::string(pad, '0') + digits
                  : std::string(pad, ' ') + std::string(sign, '-') + digits;
  } else {
    number = std::string(sign, '-') + digits;
  }
  return std::string(pattern.substr(0, pct)) + number + std::string(pattern.substr(i + 1));
}

/// The most data files a pattern may name: a scan stored a slice per file has a few thousand; a
/// pattern of a million (one file per row, or a fuzzed header) would cost seconds before its
/// first file is even opened.
inline constexpr std::uint64_t max_pattern_files = 65536;

/// The file names of a data-file pattern `pattern lo hi step` (NRRD's `data file`, MetaImage's
/// `ElementDataFile`). The count is computed without overflow (any int64 range) and checked
/// against `max_files` before any name is built: a header may not name more files than its
/// voxels could fill (`max_files` is the volume's rows: no file holds less than a row), nor more
/// than `max_pattern_files`.
inline std::vector<std::string> pattern_file_names(std::string_view pattern, std::int64_t lo, std::int64_t hi,
                                                   std::int64_t step, std::uint64_t max_files, const std::string& file,
                                                   const std::string& field) {
  if (step == 0 || (step > 0 && hi < lo) || (step < 0 && hi > lo))
    throw Error(file, field + " pattern range " + std::to_string(lo) + " " + std::to_string(hi) + " " +
                          std::to_string(step) + " is empty or endless");
  // in unsigned arithmetic, where the span and the step's size always fit
  const std::uint64_t span = step > 0 ? std::uint64_t(hi) - std::uint64_t(lo) : std::uint64_t(lo) - std::uint64_t(hi);
  const std::uint64_t stride = step > 0 ? std::uint64_t(step) : std::uint64_t(-(step + 1)) + 1;
  const std::uint64_t steps = span / stride;  // count - 1, which cannot overflow
  if (steps >= max_files)
    throw Error(file, field + " pattern names " + (steps == UINT64_MAX ? std::string("2^64") : std::to_string(steps + 1)) +
                          " files, more than the " + std::to_string(max_files) + " rows of voxels could fill");
  if (steps >= max_pattern_files)
    throw Error(file, field + " pattern names " + std::to_string(steps + 1) + " files; endocast reads at most " +
                          std::to_string(max_pattern_files) + " data files (store the voxels in fewer, larger files)");
  std::vector<std::string> names;
  names.reserve(std::size_t(steps + 1));
  for (std::uint64_t i = 0; i <= steps; ++i) {
    // lo + i * step stays within [lo, hi]; formed modulo 2^64 so that no intermediate overflows
    const std::uint64_t offset = step > 0 ? i * stride : std::uint64_t(0) - i * stride;
    names.push_back(expand_index_pattern(pattern, std::int64_t(std::uint64_t(lo) + offset), file));
  }
  return names;
}

}  // namespace endocast::detail
