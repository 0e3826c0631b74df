#pragma once
// The volume a command works on: a file (NRRD, MetaImage, or raw with a stated layout) or the
// built-in phantom, from the same options in every command.

#include <memory>
#include <optional>
#include <set>
#include <string>

#include <endocast/phantom.hpp>
#include <endocast/volume.hpp>

#include "arguments.hpp"

namespace endocast::cli {

/// Options that select and shape the input, for a command's option set.
const std::set<std::string>& input_options();
const std::set<std::string>& input_flags();
/// Help text for those options.
const char* input_help();

/// Phantom parameters from --size, --spacing, --seed, --noise, --psf, --fluid-hu,
/// --fluid-depth, --polyps, --stool, --no-vertebra.
PhantomParams phantom_params(const Arguments& args);

struct Input {
  std::string name;                  // file path or "phantom"
  AnyVolume volume;
  std::unique_ptr<Phantom> phantom;  // set for --phantom
};

/// Loads the positional file or, with --phantom, generates the phantom.
Input load_input(const Arguments& args);

/// Threads from --threads (0: all cores).
unsigned thread_count(const Arguments& args);

}  // namespace endocast::cli
