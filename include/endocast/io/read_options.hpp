#pragma once
/// @file io/read_options.hpp
/// @brief What a reader may do beyond reading the file it is given.

namespace endocast {

/// Options of `read_volume`, `read_nrrd` and `read_metaimage`.
struct ReadOptions {
  /// A detached header may name data files outside its own folder (absolute paths, `..`, a
  /// symbolic link out of it). Off by default: an untrusted header must not make the reader copy
  /// a file the user did not name (such as /etc/passwd) into a volume. The command-line tools
  /// and the viewer turn it on with `--allow-external-data`.
  bool allow_external_data = false;
};

}  // namespace endocast
