#pragma once
// Plugins of libcedar (docs/decisions.md "OpenVDB as a plugin"): shared objects that libcedar
// dlopens on first use, so that a program pays for a heavy library (libopenvdb) only when it
// reads or writes its files. Looked for, in this order:
//   1. $CEDAR_PLUGIN_DIR/lib<name>.so, when CEDAR_PLUGIN_DIR is set (then nowhere else);
//   2. the directories add_plugin_directory named, in the order they were added: find_package
//      (cedar) makes every program that links cedar::cedar add the plugin directory of the install
//      it was configured against (cmake/cedar_plugin_directory.cpp.in), wherever it was moved;
//   3. next to the binary that holds libcedar (the program, the Python module, a consumer's
//      shared object; dladdr, or /proc/self/exe for a program): <its dir>/<bin → lib/cedar>,
//      which is <prefix>/lib/cedar for an installed bin/cedar and build/<preset>/lib/cedar for the
//      build tree's bin/cedar;
//   4. the build tree's lib/cedar (the Python module and the tests run from there);
//   5. the configured install prefix's lib/cedar (consumers of an installed libcedar.a).
// A library whose own interface is C on plain data (lib3mf's v1 interface) is its own plugin:
// library_symbol dlopens it by its soname, found as the system finds libraries.

#include <string>
#include <vector>

namespace cedar::io_detail {

/// The directories plugin_symbol searches, in order (the rules above).
std::vector<std::string> plugin_directories();

/// Adds `dir` to the directories searched after $CEDAR_PLUGIN_DIR (rule 2 above), once however
/// often it is added. Thread-safe, and safe to call from a static initialiser (which is how
/// find_package(cedar)'s generated source calls it, before main).
void add_plugin_directory(const char* dir);

/// The address of `symbol` in the plugin lib<name>.so, loaded once (thread-safe). Throws
/// cedar::Error "<subject>: <needs>: …" naming the paths tried, or the one path that failed and
/// dlerror()'s reason.
void* plugin_symbol(const std::string& name, const char* symbol, const std::string& subject,
                    const std::string& needs);

/// The address of `symbol` in the shared library `soname` (dlopen's own search), loaded once.
/// Throws cedar::Error "<subject>: <needs>: cannot load <soname>: <dlerror>".
void* library_symbol(const std::string& soname, const char* symbol, const std::string& subject,
                     const std::string& needs);

}  // namespace cedar::io_detail
