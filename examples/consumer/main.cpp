// A consumer of the installed library (examples/consumer/CMakeLists.txt): makes a CDR of a 3-D
// scene, checks it (consistent, and correct for the scene's shape), meshes it, checks the mesh
// (closed, manifold, oriented) and writes it as STL; with OpenVDB, writes the CDR as OUT.stl.vdb
// and reads it back (libcedar loads its OpenVDB plugin from the install). Prints "check passed"
// and exits 0 only when every check passes; the ctest examples.consumer looks for both, and for
// the STL.
// Usage: consumer SCENE.json OUT.stl

#include <cstdio>
#include <variant>

#include <cedar/convert.hpp>
#include <cedar/io/mesh_io.hpp>
#include <cedar/io/vdb.hpp>
#include <cedar/mesh_check.hpp>
#include <cedar/mesh_extract.hpp>
#include <cedar/properties.hpp>
#include <cedar/scene.hpp>
#include <cedar/version.hpp>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer SCENE.json OUT.stl\n");
    return 2;
  }
  try {
    using namespace cedar;
    const AnyScene any = load_scene(argv[1]);
    if (dimension(any) != 3) throw Error(std::string(argv[1]) + ": not a 3-D scene");
    const Scene<3>& scene = std::get<Scene<3>>(any);
    const double sigma = 0.5;
    const Quant quant = Quant::from_delta(2 * sigma, 8);
    const Cdr<3> cdr = to_cdr<3>(scene.shape, frame_for<3>(scene, sigma, quant), quant);
    const PropertyReport consistent = check_consistent<3>(cdr);
    const PropertyReport correct = check_correct<3>(cdr, scene.shape);
    const Mesh<3> mesh = to_mesh<3>(cdr);
    const MeshReport mesh_report = check_mesh<3>(mesh);
    write_mesh<3>(argv[2], mesh);
    std::printf(
        "cedar %s: %lld x %lld x %lld cells; consistent: %lld checked, %lld violated; "
        "correct: %lld checked, %lld violated, %lld undecided\n",
        version_string, static_cast<long long>(cdr.frame.size[0]),
        static_cast<long long>(cdr.frame.size[1]), static_cast<long long>(cdr.frame.size[2]),
        static_cast<long long>(consistent.checked), static_cast<long long>(consistent.violated),
        static_cast<long long>(correct.checked), static_cast<long long>(correct.violated),
        static_cast<long long>(correct.undecided));
    std::printf("mesh: %zu triangles, closed %d, manifold %d, oriented %d; wrote %s\n",
                mesh.simplices.size(), mesh_report.closed(), mesh_report.manifold(),
                mesh_report.oriented(), argv[2]);
    bool vdb_ok = true;
#if CEDAR_HAVE_OPENVDB
    const std::string vdb = std::string(argv[2]) + ".vdb";
    write_vdb(vdb, cdr);
    vdb_ok = read_vdb(vdb) == cdr;
    std::printf("vdb: wrote %s, read back %s\n", vdb.c_str(),
                vdb_ok ? "the same CDR" : "ANOTHER CDR");
#endif
    const bool ok = vdb_ok && consistent.ok() && correct.ok() && mesh_report.closed() &&
                    mesh_report.manifold() && mesh_report.oriented() && !mesh.simplices.empty();
    std::printf("%s\n", ok ? "check passed" : "check FAILED");
    return ok ? 0 : 1;
  } catch (const cedar::Error& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
