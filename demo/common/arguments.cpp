#include "arguments.hpp"

#include <array>
#include <charconv>
#include <cmath>

#include <CLI/CLI.hpp>

namespace endocast::cli {

namespace {

// Our names for the old phantom options, which other commands also spelled differently.
std::string unknown_option_message(const std::string& arg, const std::set<std::string>& options) {
  const std::string name = arg.substr(0, arg.find('='));
  if (name == "--size" && options.count("phantom-size"))
    return "unknown option --size: the phantom's voxels are --phantom-size (see --help)";
  if (name == "--seed" && options.count("phantom-seed"))
    return "unknown option --seed: the phantom's random seed is --phantom-seed; a lumen point is "
           "--seed X,Y,Z where a command takes one (see --help)";
  return "unknown option " + arg + " (see --help)";
}

// CLI11 words its mismatches per option ("--out: 1 required TEXT missing"); ours name the fix.
std::string mismatch_message(const CLI::ParseError& e, const std::vector<std::pair<std::string, CLI::Option*>>& registered) {
  const std::string what = e.what();
  for (const auto& [name, option] : registered) {
    if (option->count() > 1 && option->get_expected_min() > 0) return "option --" + name + " is given twice";
    if (what.rfind(name + " was given a disallowed flag override", 0) == 0) return "option --" + name + " takes no value";
    if (what.rfind("--" + name + ":", 0) == 0 && option->count() == 0) return "option --" + name + " needs a value";
  }
  return what;
}

}  // namespace

Arguments::Arguments(int argc, char** argv, int first, const std::set<std::string>& options,
                     const std::set<std::string>& flags) {
  CLI::App app;
  app.set_help_flag();  // each command prints its own help before parsing
  app.allow_extras(false);
  app.positionals_at_end(false);
  std::map<std::string, std::string> values;
  std::vector<std::pair<std::string, CLI::Option*>> registered;
  for (const auto& name : options)
    registered.emplace_back(name, app.add_option("--" + name, values[name])->multi_option_policy(CLI::MultiOptionPolicy::Throw));
  for (const auto& name : flags) registered.emplace_back(name, app.add_flag("--" + name)->disable_flag_override());
  app.add_option("positional", positional_);

  std::vector<std::string> args;
  for (int i = argc - 1; i >= first; --i) args.emplace_back(argv[i]);  // CLI11 takes them last first
  try {
    app.parse(args);
  } catch (const CLI::ExtrasError&) {
    const auto rest = app.remaining();
    throw UsageError(rest.empty() ? "unexpected arguments (see --help)" : unknown_option_message(rest.front(), options));
  } catch (const CLI::ParseError& e) {
    throw UsageError(mismatch_message(e, registered));
  }
  for (const auto& [name, option] : registered) {
    if (!option->count()) continue;
    if (options.count(name))
      values_[name] = values[name];
    else
      flags_.insert(name);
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

// The three parts of --NAME's value `value` split at `separator`; one part stands for all three.
// Any other count is a usage error that shows the expected `form`.
static std::array<std::string, 3> three_parts(const std::string& name, const std::string& value, char separator, const char* form) {
  const auto parts = split(value, separator);
  if (parts.size() == 1) return {parts[0], parts[0], parts[0]};
  if (parts.size() != 3) throw UsageError("--" + name + " expects " + form + ", got '" + value + "'");
  return {parts[0], parts[1], parts[2]};
}

glm::u64vec3 Arguments::size(const std::string& name, glm::u64vec3 fallback) const {
  if (!has(name)) return fallback;
  const auto parts = three_parts(name, text(name), 'x', "N or XxYxZ");
  glm::u64vec3 out;
  for (int a = 0; a < 3; ++a) {
    const std::string& p = parts[static_cast<std::size_t>(a)];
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
  const auto parts = three_parts(name, text(name), ',', "a or a,b,c");
  glm::dvec3 out;
  for (int a = 0; a < 3; ++a) out[a] = to_double(parts[static_cast<std::size_t>(a)], name);
  return out;
}

}  // namespace endocast::cli
