#pragma once
// Command-line parsing for the endocast tools, on CLI11: `--name value` and `--name=value`
// options, `--flag` switches and positional arguments, scoped per command, with usage errors
// (exit status 2) that say what to do.

#include <cstdint>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/ext/vector_uint3_sized.hpp>
#include <glm/vec3.hpp>

#include <endocast/detail/printable.hpp>
#include <endocast/error.hpp>

namespace endocast::cli {

/// A mistake in how the tool was called (exit status 2). The message is made safe for the
/// terminal and cut to a readable length (`detail::printable`): it often quotes the user's text.
struct UsageError : std::runtime_error {
  explicit UsageError(const std::string& message) : std::runtime_error(detail::printable(message, 4000)) {}
};

/// `values.validate()` for values that came from the command line: its `Error` becomes a usage
/// error (exit status 2), since the user's options were wrong, not a file.
template <class T>
void validate_options(const T& values) {
  try {
    values.validate();
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

/// True when any argument after the command is --help.
inline bool wants_help(int argc, char** argv) {
  for (int i = 2; i < argc; ++i)
    if (std::string(argv[i]) == "--help") return true;
  return false;
}

class Arguments {
public:
  /// Parses argv[first..]; `options` take a value, `flags` do not. Unknown names are usage errors.
  Arguments(int argc, char** argv, int first, const std::set<std::string>& options,
            const std::set<std::string>& flags);

  [[nodiscard]] bool has(const std::string& name) const { return values_.count(name) || flags_.count(name); }
  [[nodiscard]] const std::vector<std::string>& positional() const { return positional_; }
  /// The same options with other positional arguments.
  [[nodiscard]] Arguments with_positional(std::vector<std::string> positional) const {
    Arguments copy = *this;
    copy.positional_ = std::move(positional);
    return copy;
  }
  /// The last positional argument (an output `what`, a usage error when there is none) and the
  /// same arguments without it.
  [[nodiscard]] std::pair<std::string, Arguments> split_last(const std::string& what) const {
    if (positional_.empty()) throw UsageError("give the " + what);
    std::vector<std::string> rest = positional_;
    std::string last = std::move(rest.back());
    rest.pop_back();
    return {std::move(last), with_positional(std::move(rest))};
  }
  [[nodiscard]] std::string text(const std::string& name, const std::string& fallback = "") const;
  [[nodiscard]] std::string required(const std::string& name) const;
  [[nodiscard]] double number(const std::string& name, double fallback) const;
  [[nodiscard]] std::int64_t integer(const std::string& name, std::int64_t fallback, std::int64_t lo,
                                     std::int64_t hi) const;
  /// "256" (cube) or "512x512x400".
  [[nodiscard]] glm::u64vec3 size(const std::string& name, glm::u64vec3 fallback) const;
  /// "0.7" (isotropic) or "0.7,0.7,1.0".
  [[nodiscard]] glm::dvec3 vec3(const std::string& name, glm::dvec3 fallback) const;

private:
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
  std::vector<std::string> positional_;
};

}  // namespace endocast::cli
