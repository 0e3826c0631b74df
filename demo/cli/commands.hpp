#pragma once
// The subcommands of the endocast tool. Each returns the exit status: 0 success, 1 the work
// failed; usage mistakes throw UsageError (status 2).

namespace endocast::cli {

int phantom_command(int argc, char** argv);
int info_command(int argc, char** argv);
int slice_command(int argc, char** argv);
int convert_command(int argc, char** argv);
int render_command(int argc, char** argv);
int export_mesh_command(int argc, char** argv);
int centreline_command(int argc, char** argv);

}  // namespace endocast::cli
