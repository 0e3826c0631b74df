#pragma once
// The volume a command works on: a file (NRRD, MetaImage, or raw with a stated layout) or the
// built-in phantom, from the same options in every command.

#include <memory>
#include <optional>
#include <set>
#include <string>

#include <endocast/analysis/centreline.hpp>
#include <endocast/analysis/intensity_check.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/volume.hpp>

#include "arguments.hpp"

namespace endocast::cli {

/// Options that select and shape the input, for a command's option set: the phantom's (and
/// --threads), and those for files as well.
const std::set<std::string>& phantom_options();
const std::set<std::string>& input_options();
const std::set<std::string>& input_flags();
/// Help text for those options: the file's and the phantom's, or the phantom's alone.
std::string input_help();
const char* phantom_options_help();

/// Phantom parameters from --size, --spacing, --seed, --noise, --psf, --fluid-hu,
/// --fluid-depth, --polyps, --stool, --no-vertebra.
PhantomParams phantom_params(const Arguments& args);

struct Input {
  std::string name;                  // file path or "phantom"
  AnyVolume volume;
  std::unique_ptr<Phantom> phantom;  // set for --phantom
  std::optional<glm::dvec3> gravity; // set by a caller that resolved it (the viewer: input_gravity)
  IntensityCheck intensity;          // the HU check load_input ran (and warned about)
};

/// Loads the positional file or, with --phantom, generates the phantom.
Input load_input(const Arguments& args);

/// Gravity (world, LPS): --gravity X,Y,Z, else --patient-position P, else the phantom's, else the
/// position the file states, else supine with a warning on stderr that names the file. Warns
/// too when the file states no patient orientation (its coordinates are taken as LPS).
glm::dvec3 input_gravity(const Arguments& args, const Input& in);
/// The options `input_gravity` reads, and their help.
const std::set<std::string>& gravity_option_names();
const char* gravity_options_help();

/// The centreline of the input from --seed (a lumen point), --air, --fluid, --cell, --min-volume,
/// --point-spacing (centreline.hpp), and those option names.
CentrelineParams centreline_params(const Arguments& args);
const std::set<std::string>& centreline_option_names();
Centreline input_centreline(const Arguments& args, const Input& in);

/// Throws `Error` when writing `out` (and the data file a .nhdr or .mhd header brings, plain or
/// compressed) would overwrite a file the input was read from: the writer would replace it
/// before the reading is over.
void refuse_overwriting_input(const Arguments& args, const Input& in, const std::string& out, bool compress);

/// Threads from --threads (0: all cores).
unsigned thread_count(const Arguments& args);

}  // namespace endocast::cli
