// libFuzzer target: any bytes as the viewer's settings file. Parsing must never throw, crash or
// hang; whatever it keeps must write out and read back with no warning and the same values.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "viewer_settings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> warnings;
  const endocast::viewer::Settings s = endocast::viewer::parse_settings(text, warnings);
  const std::string written = endocast::viewer::format_settings(s);
  std::vector<std::string> again;
  const endocast::viewer::Settings back = endocast::viewer::parse_settings(written, again);
  if (!again.empty() || endocast::viewer::format_settings(back) != written) std::abort();
  return 0;
}
