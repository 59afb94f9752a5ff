// Finds and loads libcedar's plugins (src/io/plugin_loader.hpp).

#include "io/plugin_loader.hpp"

#include <dlfcn.h>
#include <limits.h>
#include <link.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>

#include "cedar/error.hpp"

#ifndef CEDAR_PLUGIN_RELATIVE_DIR
#error \
    "CEDAR_PLUGIN_RELATIVE_DIR (bin → lib/cedar), CEDAR_PLUGIN_BUILD_DIR and CEDAR_PLUGIN_INSTALL_DIR come from src/CMakeLists.txt"
#endif

namespace cedar::io_detail {
namespace {

/// The file of the binary that holds this code: a shared object's path from its link map, or
/// the program's from /proc/self/exe (the main program's link-map name is empty).
std::string own_binary() {
  Dl_info info{};
  link_map* map = nullptr;
  if (dladdr1(reinterpret_cast<void*>(&own_binary), &info, reinterpret_cast<void**>(&map),
              RTLD_DL_LINKMAP) != 0 &&
      map != nullptr && map->l_name != nullptr && map->l_name[0] != '\0') {
    char resolved[PATH_MAX];
    if (::realpath(map->l_name, resolved) != nullptr) return resolved;
    return map->l_name;
  }
  char exe[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0) return "";
  exe[n] = '\0';
  return exe;
}

struct Loaded {
  void* handle = nullptr;
  std::string path;
};

// The directories add_plugin_directory named. Function-local statics: a static initialiser of
// another translation unit may add one before this file's globals would be constructed.
// Never destroyed: a static destructor of another translation unit (a consumer's) may still
// open a .vdb at exit, after this file's statics would be gone.
std::mutex& added_mutex() {
  static auto* m = new std::mutex;
  return *m;
}
std::vector<std::string>& added_directories() {
  static auto* dirs = new std::vector<std::string>;
  return *dirs;
}

}  // namespace

void add_plugin_directory(const char* dir) {
  if (dir == nullptr || dir[0] == '\0') return;
  std::filesystem::path p = std::filesystem::path(dir).lexically_normal();
  if (!p.has_filename() && p != p.root_path()) p = p.parent_path();  // "a/b/" is "a/b"
  const std::string s = p.string();
  const std::lock_guard<std::mutex> lock(added_mutex());
  std::vector<std::string>& dirs = added_directories();
  if (std::find(dirs.begin(), dirs.end(), s) == dirs.end()) dirs.push_back(s);
}

std::vector<std::string> plugin_directories() {
  if (const char* dir = std::getenv("CEDAR_PLUGIN_DIR"); dir != nullptr && dir[0] != '\0')
    return {dir};
  std::vector<std::string> dirs;
  const auto add = [&](const std::filesystem::path& d) {
    const std::string s = d.lexically_normal().string();
    for (const std::string& e : dirs)
      if (e == s) return;
    dirs.push_back(s);
  };
  {
    const std::lock_guard<std::mutex> lock(added_mutex());
    for (const std::string& d : added_directories()) add(d);
  }
  if (const std::string self = own_binary(); !self.empty())
    add(std::filesystem::path(self).parent_path() / CEDAR_PLUGIN_RELATIVE_DIR);
  add(CEDAR_PLUGIN_BUILD_DIR);
  add(CEDAR_PLUGIN_INSTALL_DIR);
  return dirs;
}

namespace {

std::mutex loaded_mutex;
std::map<std::string, Loaded> loaded;  // only successes: a fixed install is retried

void* symbol_of(const Loaded& library, const char* symbol, const std::string& prefix) {
  ::dlerror();
  void* address = ::dlsym(library.handle, symbol);
  if (address == nullptr) {
    const char* why = ::dlerror();
    throw Error(prefix + "cannot load " + library.path + ": " +
                (why ? why : std::string(symbol) + ": no such symbol"));
  }
  return address;
}

// dlopen of `file` (a path or a soname), or "<prefix>cannot load <file>: <dlerror>". RTLD_LOCAL:
// the library's own dependencies stay out of the program's symbol namespace.
Loaded open_library(const std::string& file, const std::string& prefix) {
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    throw Error(prefix + "cannot load " + file + ": " + (why ? why : "dlopen failed"));
  }
  return Loaded{handle, file};
}

}  // namespace

void* library_symbol(const std::string& soname, const char* symbol, const std::string& subject,
                     const std::string& needs) {
  const std::lock_guard<std::mutex> lock(loaded_mutex);
  const std::string prefix = subject + ": " + needs + ": ";
  auto it = loaded.find(soname);
  if (it == loaded.end()) {
    it = loaded.emplace(soname, open_library(soname, prefix)).first;
  }
  return symbol_of(it->second, symbol, prefix);
}

void* plugin_symbol(const std::string& name, const char* symbol, const std::string& subject,
                    const std::string& needs) {
  const std::lock_guard<std::mutex> lock(loaded_mutex);
  const std::string prefix = subject + ": " + needs + ": ";
  auto it = loaded.find(name);
  if (it == loaded.end()) {
    const std::string file = "lib" + name + ".so";
    std::string tried;
    for (const std::string& dir : plugin_directories()) {
      const std::string path = (std::filesystem::path(dir) / file).string();
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) {
        tried += (tried.empty() ? "" : ", ") + path;
        continue;
      }
      it = loaded.emplace(name, open_library(path, prefix)).first;
      break;
    }
    if (it == loaded.end()) {
      throw Error(prefix + file + " not found (tried " + tried +
                  "; set CEDAR_PLUGIN_DIR to the directory that holds it)");
    }
  }
  return symbol_of(it->second, symbol, prefix);
}

}  // namespace cedar::io_detail
