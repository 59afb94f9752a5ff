// Issue 16 (include/cedar/io/layer_files.hpp): one PNG mask per layer in a directory. Every
// mask is encoded in memory before the first file is written; each file is written atomically,
// and none is renamed into place before all are written (a full disk leaves no partial set).

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/io/files.hpp"
#include "cedar/io/layer_files.hpp"
#include "cedar/io/png.hpp"
#include "core/atomic_file.hpp"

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
  const bool existed = std::filesystem::exists(directory, ec);
  std::filesystem::create_directories(directory, ec);
  if (ec || !std::filesystem::is_directory(directory)) {
    throw Error(directory + ": cannot create the directory for the layer masks" +
                (ec ? ": " + ec.message() : std::string()));
  }
  // Every mask goes to its temporary file first and none is renamed until all are written: a
  // full disk at layer 7 left layers 0..6 (new, over whatever an earlier run had left) and no
  // more. On a failure the writers remove their temporaries, and a directory made here goes too.
  try {
    std::vector<std::unique_ptr<io_detail::AtomicFileWriter>> writers;
    writers.reserve(files.size());
    for (std::size_t i = 0; i < files.size(); ++i) {
      std::snprintf(name, sizeof name, "layer_%04zu.png", i);
      writers.push_back(std::make_unique<io_detail::AtomicFileWriter>(
          (std::filesystem::path(directory) / name).string()));
      writers.back()->append(files[i]);
      writers.back()->close_unpublished();  // no descriptor per layer (up to 10^6 layers)
    }
    for (const auto& w : writers) w->commit();
  } catch (...) {
    if (!existed) std::filesystem::remove(directory, ec);  // only when empty
    throw;
  }
}

}  // namespace cedar
