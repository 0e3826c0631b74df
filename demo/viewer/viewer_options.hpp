#pragma once
// The viewer's command line.

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "arguments.hpp"
#include "scene.hpp"

namespace endocast::viewer {

struct Options {
  std::vector<std::string> input_args;  // for cli::load_input: the file or --phantom and its options
  StartPose start;
  std::uint32_t width = 1024, height = 768;
  std::filesystem::path settings_file;  // empty: the default place
  bool no_settings = false;
  std::vector<std::string> overrides;   // --set name=value
  std::filesystem::path screenshot;     // scripted: write this after `frames` frames, then exit
  int frames = 1;
  bool headless = false;
  bool fly = false;
  bool coverage = false;                // track what the frames show of the wall (and tint the rest)
  int visit_unseen = 0;                 // scripted: then visit the next unseen patch this often
  bool polyps = false;                  // find the polyp candidates, mark and list them
  int visit_polyp = 0;                  // scripted: then fly to candidate N (1-based; 0: none)
  std::vector<std::pair<int, bool>> verdicts;  // scripted: candidate N accepted (true) or rejected
  std::filesystem::path findings;       // where the verdicts go (empty: beside the scan)
  std::filesystem::path buffers_dir;    // scripted: also the G-buffer masks (tests)
  std::filesystem::path save_camera;    // scripted: also the last frame's camera (JSON, as `render --camera` reads it)
  bool with_gui = false;               // scripted: the screenshot shows the GUI too (window only)
  bool help = false;
};

/// Parses argv; throws cli::UsageError for bad use.
Options parse_options(int argc, char** argv);
const char* usage();

}  // namespace endocast::viewer
