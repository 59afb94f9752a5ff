// The cedar command-line tool. Errors print "cedar: error: …" on stderr; usage errors exit 2,
// failures of the work itself exit 1 (DESIGN "Reliability").

#include <exception>
#include <iostream>
#include <new>

#include <CLI/CLI.hpp>

#include "cedar/error.hpp"
#include "cedar/io/files.hpp"
#include "cedar/version.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  cedar::remove_temporary_files_on_signals();  // no *.tmp-* left by SIGINT / SIGTERM (issue 11)
  CLI::App app{
      "cedar: certified clipped signed Euclidean distance representations (CDR) of shapes"};
  app.name("cedar");
  app.set_version_flag("--version", std::string("cedar ") + cedar::version_string);
  app.require_subcommand(1);
  app.fallthrough();
  cedar::cli::add_scene_command(app);
  cedar::cli::add_make_command(app);
  cedar::cli::add_info_command(app);
  cedar::cli::add_dump_command(app);
  cedar::cli::add_check_command(app);
  cedar::cli::add_convert_command(app);
  cedar::cli::add_experiment_command(app);
  cedar::cli::add_render_command(app);
  cedar::cli::add_mesh_command(app);
  cedar::cli::add_csg_command(app);
  cedar::cli::add_offset_command(app);
  cedar::cli::add_shell_command(app);
  cedar::cli::add_slice_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "cedar: error: " << e.what() << "\n"
              << "Run 'cedar --help' (or 'cedar <command> --help') for usage.\n";
    return 2;
  } catch (const cedar::cli::CheckFailed&) {
    return 1;  // the command printed its report
  } catch (const cedar::Error& e) {
    std::cerr << "cedar: error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    // Sizes are checked before allocating (issue 11, bug 8); this is the last line of defence.
    std::cerr << "cedar: error: out of memory: the input asks for more memory than this machine "
                 "can give (a larger --sigma, or a smaller domain, needs less)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "cedar: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
