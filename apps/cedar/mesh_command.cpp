// cedar mesh IN -o OUT.{stl,ply,obj,svg} [--json] [--threads T] [--seed S] [--certify]
//            [--self-intersections] [--grid] [--no-check] [--adaptive [--max-error E]] [--verbose]
// SPEC §7: the boundary mesh of an image of any kind — BIR by seed Alg 10, TIR through
// to_bir (SPEC §6.6) then Alg 10, CDR by marching simplices — written by extension
// (include/cedar/io/mesh_io.hpp), with the checks of check_mesh printed. SPEC §7's saturation
// note: a CDR with δ < σ√n may lose sign changes along lattice edges, so that case is warned
// about. A mesh that fails its checks is still written (to be looked at) but the exit status is 1.
// --no-check skips the checks (and their printout) for users who trust the extraction.
// --certify (issue 14, docs/mesh_bound.md): a 3-D CDR's mesh also gets its certified bound ε
// (mesh_bound); 3-D meshes always report their triangle count and min_angle_p1.
// --adaptive (3-D CDR, issue 14, docs/adaptive_mesh.md): the certified adaptive mesh
// (include/cedar/adaptive_mesh.hpp), reported with its certificate (as --certify) and the E kept.
// --verbose (issue 19): each phase's wall and CPU time and the peak memory so far, on stderr.

#include <sys/resource.h>

#include <tbb/task_arena.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <variant>

#include <nlohmann/json.hpp>

#include "cedar/adaptive_mesh.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_bound.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "commands.hpp"
#include "output.hpp"
#include "progress.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct MeshArgs {
  std::string input, output;
  bool json = false, self_intersections = false, grid = false, no_check = false;
  bool verbose = false;    // issue 19: --verbose, the phase times
  bool certify = false;    // issue 14: --certify
  bool adaptive = false;   // issue 14: --adaptive (implies the certificate)
  double max_error = 0.0;  // --max-error; 0 = the default E
  int threads = 0;
  std::uint64_t seed = 0;
};

bool is_svg(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".svg";
}

/// Issue 19: where the time of `cedar mesh` goes. Each phase() line gives the wall time and the
/// process's CPU time (all threads, user + system) since the previous line and the peak resident
/// memory so far (getrusage), so that waiting (wall ≫ CPU) and serial phases (CPU ≈ wall on
/// several threads) show; then the system part of that CPU time and the page faults taken, so
/// that first touches of fresh memory (the kernel clearing pages) show where they happen. Printed
/// to stderr with --verbose only; nothing is printed otherwise.
class PhaseClock {
 public:
  explicit PhaseClock(bool on) : on_(on) { mark(); }
  void phase(const char* name) {
    if (!on_) return;
    const double wall0 = wall_, cpu0 = cpu_;
    const double system0 = system_;
    const long faults0 = faults_;
    mark();
    struct rusage usage {};
    ::getrusage(RUSAGE_SELF, &usage);
    std::fprintf(stderr,
                 "cedar: mesh: %-10s %8.3f s wall %8.3f s cpu %8.1f MB peak %8.3f s system %8ld "
                 "faults\n",
                 name, wall_ - wall0, cpu_ - cpu0, static_cast<double>(usage.ru_maxrss) / 1024.0,
                 system_ - system0, faults_ - faults0);
  }

