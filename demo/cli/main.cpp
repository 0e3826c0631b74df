// endocast: the command-line tool. The commands are a table (commands.cpp); this file runs the
// prologue they share and turns errors into messages and exit statuses.

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <new>
#include <string>

#include <endocast/error.hpp>
#include <endocast/io/detail/file_io.hpp>

#include "arguments.hpp"
#include "commands.hpp"
#include "input.hpp"
#include "messages.hpp"

#ifndef ENDOCAST_VERSION
#define ENDOCAST_VERSION "unknown"
#endif

namespace {

std::string usage() {
  std::string s =
      "endocast: tagged-material cleansing for virtual colonoscopy\n\n"
      "Usage: endocast COMMAND [options]\n\n"
      "Commands:\n";
  for (const auto& c : endocast::cli::command_table()) {
    std::string name = "  " + c.name;
    name.resize(std::max<std::size_t>(name.size() + 2, 12), ' ');
    s += name + c.summary + "\n";
  }
  return s +
         "\nRun 'endocast COMMAND --help' for the options of a command.\n"
         "Options: --help, --version\n"
         "Exit status: 0 success, 1 the work failed, 2 the command line was wrong.\n";
}

// The prologue every command shares: its help, or its command line parsed (the input's options
// added for a command that reads a volume), then the command.
int run(const endocast::cli::Command& c, int argc, char** argv) {
  using namespace endocast::cli;
  if (wants_help(argc, argv)) {
    std::cout << c.help << (c.reads_input ? "\n" + std::string(input_help()) : std::string());
    return 0;
  }
  const auto options = c.reads_input ? names(input_options(), c.options) : c.options;
  const auto flags = c.reads_input ? names(input_flags(), c.flags) : c.flags;
  return c.run(Arguments(argc, argv, 2, options, flags));
}

}  // namespace

int main(int argc, char** argv) {
  using namespace endocast::cli;
  endocast::remove_temporaries_on_signals();  // an interrupted write leaves no temporary behind
  std::setvbuf(stdout, nullptr, _IOLBF, 0);   // lines go out as they are printed, into a pipe or a log too
  if (argc < 2) {
    std::cerr << usage();
    return 2;
  }
  const std::string command = printable_message(std::string(argv[1]).substr(0, 64));
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      std::cout << usage();
      return 0;
    }
    if (command == "--version") {
      std::cout << "endocast " << ENDOCAST_VERSION << "\n";
      return 0;
    }
    for (const Command& c : command_table())
      if (c.name == command) return run(c, argc, argv);
    std::cerr << "endocast: unknown command '" << command << "'\n\n" << usage();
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
    std::cerr << "endocast " << command << ": " << printable_message(e.what()) << "\n";
    return 1;
  }
}
