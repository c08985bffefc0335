#pragma once
// The graph settings test_cmu builds with: the paper's (node threshold 0.55 m, every edge within
// 1.2 m, about 1,450 nodes from CMU), not BuildOptions' defaults (0.25 m, k 16: about 4,700
// nodes): its tests are about the paper's scale (Cmu.GraphAtThePapersScale) and its bounds were
// measured on that graph.
#include "algo/offline/build.h"

namespace posegraph::test {

inline BuildOptions paper_build_options() {
  BuildOptions o;
  o.node_threshold = 0.55;
  o.max_degree = 0;
  return o;
}

}  // namespace posegraph::test
