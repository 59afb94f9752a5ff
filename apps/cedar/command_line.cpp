// The command line shared by cedar and cedar-mpi (command_line.hpp): the subcommands, the
// usage messages, and the mapping of failures to exit statuses (DESIGN "Reliability").

#include "command_line.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/version.hpp"
#include "commands.hpp"

namespace {

// Control characters (a \u0000 in a scene's key, say) would cut or garble the message on a
// terminal: they are printed as \uXXXX (issue 11).
std::string printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (static_cast<unsigned char>(c) < 0x20 && c != '\n') {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The nearest of `names` to `word`, or "" when none is within a third of its length.
std::string nearest(const std::string& word, const std::vector<std::string>& names) {
  std::string best;
  std::size_t distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& name : names) {
    const std::size_t d = edit_distance(word, name);
    if (d < distance) distance = d, best = name;
  }
  return best;
}

// CLI11 2.1 says "A subcommand is required" for `cedar frobnicate` and "The following argument
// was not expected: --verison": say what was unknown, and suggest the nearest name.
std::string usage_message(const CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
  std::string what = e.what();
  std::vector<std::string> commands;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    commands.push_back(sub->get_name());
  if (argc > 1 && argv[1][0] != '-' &&
      std::find(commands.begin(), commands.end(), std::string(argv[1])) == commands.end()) {
    what = "unknown command '" + std::string(argv[1]) + "'";
    const std::string near = nearest(argv[1], commands);
    return what + (near.empty() ? "" : "; did you mean '" + near + "'?");
  }
  // `cedar --verison` alone: CLI11 says only that a subcommand is required, before it looks at
  // the option (--help and --version themselves never get here). A bare "--" ends the options:
  // it is not an unknown one.
  if (argc > 1 && std::string(argv[1]).rfind("--", 0) == 0 && std::string(argv[1]) != "--") {
    const std::string word = std::string(argv[1]).substr(0, std::string(argv[1]).find('='));
    const std::string near = nearest(word, {"--help", "--version"});
    return "unknown option " + word + (near.empty() ? "" : "; did you mean " + near + "?");
  }
  const std::string unexpected = "argument was not expected: ";
  const std::size_t at = what.find(unexpected);
  if (at != std::string::npos) {
    const std::string word = what.substr(at + unexpected.size());
    std::vector<std::string> options = {"--help", "--version"};
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (!sub->parsed()) continue;
      for (const CLI::Option* o : sub->get_options()) {
        for (const std::string& name : o->get_lnames()) options.push_back("--" + name);
      }
    }
    if (word.rfind("--", 0) == 0) {
      const std::string near = nearest(word, options);
      return "unknown option " + word + (near.empty() ? "" : "; did you mean " + near + "?");
    }
    return "unexpected argument " + word;
  }
  return what;
}

}  // namespace

namespace cedar::cli {

void add_commands(CLI::App& app, const std::string& program) {
  app.name(program);
  app.set_version_flag("--version", program + " " + cedar::version_string);
  app.require_subcommand(1);
  app.fallthrough();
  add_scene_command(app);
  add_make_command(app);
  add_info_command(app);
  add_dump_command(app);
  add_check_command(app);
  add_convert_command(app);
  add_experiment_command(app);
  add_render_command(app);
  add_mesh_command(app);
  add_csg_command(app);
  add_offset_command(app);
  add_shell_command(app);
  add_slice_command(app);
}

Outcome run_command_line(CLI::App& app, int argc, char** argv, const std::string& program) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return {app.exit(e), "", ""};  // --help, --version
    return {2, printable(usage_message(app, e, argc, argv)),
            "Run '" + program + " --help' (or '" + program + " <command> --help') for usage."};
  } catch (const CheckFailed&) {
    return {1, "", ""};  // the command printed its report
  } catch (const cedar::Error& e) {
    return {1, printable(e.what()), ""};
  } catch (const std::bad_alloc&) {
    // Sizes are checked before allocating (issue 11, bug 8); this is the last line of defence.
    return {1,
            "out of memory: the input asks for more memory than this machine can give (a larger "
            "--sigma, or a smaller domain, needs less)",
            ""};
  } catch (const std::exception& e) {
    return {1, printable(e.what()), ""};
  }
  return {};
}

std::string error_text(const std::string& program, const Outcome& outcome) {
  if (outcome.error.empty()) return "";
  std::string text = program + ": error: " + outcome.error + "\n";
  if (!outcome.hint.empty()) text += outcome.hint + "\n";
  return text;
}

}  // namespace cedar::cli
