#include "arguments.hpp"

#include <charconv>
#include <cmath>

namespace endocast::cli {

Arguments::Arguments(int argc, char** argv, int first, const std::set<std::string>& options,
                     const std::set<std::string>& flags) {
  for (int i = first; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.size() > 2 && arg.compare(0, 2, "--") == 0) {
      const auto eq = arg.find('=');
      const std::string name = arg.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
      if (flags.count(name)) {
        if (eq != std::string::npos) throw UsageError("option --" + name + " takes no value");
        flags_.insert(name);
      } else if (options.count(name)) {
        if (values_.count(name)) throw UsageError("option --" + name + " is given twice");
        if (eq != std::string::npos) {
          values_[name] = arg.substr(eq + 1);
        } else {
          if (i + 1 >= argc) throw UsageError("option --" + name + " needs a value");
          values_[name] = argv[++i];
        }
      } else if (name == "size" && options.count("phantom-size")) {
        throw UsageError("unknown option --size: the phantom's voxels are --phantom-size (see --help)");
      } else if (name == "seed" && options.count("phantom-seed")) {
        throw UsageError("unknown option --seed: the phantom's random seed is --phantom-seed; a lumen point is "
                         "--seed X,Y,Z where a command takes one (see --help)");
      } else {
        throw UsageError("unknown option " + arg + " (see --help)");
      }
    } else {
      positional_.push_back(arg);
    }
  }
}

std::string Arguments::text(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string Arguments::required(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw UsageError("option --" + name + " is required");
  return it->second;
}

static double to_double(const std::string& s, const std::string& name) {
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
    throw UsageError("--" + name + " expects a number, got '" + s + "'");
  return v;
}

double Arguments::number(const std::string& name, double fallback) const {
  return has(name) ? to_double(text(name), name) : fallback;
}

std::int64_t Arguments::integer(const std::string& name, std::int64_t fallback, std::int64_t lo,
                                std::int64_t hi) const {
  if (!has(name)) return fallback;
  const std::string s = text(name);
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size())
    throw UsageError("--" + name + " expects an integer, got '" + s + "'");
  if (v < lo || v > hi)
    throw UsageError("--" + name + " must be in " + std::to_string(lo) + ".." + std::to_string(hi));
  return v;
}

static std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto p = s.find(sep, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) return out;
    start = p + 1;
  }
}

glm::u64vec3 Arguments::size(const std::string& name, glm::u64vec3 fallback) const {
  if (!has(name)) return fallback;
  const auto parts = split(text(name), 'x');
  if (parts.size() != 1 && parts.size() != 3)
    throw UsageError("--" + name + " expects N or XxYxZ, got '" + text(name) + "'");
  glm::u64vec3 out;
  for (int a = 0; a < 3; ++a) {
    const std::string& p = parts[parts.size() == 1 ? 0 : static_cast<std::size_t>(a)];
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), v);
    if (ec != std::errc() || end != p.data() + p.size() || v == 0)
      throw UsageError("--" + name + " expects positive integers, got '" + text(name) + "'");
    out[a] = v;
  }
  return out;
}

glm::dvec3 Arguments::vec3(const std::string& name, glm::dvec3 fallback) const {
  if (!has(name)) return fallback;
  const auto parts = split(text(name), ',');
  if (parts.size() != 1 && parts.size() != 3)
    throw UsageError("--" + name + " expects a or a,b,c, got '" + text(name) + "'");
  glm::dvec3 out;
  for (int a = 0; a < 3; ++a) out[a] = to_double(parts[parts.size() == 1 ? 0 : static_cast<std::size_t>(a)], name);
  return out;
}

}  // namespace endocast::cli