 private:
  void mark() {
    wall_ =
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    timespec t{};
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    cpu_ = static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
    struct rusage usage {};
    ::getrusage(RUSAGE_SELF, &usage);
    system_ = static_cast<double>(usage.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(usage.ru_stime.tv_usec);
    faults_ = usage.ru_minflt + usage.ru_majflt;
  }
  bool on_;
  double wall_ = 0, cpu_ = 0, system_ = 0;
  long faults_ = 0;
};

/// Issue 19: the mesh file written on a thread of its own while the caller goes on, when more
/// than one thread is allowed (threads ≠ 1); in turn, on the caller's thread, otherwise (its
/// error thrown at once). The writer's parallel encoding runs in an arena of the same number of
/// threads. finish() waits and rethrows what the write threw; the destructor waits too (an
/// exception of the caller's own leaves no thread running), dropping the write's error in favour
/// of the one in flight.
class BackgroundWrite {
 public:
  template <class F>
  BackgroundWrite(int threads, F&& write) {
    const int workers = threads > 0 ? threads : tbb::task_arena::automatic;
    if (threads == 1) {
      tbb::task_arena(workers).execute(write);  // throws here, as a write in turn does
      return;
    }
    overlapped_ = true;
    thread_ = std::thread([workers, write = std::forward<F>(write), this] {
      try {
        tbb::task_arena(workers).execute(write);
      } catch (...) {
        error_ = std::current_exception();
      }
    });
  }
  BackgroundWrite(const BackgroundWrite&) = delete;
  BackgroundWrite& operator=(const BackgroundWrite&) = delete;
  ~BackgroundWrite() {
    if (thread_.joinable()) thread_.join();
  }
  bool overlapped() const noexcept { return overlapped_; }
  void finish() {
    if (thread_.joinable()) thread_.join();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  std::thread thread_;
  std::exception_ptr error_;
  bool overlapped_ = false;
};

// ---- issue 14: the certificate (--certify) and the quality measures of 3-D meshes ----

/// What a 3-D mesh reports always (triangles, min_angle_p1) and, certified, with --certify.
struct Certificate {
  std::int64_t triangles = 0;
  double min_angle_p1 = 0;
  std::optional<MeshBound> bound;
};

template <int n, class Image>
std::optional<Certificate> certificate(const MeshArgs& a, const Image& image, const Mesh<n>& mesh,
                                       const Exec& exec) {
  if constexpr (n != 3) {
    return std::nullopt;
  } else {
    Certificate c;
    c.triangles = static_cast<std::int64_t>(mesh.simplices.size());
    c.min_angle_p1 = min_angle_percentile(mesh, 1.0, exec);
    if constexpr (Image::kind == ImageKind::cdr) {
      if (a.certify || a.adaptive) c.bound = mesh_bound(image, mesh, exec);
    }
    return c;
  }
}

void add_certificate(nlohmann::json& j, const std::optional<Certificate>& c) {
  if (!c) return;
  j["triangles"] = c->triangles;
  j["min_angle_p1"] = c->min_angle_p1;
  if (!c->bound) return;
  j["hausdorff_bound"] = c->bound->hausdorff_bound;
  j["hausdorff_bound_reverse"] = c->bound->hausdorff_bound_reverse
                                     ? nlohmann::json(*c->bound->hausdorff_bound_reverse)
                                     : nlohmann::json(nullptr);
  j["separates"] = c->bound->separates;
}

void print_certificate(std::ostream& out, const std::optional<Certificate>& c) {
  if (!c) return;
  out << "min angle p1 " << format_number(c->min_angle_p1) << " degrees\n";
  if (!c->bound) return;
  out << "hausdorff bound " << format_number(c->bound->hausdorff_bound)
      << " (every point of the mesh within it of the boundary)\n"
      << "reverse bound "
      << (c->bound->hausdorff_bound_reverse ? format_number(*c->bound->hausdorff_bound_reverse)
                                            : std::string("none (not proven)"))
      << "\n"
      << "separates    " << (c->bound->separates ? "yes" : "no") << "\n";
}

template <int n, class Image>
void run(const MeshArgs& a, const Image& image, PhaseClock& clock) {
  if (a.adaptive && (n != 3 || Image::kind != ImageKind::cdr)) {
    throw Error(a.input + ": --adaptive needs a 3-D CDR; this image is " +
                describe_kind(Image::kind, n));
  }
  if (a.certify && (n != 3 || Image::kind != ImageKind::cdr)) {
    throw Error(a.input +
                ": --certify needs a 3-D CDR (its certified balls bound the mesh); this "
                "is " +
                describe_kind(Image::kind, n));
  }
  check_mesh_path<n>(a.output);  // before any work: a bad extension writes nothing
  refuse_output_over_input(a.output, {a.input});
  std::ostream& out = summary_stream(a.output);  // stderr when -o is a pipe or a device
  if constexpr (Image::kind == ImageKind::cdr) {
    // SPEC §7: an edge of length up to σ√n crossing ∂A has both ends unsaturated only if δ ≥ σ√n.
    const double delta = image.quant.delta();
    const double needed = image.frame.sigma * std::sqrt(static_cast<double>(n));
    if (thin_band<n>(image)) {
      std::cerr << "cedar: warning: " << a.input << ": delta " << format_number(delta)
                << " < sigma*sqrt(" << n << ") = " << format_number(needed)
                << ": saturated cells may hide boundary crossings (SPEC §7); make the CDR with a "
                   "larger delta\n";
    }
  }
  MeshOptions options;
  options.exec.threads = threads_option(a.threads);
  options.seed = a.seed;
  options.allow_thin_band = true;  // warned above
  options.adaptive = a.adaptive;
  options.max_error = a.max_error;
  ProgressBar bar("cedar mesh " + a.output);  // on a terminal only (issue 11)
  options.exec.progress = [&bar](double f) { bar.update(f); };
  AdaptiveStats adapted;  // --adaptive: what it did (issue 14)
  const Mesh<n> mesh = [&] {
    if constexpr (n == 3 && Image::kind == ImageKind::cdr) {
      if (a.adaptive) return adaptive_mesh(image, options, &adapted);
    }
    return to_mesh<n>(image, options);
  }();
  bar.finish();
  clock.phase(a.adaptive ? "adaptive" : "to_mesh");
  if (mesh.simplices.empty()) {
    std::cerr << "cedar: note: " << a.input
              << ": the image has no boundary in its domain (an empty shape, or every cell on one "
                 "side): the mesh is empty\n";
  }
  // The file is written while the checks and the quality measure run (issue 19): they only read
  // the mesh, and the writer's serial part (copying into the page cache, fsync) then overlaps
  // them. On one thread (--threads 1) everything runs in turn on the caller's thread.
  BackgroundWrite writer(options.exec.threads, [&] {
    if constexpr (n == 2) {
      if (is_svg(a.output) && a.grid) {
        SvgOptions svg;
        if constexpr (Image::kind == ImageKind::bir) svg.bir = &image;
        if constexpr (Image::kind == ImageKind::tir) svg.tir = &image;
        if constexpr (Image::kind == ImageKind::cdr) svg.cdr = &image;
        write_svg(a.output, mesh, svg);
        return;
      }
    }
    write_mesh<n>(a.output, mesh);
  });
  if (!writer.overlapped()) clock.phase("write");
  MeshReport r;
  if (!a.no_check) {
    MeshCheckOptions checks;
    checks.exec.threads = options.exec.threads;
    checks.self_intersections = a.self_intersections && n == 3;
    r = check_mesh<n>(mesh, checks);
    clock.phase("checks");
  }
  const std::optional<Certificate> cert = certificate<n, Image>(a, image, mesh, options.exec);
  if (cert) clock.phase(cert->bound ? "certify" : "min_angle");
  writer.finish();  // a failed write throws here, before anything is printed
  if (writer.overlapped()) clock.phase("write_wait");
  const char* simplex = n == 3 ? "triangles" : "segments";
  if (a.adaptive && cert && cert->bound && cert->bound->hausdorff_bound > adapted.max_error) {
    std::cerr << "cedar: note: " << a.input << ": the certified bound "
              << format_number(cert->bound->hausdorff_bound) << " exceeds --max-error "
              << format_number(adapted.max_error)
              << " where the plain mesh's own triangles already did (they were kept)\n";
  }
  // --adaptive adds the E kept, the plain mesh's size and the coarse start's factor k (1: the
  // collapses began from the plain mesh) to the certificate's keys.
  const auto add_adaptive = [&](nlohmann::json& j) {
    if (!a.adaptive) return;
    j["max_error"] = adapted.max_error;
    j["plain_triangles"] = adapted.plain_triangles;
    j["coarse_start"] = adapted.coarse_factor;
  };
  const auto print_adaptive = [&](std::ostream& o) {
    if (!a.adaptive) return;
    o << "adaptive    " << adapted.plain_triangles << " -> " << mesh.simplices.size()
      << " triangles within max-error " << format_number(adapted.max_error) << " (coarse start "
      << adapted.coarse_factor << ")\n";
  };
  if (a.no_check) {
    const auto nv = static_cast<std::int64_t>(mesh.vertices.size());
    const auto ns = static_cast<std::int64_t>(mesh.simplices.size());
    if (a.json) {
      const nlohmann::json j = {
          {"file", a.input}, {"output", a.output}, {"kind", image_kind_name(Image::kind)},
          {"dimension", n},  {"vertices", nv},     {"simplices", ns},
          {"checked", false}};
      nlohmann::json k = j;
      add_certificate(k, cert);
      add_adaptive(k);
      out << k.dump(2) << "\n";
    } else {
      out << "wrote " << a.output << ": " << nv << " vertices, " << ns << " " << simplex
          << "\nchecks skipped (--no-check)\n";
      print_certificate(out, cert);
      print_adaptive(out);
    }
    return;
  }
  if (a.json) {
    nlohmann::json j = {{"file", a.input},
                        {"output", a.output},
                        {"kind", image_kind_name(Image::kind)},
                        {"dimension", n},
                        {"vertices", r.vertices},
                        {"simplices", r.simplices},
                        {"closed", r.closed()},
                        {"manifold", r.manifold()},
                        {"oriented", r.oriented()},
                        {"open_faces", r.open_faces},
                        {"misoriented_faces", r.misoriented_faces},
                        {"nonmanifold_vertices", r.nonmanifold_vertices},
                        {"degenerate", r.degenerate},
                        {"area", r.area},
                        {"volume", r.volume},
                        {"euler", r.euler},
                        {"ok", r.ok()},
                        {"problems", r.problems}};
    j["self_intersections"] =
        r.self_intersections < 0 ? nlohmann::json(nullptr) : nlohmann::json(r.self_intersections);
    add_certificate(j, cert);
    add_adaptive(j);
    out << j.dump(2) << "\n";
  } else {
    const auto yes = [](bool b) { return b ? "yes" : "NO"; };
    out << "wrote " << a.output << ": " << r.vertices << " vertices, " << r.simplices << " "
        << simplex << "\n"
        << "closed      " << yes(r.closed()) << " (" << r.open_faces << " open faces)\n"
        << "manifold    " << yes(r.manifold()) << " (" << r.nonmanifold_vertices
        << " non-manifold vertices)\n"
        << "oriented    " << yes(r.oriented()) << " (" << r.misoriented_faces
        << " misoriented faces)\n"
        << "degenerate  " << r.degenerate << "\n"
        << (n == 3 ? "area        " : "length      ") << format_number(r.area) << "\n"
        << (n == 3 ? "volume      " : "area        ") << format_number(r.volume) << "\n"
        << "euler       " << r.euler << "\n";
    if (r.self_intersections >= 0) out << "self-intersections " << r.self_intersections << "\n";
    print_certificate(out, cert);
    print_adaptive(out);
    out << (r.ok() ? "ok" : "FAILED") << "\n";
  }
  if (!r.ok()) {
    std::cerr << "cedar: error: " << a.output << ": the mesh fails its checks (it was written):\n";
    for (const std::string& p : r.problems) std::cerr << "  " << p << "\n";
    throw CheckFailed();
  }
}

}  // namespace

void add_mesh_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "mesh", "Extract the boundary mesh of an image (.stl .ply .obj; 2-D: .svg .ply .obj)");
  auto a = std::make_shared<MeshArgs>();
  cmd->add_option("IN", a->input,
                  "Image file (.cedar, .nrrd, .mha, .mhd, .vdb): BIR, TIR or CDR, 2-D or 3-D")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Mesh file: .stl, .ply, .obj, .3mf (3-D); .svg, .ply, .obj (2-D)")
      ->required();
  cmd->add_flag("--json", a->json, "Print the mesh checks as one JSON object");
  cmd->add_flag("--verbose", a->verbose,
                "Print each phase's wall and CPU time and the peak memory so far to stderr");
  cmd->add_option("--threads", a->threads, "Worker threads (0 = all)")
      ->check(non_negative_number());
  cmd->add_option("--seed", a->seed,
                  "TIR: seed of the TIR -> BIR dilation's tie breaks (SPEC 6.6)");
  cmd->add_flag("--self-intersections", a->self_intersections,
                "Also count intersecting triangle pairs (3-D; quadratic at worst)");
  cmd->add_flag("--grid", a->grid,
                "SVG: draw the image's cells (filled by value) under the contours");
  cmd->add_flag("--no-check", a->no_check,
                "Skip the mesh checks (closed, manifold, oriented, measures): write and exit 0")
      ->excludes("--self-intersections");
  cmd->add_flag("--certify", a->certify,
                "3-D CDR: also compute the certified bound of the mesh's distance to the "
                "boundary (hausdorff_bound, separates; docs/mesh_bound.md)");
  cmd->add_flag("--adaptive", a->adaptive,
                "3-D CDR: fewer, better triangles within a certified bound, reported as with "
                "--certify (issue 14, docs/adaptive_mesh.md)");
  cmd->add_option("--max-error", a->max_error,
                  "With --adaptive: the certified bound to keep, world units (default: the larger "
                  "of 1.5x the plain mesh's bound and sigma/4)")
      ->check(positive_number())
      ->needs("--adaptive");
  cmd->callback([a] {
    naming_file({a->input, a->output}, [&] {
      PhaseClock clock(a->verbose);
      const AnyImage image = read_image_threads(a->input, a->threads);
      clock.phase("read");
      std::visit(
          [&](const auto& im) {
            using I = std::decay_t<decltype(im)>;
            constexpr int n = image_dimension<std::decay_t<decltype(im)>>;
            if constexpr (n == 2 || n == 3) {
              run<n, I>(*a, im, clock);
            } else {
              throw Error(a->input + ": holds " + describe_kind(I::kind, n) +
                          "; cedar mesh extracts 2-D and 3-D images");
            }
          },
          image);
      clock.phase("free");  // the mesh's memory given back
    });
  });
}

}  // namespace cedar::cli
