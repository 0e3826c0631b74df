#pragma once
// The interactive viewer: a GLFW window with the frame, the GUI and the timing overlay.

#include <functional>
#include <string>
#include <vector>

#include "viewer_options.hpp"

namespace endocast::viewer {

/// Opens the window, loads the volume with `load` on a background thread (a progress bar shows
/// meanwhile), and runs until the window closes (or, with --screenshot, after the frames).
/// Without a display it says so and returns 1.
int run_window(const Options& o, const Settings& settings, const std::vector<std::string>& warnings,
               const std::function<cli::Input()>& load);

Settings startup_settings(const Options& o, std::vector<std::string>& warnings);
/// The screenshot of the last frame (and, with --buffers, the masks).
void write_outputs(Scene& scene, const Options& o);

}  // namespace endocast::viewer
