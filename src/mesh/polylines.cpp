// SPEC §7: the segments of a 2-D mesh chained head to tail into polylines (include/cedar/mesh.hpp).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cedar/mesh.hpp"

namespace cedar {

std::vector<Polyline> polylines(const Mesh<2>& mesh) {
  // Segments leave their first vertex and enter their second. Open chains start where a vertex
  // has more segments leaving than entering; what is left are closed loops. Each walk takes the
  // first unused segment leaving the current vertex (in mesh order: deterministic).
  const std::size_t nv = mesh.vertices.size();
  std::vector<std::uint32_t> first(nv + 1, 0);
  std::vector<std::int64_t> balance(nv, 0);
  for (const auto& seg : mesh.simplices) {
    ++first[seg[0] + 1];
    ++balance[seg[0]];
    --balance[seg[1]];
  }
  for (std::size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  std::vector<std::uint32_t> leaving(mesh.simplices.size());
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t k = 0; k < mesh.simplices.size(); ++k)
      leaving[fill[mesh.simplices[k][0]]++] = static_cast<std::uint32_t>(k);
  }
  std::vector<std::uint32_t> cursor(first.begin(), first.end() - 1);
  std::vector<bool> used(mesh.simplices.size(), false);
  std::vector<Polyline> out;
  const auto walk = [&](std::size_t start) {
    Polyline chain;
    chain.vertices.assign({mesh.simplices[start][0], mesh.simplices[start][1]});
    used[start] = true;
    for (;;) {
      const std::uint32_t at = chain.vertices.back();
      while (cursor[at] < first[at + 1] && used[leaving[cursor[at]]]) ++cursor[at];
      if (cursor[at] == first[at + 1]) break;
      const std::uint32_t k = leaving[cursor[at]++];
      used[k] = true;
      chain.vertices.push_back(mesh.simplices[k][1]);
    }
    chain.closed = chain.vertices.size() > 2 && chain.vertices.back() == chain.vertices.front();
    if (chain.closed) chain.vertices.pop_back();
    out.push_back(std::move(chain));
  };
  for (std::size_t k = 0; k < mesh.simplices.size(); ++k)
    if (!used[k] && balance[mesh.simplices[k][0]] > 0) walk(k);
  for (std::size_t k = 0; k < mesh.simplices.size(); ++k)
    if (!used[k]) walk(k);
  return out;
}

}  // namespace cedar
