// Issue 16 (include/cedar/io/layer_files.hpp): one PNG mask per layer in a directory. Every
// mask is encoded in memory before the first file is written; each file is written atomically.

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/io/files.hpp"
#include "cedar/io/layer_files.hpp"
#include "cedar/io/png.hpp"

namespace cedar {

void write_layer_masks(const std::string& directory, const std::vector<Layer>& layers,
                       const MaskOptions& options) {
  std::vector<std::vector<std::byte>> files;
  files.reserve(layers.size());
  char name[32];
  for (std::size_t i = 0; i < layers.size(); ++i) {
    std::snprintf(name, sizeof name, "layer_%04zu", i);
    files.push_back(encode_png(layer_mask(layers[i], options), name));
  }
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec || !std::filesystem::is_directory(directory)) {
    throw Error(directory + ": cannot create the directory for the layer masks" +
                (ec ? ": " + ec.message() : std::string()));
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::snprintf(name, sizeof name, "layer_%04zu.png", i);
    write_file((std::filesystem::path(directory) / name).string(), files[i]);
  }
}

}  // namespace cedar
