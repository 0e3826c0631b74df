// endocast: the command-line tool (phantom, info, slice).

#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <new>
#include <string>

#include <endocast/detail/file_io.hpp>
#include <endocast/error.hpp>

#include "arguments.hpp"
#include "commands.hpp"
#include "report.hpp"

#ifndef ENDOCAST_VERSION
#define ENDOCAST_VERSION "unknown"
#endif

namespace {

const char* usage = R"(endocast: tagged-material cleansing for virtual colonoscopy

Usage: endocast COMMAND [options]

Commands:
  phantom   make the synthetic CT colonography phantom, write it and its ground truth
  info      describe a volume file (or the phantom): geometry, type, intensities
  slice     write an axis-aligned slice as a PNG, with a window/level in HU
  convert   rewrite a volume as NRRD or MetaImage, compressed or not
  render    render a frame with tagged-material cleansing (or --baseline) to PNG and buffers
  export-mesh  the cleansed colon wall as a mesh (PLY, OBJ, OFF, STL, VTK .vtp) through OpenMesh
  centreline   the colon lumen's centreline per segment, as JSON (and VTK PolyData)
  report    measure error against run time and write tables and plots into docs/

Run 'endocast COMMAND --help' for the options of a command.
Options: --help, --version
Exit status: 0 success, 1 the work failed, 2 the command line was wrong.
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace endocast::cli;
  endocast::remove_temporaries_on_signals();  // an interrupted write leaves no temporary behind
  std::setvbuf(stdout, nullptr, _IOLBF, 0);   // lines go out as they are printed, into a pipe or a log too
  if (argc < 2) {
    std::cerr << usage;
    return 2;
  }
  const std::string command = argv[1];
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      std::cout << usage;
      return 0;
    }
    if (command == "--version") {
      std::cout << "endocast " << ENDOCAST_VERSION << "\n";
      return 0;
    }
    if (command == "phantom") return phantom_command(argc, argv);
    if (command == "info") return info_command(argc, argv);
    if (command == "slice") return slice_command(argc, argv);
    if (command == "convert") return convert_command(argc, argv);
    if (command == "report") return report_command(argc, argv);
    if (command == "render") return render_command(argc, argv);
    if (command == "centreline") return centreline_command(argc, argv);
#if ENDOCAST_CLI_WITH_OPENMESH
    if (command == "export-mesh") return export_mesh_command(argc, argv);
#else
    if (command == "export-mesh") throw endocast::Error("export-mesh", "this endocast was built without OpenMesh (install libopenmesh-dev)");
#endif
    std::cerr << "endocast: unknown command '" << command << "'\n\n" << usage;
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "endocast " << command << ": " << e.what() << "\nRun 'endocast " << command
              << " --help' for the options.\n";
    return 2;
  } catch (const endocast::Error& e) {
    std::cerr << "endocast " << command << ": " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "endocast " << command << ": out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "endocast " << command << ": " << e.what() << "\n";
    return 1;
  }
}
