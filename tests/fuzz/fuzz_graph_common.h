#pragma once
// Shared by the two graph-file fuzz targets: load the bytes and, if they are accepted, touch
// everything a caller may touch (every image, statistic, neighbour list), so ASan sees any
// out-of-bounds view the validator let through.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algo/graph/graph.h"
#include "algo/graph/node_stats.h"

inline void fuzz_graph_bytes(std::vector<std::uint8_t> bytes) {
  using namespace posegraph;
  auto g = Graph::from_bytes(std::move(bytes), "fuzz.pgraph");
  if (!g.ok()) return;
  std::vector<std::uint16_t> coarse(static_cast<std::size_t>(g->coarse_count()));
  unsigned sink = 0;
  const int n = g->node_count() < 256 ? g->node_count() : 256;
  for (int i = 0; i < n; ++i) {
    const NodeStats s = image_stats(g->image(i), g->canonical(), coarse.data());
    sink += static_cast<unsigned>(s.sum) + g->stats(i).norm + g->coarse(i)[0];
    for (float v : g->channels(i)) sink += static_cast<unsigned>(v != 0);
    for (float v : g->positions(i)) sink += static_cast<unsigned>(v != 0);
    for (std::uint32_t k : g->neighbours(i)) {
      if (k >= static_cast<std::uint32_t>(g->node_count())) __builtin_trap();  // validator missed it
      sink += k;
    }
  }
  if (sink == 0xFFFFFFFFu) __builtin_trap();  // keeps the loop from being optimised away
}
