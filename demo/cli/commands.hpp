#pragma once
// The subcommands of the endocast tool, as one table (commands.cpp): main.cpp dispatches by
// name and runs the prologue they share (--help, then the command line parsed with the input's
// options added for a command that reads a volume), then the command itself. A command returns
// the exit status: 0 success, 1 the work failed; usage mistakes throw UsageError (status 2).

#include <set>
#include <string>
#include <vector>

#include <cstdint>

#include <endocast/volume.hpp>

#include "arguments.hpp"
#include "input.hpp"

namespace endocast::cli {

struct Command {
  std::string name;
  std::string summary;            ///< one line of the tool's usage
  std::string help;               ///< `--help`, before the input's part (input_help()) when it reads one
  bool reads_input = false;       ///< takes FILE|DICOM folder|--phantom: input_options() and input_flags() too
  std::set<std::string> options;  ///< its own options that take a value
  std::set<std::string> flags;    ///< its own switches
  int (*run)(const Arguments& args) = nullptr;
};

/// The commands in the order the usage lists them.
const std::vector<Command>& command_table();

/// `a` with the names of `b` added.
inline std::set<std::string> names(std::set<std::string> a, const std::set<std::string>& b) {
  a.insert(b.begin(), b.end());
  return a;
}

Command phantom_command();
Command info_command();
Command slice_command();
Command convert_command();
Command render_command();
Command export_mesh_command();
Command centreline_command();
Command flythrough_command();
Command coverage_command();
Command cleanse_command();
Command polyps_command();

/// The input cleansed (cleanse_command.cpp), for `cleanse` and `slice --cleansed`: the lumen
/// from the centreline (or --seed), the classifier's options and --band; the summary line.
struct CleansedInput {
  AnyVolume volume;
  Volume<std::uint8_t> changes;
  std::string summary;
};
CleansedInput cleanse_input(const Arguments& args, const Input& in);
/// The options `cleanse_input` reads.
const std::set<std::string>& cleanse_option_names();
Command report_command();

}  // namespace endocast::cli
