#pragma once

// A test truss: members on the line y = 0, z = 1 between box linkers (half
// size 0.05) at the given x, radius 25 mm, ids "m0", "m1", ... and linkers
// "n0", "n1", ...

#include <string>
#include <vector>

#include "models/truss.h"

namespace climb::tem::testing {

inline models::Truss LineTruss(const std::vector<double>& linker_x) {
  models::Truss t;
  for (size_t i = 0; i < linker_x.size(); ++i) {
    models::Linker l;
    l.id = "n" + std::to_string(i);
    l.position = {linker_x[i], 0, 1};
    t.linkers.push_back(l);
    if (i == 0) continue;
    models::Member m;
    m.id = "m" + std::to_string(i - 1);
    m.a = {linker_x[i - 1] + 0.05, 0, 1};
    m.b = {linker_x[i] - 0.05, 0, 1};
    m.radius = 0.025;
    t.members.push_back(m);
  }
  return t;
}

}  // namespace climb::tem::testing
