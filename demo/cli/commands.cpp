#include "commands.hpp"

#include <endocast/error.hpp>

#include <iostream>

#include "input.hpp"

namespace endocast::cli {

namespace {

#if !ENDOCAST_CLI_WITH_OPENMESH
int export_mesh_without_openmesh(const Arguments&) {
  throw Error("export-mesh", "this endocast was built without OpenMesh (install libopenmesh-dev)");
}
#endif

}  // namespace

const std::vector<Command>& command_table() {
  static const std::vector<Command> table = [] {
    std::vector<Command> t{phantom_command(), info_command(), slice_command(), convert_command(), render_command()};
#if ENDOCAST_CLI_WITH_OPENMESH
    t.push_back(export_mesh_command());
#else
    t.push_back({"export-mesh", "the cleansed colon wall as a mesh (needs OpenMesh; this build has none)",
                 "Usage: endocast export-mesh: this endocast was built without OpenMesh (install libopenmesh-dev).\n",
                 true, {}, {}, export_mesh_without_openmesh});
#endif
    t.push_back(centreline_command());
    t.push_back(flythrough_command());
    t.push_back(coverage_command());
    t.push_back(cleanse_command());
    t.push_back(polyps_command());
    t.push_back(report_command());
    return t;
  }();
  return table;
}

}  // namespace endocast::cli
