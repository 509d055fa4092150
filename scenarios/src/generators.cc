#include "scenarios/generators.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <ext/pb_ds/assoc_container.hpp>
#include <ext/pb_ds/tree_policy.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace climb::scenarios {
namespace {

// every generated member is this long (metres): shorter ones leave no room
// for a gripper between the linkers, longer ones sag and outreach the robot
constexpr double kMinMemberLength = 0.8;
constexpr double kMaxMemberLength = 2.5;
// the lowest linker's bottom face is at least this high above the ground
constexpr double kGroundClearance = 0.1;

[[noreturn]] void Fail(const std::string& param, const std::string& detail) {
  throw GeneratorError(param, detail);
}

void CheckRange(const std::string& param, double value, double lo, double hi,
                const char* unit) {
  if (!(value >= lo && value <= hi)) {
    Fail(param, fmt::format("{:g} is not allowed; expected a number in "
                            "[{:g}, {:g}] ({})",
                            value, lo, hi, unit));
  }
}

void CheckCount(const std::string& param, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    Fail(param, fmt::format("{} is not allowed; expected an integer in "
                            "[{}, {}]",
                            value, lo, hi));
  }
}

// a member length implied by the parameters must lie in the allowed range;
// `what` says which members and how their length follows from `param`
void CheckImpliedLength(const std::string& param, double value, double length,
                        const std::string& what) {
  if (!(length >= kMinMemberLength - 1e-9 &&
        length <= kMaxMemberLength + 1e-9)) {
    Fail(param,
         fmt::format("{:g} is not allowed: it makes {} {:.4g} m long; "
                     "expected members {:g}–{:g} m long",
                     value, what, length, kMinMemberLength, kMaxMemberLength));
  }
}

models::Linker BoxLinker(const std::string& id, const Eigen::Vector3d& p_W,
                         double half_size) {
  models::Linker l;
  l.id = id;
  l.position = p_W;
  l.shape = models::LinkerShape::kBox;
  l.size = Eigen::Vector3d::Constant(half_size);
  return l;
}

// a member between two linkers, its end faces on the linker surfaces where
// the line between the centres leaves them
models::Member Between(const std::string& id, const models::Linker& from,
                       const models::Linker& to, double radius) {
  const Eigen::Vector3d d = to.position - from.position;
  models::Member m;
  m.id = id;
  m.a = from.SurfacePoint(d);
  m.b = to.SurfacePoint(-d);
  m.radius = radius;
  return m;
}

// ------------------------------------------------------------- random ----

// reproducible draws from the raw 64-bit output of std::mt19937_64 (whose
// sequence the standard fixes), unlike std::uniform_real_distribution
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  // uniform in [0, 1) from the top 53 bits
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // uniform in 0..n-1 (n > 0)
  size_t Index(size_t n) {
    return std::min(n - 1,
                    static_cast<size_t>(Uniform() * static_cast<double>(n)));
  }

 private:
  std::mt19937_64 engine_;
};

using Cell = std::array<int, 3>;

// the 18 lattice neighbours: 6 along the axes and 12 face diagonals
std::vector<Cell> NeighbourOffsets() {
  std::vector<Cell> offsets;
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        const int nonzero = (dx != 0) + (dy != 0) + (dz != 0);
        if (nonzero == 1 || nonzero == 2) offsets.push_back({dx, dy, dz});
      }
    }
  }
  return offsets;
}

// the lattice face a diagonal lies in, as (lowest corner, normal axis), so
// at most one diagonal per face and diagonals never cross
std::pair<Cell, int> FaceOf(const Cell& p, const Cell& q) {
  Cell corner{};
  int normal = 0;
  for (int i = 0; i < 3; ++i) {
    corner[i] = std::min(p[i], q[i]);
    if (p[i] == q[i]) normal = i;
  }
  return {corner, normal};
}

// the rule of models::ValidateTruss for one new member (ending on linker
// `to`) against the members and linkers near it; the full truss is validated
// again at the end
bool FitsIn(const models::Member& candidate, const models::Truss& truss,
            const models::Linker& to) {
  models::Truss local;
  local.members.push_back(candidate);
  for (const models::Member& m : truss.members) {
    const double d =
        models::SegmentDistance(candidate.a, candidate.b, m.a, m.b);
    if (d < candidate.radius + m.radius + 0.01) local.members.push_back(m);
  }
  if (local.members.size() == 1) return true;
  // only linkers near the candidate can excuse a contact with it
  for (const models::Linker& l : truss.linkers) {
    const double d = models::DistanceToAxis(l.position, candidate);
    if (d < l.BoundingRadius() + 0.1) local.linkers.push_back(l);
  }
  local.linkers.push_back(to);
  local.linkers.back().id = "candidate";
  try {
    models::ValidateTruss(local);
  } catch (const models::TrussError&) {
    return false;
  }
  return true;
}

// The cubic lattice the random truss grows on: n nodes a side, each node
// jittered, the lowest layer high enough that no linker comes closer than
// kGroundClearance, centred over the origin in x and y.
struct Lattice {
  Lattice(const GeneratorParams& p, Rng* rng) {
    // the smallest lattice with twice as many axis edges as members, so
    // rejected candidates leave enough room
    while (3 * n * n * (n - 1) < 2 * p.members) ++n;
    const double z0 = kGroundClearance + p.linker_half_size + p.jitter;
    const double centre = 0.5 * (n - 1) * p.spacing;
    nodes.resize(n * n * n);
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          Eigen::Vector3d jitter;
          for (int d = 0; d < 3; ++d)
            jitter[d] = rng->Uniform(-p.jitter, p.jitter);
          nodes[Index({i, j, k})] =
              Eigen::Vector3d(i * p.spacing - centre, j * p.spacing - centre,
                              z0 + k * p.spacing) +
              jitter;
        }
      }
    }
  }
  int Index(const Cell& c) const { return (c[2] * n + c[1]) * n + c[0]; }
  bool Inside(const Cell& c) const {
    return std::all_of(c.begin(), c.end(),
                       [this](int v) { return v >= 0 && v < n; });
  }
  int Cells() const { return n * n * n; }

  int n{2};
  std::vector<Eigen::Vector3d> nodes;
};

// A random truss grown edge by edge over a lattice from one node: each new
// member joins a node of the truss to a lattice neighbour.
//
// The candidates are the open edges from the truss's nodes to their
// neighbours, in a fixed order: the nodes in order of use, each with its 18
// offsets. Slot u * 18 + o is node used_[u] with offset o. A slot only ever
// closes (its edge taken, or a diagonal in its face placed), and a node's
// slots are added when it is used, so the open slots are kept in an
// order-statistics tree and the k-th candidate is found in O(log n) instead
// of listing them all for every draw.
class RandomGrowth {
 public:
  RandomGrowth(const GeneratorParams& p, const Lattice& lattice)
      : p_(p),
        lattice_(lattice),
        offsets_(NeighbourOffsets()),
        // edges placed or rejected, and faces that hold a diagonal, as flat
        // tables (at most 512² bytes for 500 members) so the search stays
        // fast in debug builds
        taken_(static_cast<size_t>(lattice.Cells()) * lattice.Cells(), 0),
        faces_(static_cast<size_t>(lattice.Cells()) * 3, 0),
        use_order_(lattice.Cells(), -1) {}

  // a linker at node c, once, and the candidates from it
  void Use(const Cell& c) {
    const int i = lattice_.Index(c);
    if (use_order_[i] >= 0) return;
    use_order_[i] = static_cast<int>(used_.size());
    truss_.linkers.push_back(
        BoxLinker(fmt::format("l{}", truss_.linkers.size()), lattice_.nodes[i],
                  p_.linker_half_size));
    used_.push_back(c);
    for (size_t o = 0; o < offsets_.size(); ++o) {
      const Cell q = Plus(c, offsets_[o]);
      if (!lattice_.Inside(q) || taken_[Edge(c, q)]) continue;
      if (IsDiagonal(c, q) && faces_[Face(c, q)]) continue;
      open_.insert(Slot(use_order_[i], o));
    }
  }

  size_t CandidateCount() const { return open_.size(); }

  // the k-th open edge (k < CandidateCount()), from a node in the truss
  std::pair<Cell, Cell> Candidate(size_t k) const {
    const size_t slot = *open_.find_by_order(k);
    const Cell& c = used_[slot / offsets_.size()];
    return {c, Plus(c, offsets_[slot % offsets_.size()])};
  }

  // the member c-q, kept when its length is allowed and it crosses no member
  void TryAdd(const Cell& c, const Cell& q, double radius) {
    Take(c, q);
    const models::Linker from =
        BoxLinker("", lattice_.nodes[lattice_.Index(c)], p_.linker_half_size);
    const models::Linker to =
        BoxLinker("", lattice_.nodes[lattice_.Index(q)], p_.linker_half_size);
    const models::Member m =
        Between(fmt::format("m{}", truss_.members.size()), from, to, radius);
    if (m.Length() < kMinMemberLength || m.Length() > kMaxMemberLength) return;
    if (!FitsIn(m, truss_, to)) return;
    truss_.members.push_back(m);
    Use(q);
    if (IsDiagonal(c, q)) BlockFace(c, q);
  }

  const models::Truss& truss() const { return truss_; }

 private:
  using SlotSet =
      __gnu_pbds::tree<size_t, __gnu_pbds::null_type, std::less<size_t>,
                       __gnu_pbds::rb_tree_tag,
                       __gnu_pbds::tree_order_statistics_node_update>;

  static Cell Plus(const Cell& c, const Cell& o) {
    return {c[0] + o[0], c[1] + o[1], c[2] + o[2]};
  }
  static bool IsDiagonal(const Cell& c, const Cell& q) {
    return (c[0] != q[0]) + (c[1] != q[1]) + (c[2] != q[2]) == 2;
  }
  size_t Slot(int use, size_t offset) const {
    return static_cast<size_t>(use) * offsets_.size() + offset;
  }
  // closes the slot from c towards q, if c is in the truss
  void Close(const Cell& c, const Cell& q) {
    const int use = use_order_[lattice_.Index(c)];
    if (use < 0) return;
    const Cell o{q[0] - c[0], q[1] - c[1], q[2] - c[2]};
    const auto it = std::find(offsets_.begin(), offsets_.end(), o);
    open_.erase(Slot(use, it - offsets_.begin()));
  }
  // the edge c-q is decided: no candidate from either end any more
  void Take(const Cell& c, const Cell& q) {
    taken_[Edge(c, q)] = 1;
    Close(c, q);
    Close(q, c);
  }
  // a diagonal c-q was placed: neither diagonal of its face is a candidate
  void BlockFace(const Cell& c, const Cell& q) {
    faces_[Face(c, q)] = 1;
    // the other diagonal joins the face's two other corners: each of them
    // differs from c in exactly one of the two axes c and q differ in
    Cell r = c, t = c;
    bool first = true;
    for (int i = 0; i < 3; ++i) {
      if (c[i] == q[i]) continue;
      (first ? r : t)[i] = q[i];
      first = false;
    }
    Close(r, t);
    Close(t, r);
  }
  size_t Edge(const Cell& c, const Cell& q) const {
    const int a = lattice_.Index(c), b = lattice_.Index(q);
    return static_cast<size_t>(std::min(a, b)) * lattice_.Cells() +
           std::max(a, b);
  }
  size_t Face(const Cell& c, const Cell& q) const {
    const auto [corner, normal] = FaceOf(c, q);
    return static_cast<size_t>(lattice_.Index(corner)) * 3 + normal;
  }

  const GeneratorParams& p_;
  const Lattice& lattice_;
  const std::vector<Cell> offsets_;
  models::Truss truss_;
  std::vector<Cell> used_;      // nodes with linkers, in order of use
  std::vector<char> taken_;     // edges decided, by Edge()
  std::vector<char> faces_;     // faces holding a diagonal, by Face()
  std::vector<int> use_order_;  // node index -> index in used_, or -1
  SlotSet open_;                // the open candidate slots
};

models::Truss GenerateRandom(const GeneratorParams& p) {
  Rng rng(p.seed);
  const Lattice lattice(p, &rng);
  const int n = lattice.n;
  // grow from a random node of the bottom layer
  RandomGrowth growth(p, lattice);
  growth.Use(
      {static_cast<int>(rng.Index(n)), static_cast<int>(rng.Index(n)), 0});
  while (static_cast<int>(growth.truss().members.size()) < p.members) {
    if (growth.CandidateCount() == 0) {
      Fail(
          "members",
          fmt::format("{} is not allowed: only {} members fit on the "
                      "{}x{}x{} lattice for spacing {:g} and jitter {:g}; "
                      "expected fewer members, a larger spacing or less jitter",
                      p.members, growth.truss().members.size(), n, n, n,
                      p.spacing, p.jitter));
    }
    // pick one, with a random radius
    const auto [c, q] = growth.Candidate(rng.Index(growth.CandidateCount()));
    const double radius = rng.Uniform(p.radius_min, p.radius_max);
    growth.TryAdd(c, q, radius);
  }
  return growth.truss();
}

// ------------------------------------------------------------- ladder ----

models::Truss GenerateLadder(const GeneratorParams& p) {
  // rails at x = ±width/2 in the plane y = 0, linkers at the feet and at
  // every rung, the top rung at the top of the rails
  models::Truss truss;
  const double z0 = kGroundClearance + p.linker_half_size;
  const double step = p.height / p.rungs;
  std::vector<models::Linker> left, right;
  for (int k = 0; k <= p.rungs; ++k) {
    const double z = z0 + k * step;
    left.push_back(BoxLinker(fmt::format("nl{}", k),
                             Eigen::Vector3d(-0.5 * p.width, 0, z),
                             p.linker_half_size));
    right.push_back(BoxLinker(fmt::format("nr{}", k),
                              Eigen::Vector3d(0.5 * p.width, 0, z),
                              p.linker_half_size));
  }

  // rungs (thin) from left to right, rails (thick) split at every linker
  for (int k = 1; k <= p.rungs; ++k) {
    truss.members.push_back(
        Between(fmt::format("rung{}", k - 1), left[k], right[k], p.radius_min));
  }
  for (int k = 0; k < p.rungs; ++k) {
    truss.members.push_back(
        Between(fmt::format("left{}", k), left[k], left[k + 1], p.radius_max));
  }
  for (int k = 0; k < p.rungs; ++k) {
    truss.members.push_back(Between(fmt::format("right{}", k), right[k],
                                    right[k + 1], p.radius_max));
  }
  truss.linkers = left;
  truss.linkers.insert(truss.linkers.end(), right.begin(), right.end());
  return truss;
}

// ------------------------------------------------------- scaffold bay ----

// The linkers at the corners of an x_size × y_size rectangle centred over
// the origin, at every level of `lifts` lifts from the feet up: n<c>_<level>,
// level by level. The corners, seen from above, counter-clockwise from
// front-left: 0 (−x, −y), 1 (+x, −y), 2 (+x, +y), 3 (−x, +y), so side c
// runs from corner c to c + 1 (0 front −y, 1 right +x, 2 back +y, 3 left −x).
std::vector<models::Linker> CornerLinkers(const GeneratorParams& p,
                                          double x_size, double y_size) {
  std::vector<models::Linker> linkers;
  const double z0 = kGroundClearance + p.linker_half_size;
  for (int level = 0; level <= p.lifts; ++level) {
    for (int corner = 0; corner < 4; ++corner) {
      const double x = (corner == 0 || corner == 3 ? -0.5 : 0.5) * x_size;
      const double y = (corner <= 1 ? -0.5 : 0.5) * y_size;
      linkers.push_back(
          BoxLinker(fmt::format("n{}_{}", corner, level),
                    Eigen::Vector3d(x, y, z0 + level * p.lift_height),
                    p.linker_half_size));
    }
  }
  return linkers;
}

Eigen::Vector3d BraceDirection(const GeneratorParams& p) {
  return Eigen::Vector3d(p.bay_length, 0, p.lift_height);
}

models::Truss GenerateScaffoldBay(const GeneratorParams& p) {
  // linkers at the four corners of every level (0 = the feet)
  models::Truss truss;
  truss.linkers = CornerLinkers(p, p.bay_length, p.bay_width);
  auto node = [&](int corner, int level) -> const models::Linker& {
    return truss.linkers[level * 4 + corner];
  };

  // standards split at every level, then the ledgers (along the length) and
  // transoms (along the width) at the top of each lift
  for (int lift = 0; lift < p.lifts; ++lift) {
    for (int corner = 0; corner < 4; ++corner) {
      truss.members.push_back(
          Between(fmt::format("standard{}_{}", corner, lift),
                  node(corner, lift), node(corner, lift + 1), p.radius_max));
    }
  }
  for (int lift = 0; lift < p.lifts; ++lift) {
    const int level = lift + 1;
    truss.members.push_back(Between(fmt::format("ledger0_{}", lift),
                                    node(0, level), node(1, level),
                                    p.radius_min));
    truss.members.push_back(Between(fmt::format("ledger1_{}", lift),
                                    node(3, level), node(2, level),
                                    p.radius_min));
    truss.members.push_back(Between(fmt::format("transom0_{}", lift),
                                    node(0, level), node(3, level),
                                    p.radius_min));
    truss.members.push_back(Between(fmt::format("transom1_{}", lift),
                                    node(1, level), node(2, level),
                                    p.radius_min));
  }

  // one diagonal brace across the first lift of the front face
  truss.members.push_back(
      Between("brace", node(0, 0), node(1, 1), p.radius_min));
  return truss;
}

// -------------------------------------------------------------- tower ----

models::Truss GenerateTower(const GeneratorParams& p) {
  // a square of linkers at every level (CornerLinkers: face f is side f)
  models::Truss truss;
  truss.linkers = CornerLinkers(p, p.bay_width, p.bay_width);
  const auto node = [&](int corner, int level) -> models::Linker {
    return truss.linkers[level * 4 + corner % 4];
  };
  // legs split at every level, the four beams of each level above the feet,
  // and a diagonal in every face of every lift
  for (int lift = 0; lift < p.lifts; ++lift) {
    for (int c = 0; c < 4; ++c) {
      truss.members.push_back(Between(fmt::format("leg{}_{}", c, lift),
                                      node(c, lift), node(c, lift + 1),
                                      p.radius_max));
    }
  }
  for (int lift = 0; lift < p.lifts; ++lift) {
    for (int f = 0; f < 4; ++f) {
      truss.members.push_back(Between(fmt::format("beam{}_{}", f, lift),
                                      node(f, lift + 1), node(f + 1, lift + 1),
                                      p.radius_min));
    }
  }
  if (p.bracing == "none") return truss;
  for (int lift = 0; lift < p.lifts; ++lift) {
    // single: from corner f low to corner f + 1 high in face f; alternating
    // reverses that on every other lift
    const bool reversed = p.bracing == "alternating" && lift % 2 == 1;
    for (int f = 0; f < 4; ++f) {
      const int low = reversed ? f + 1 : f, high = reversed ? f : f + 1;
      truss.members.push_back(Between(fmt::format("diag{}_{}", f, lift),
                                      node(low, lift), node(high, lift + 1),
                                      p.radius_min));
    }
  }
  return truss;
}

// ------------------------------------------------------------- girder ----

// the panel points of a girder: x of point i of `n` + 1 over the span
double PanelX(const GeneratorParams& p, double i) {
  return -0.5 * p.span + i * p.span / p.panels;
}

models::Truss GenerateGirder(const GeneratorParams& p) {
  models::Truss truss;
  const double z_foot = kGroundClearance + p.linker_half_size;
  const double z_bottom = z_foot + p.elevation, z_top = z_bottom + p.depth;
  const bool pratt = p.pattern == "pratt";
  const int n = p.panels;
  const auto add = [&](const std::string& id, double x, double z) {
    truss.linkers.push_back(
        BoxLinker(id, Eigen::Vector3d(x, 0, z), p.linker_half_size));
  };
  for (int i = 0; i <= n; ++i)
    add(fmt::format("nb{}", i), PanelX(p, i), z_bottom);
  // Pratt: a top point over every bottom one; Warren: over the panel middles
  const int tops = pratt ? n + 1 : n;
  for (int i = 0; i < tops; ++i) {
    add(fmt::format("nt{}", i), PanelX(p, pratt ? i : i + 0.5), z_top);
  }
  add("nf0", PanelX(p, 0), z_foot);
  add("nf1", PanelX(p, n), z_foot);
  const auto bottom = [&](int i) { return truss.linkers[i]; };
  const auto top = [&](int i) { return truss.linkers[n + 1 + i]; };
  const auto chord = [&](const std::string& id, const models::Linker& a,
                         const models::Linker& b) {
    truss.members.push_back(Between(id, a, b, p.radius_max));
  };
  const auto web = [&](const std::string& id, const models::Linker& a,
                       const models::Linker& b) {
    truss.members.push_back(Between(id, a, b, p.radius_min));
  };
  chord("post0", truss.linkers[n + 1 + tops], bottom(0));
  chord("post1", truss.linkers[n + 2 + tops], bottom(n));
  for (int i = 0; i < n; ++i)
    chord(fmt::format("bottom{}", i), bottom(i), bottom(i + 1));
  for (int i = 0; i + 1 < tops; ++i)
    chord(fmt::format("top{}", i), top(i), top(i + 1));
  for (int i = 0; i < n; ++i) {
    if (pratt) {
      // the diagonals fall from the ends toward midspan
      const bool left = 2 * i + 1 < n;
      web(fmt::format("diag{}", i), left ? top(i) : bottom(i),
          left ? bottom(i + 1) : top(i + 1));
    } else {
      web(fmt::format("diag{}", 2 * i), bottom(i), top(i));
      web(fmt::format("diag{}", 2 * i + 1), top(i), bottom(i + 1));
    }
  }
  if (pratt) {
    for (int i = 0; i <= n; ++i)
      web(fmt::format("vertical{}", i), bottom(i), top(i));
  }
  return truss;
}

}  // namespace

GeneratorError::GeneratorError(std::string param, std::string detail)
    : std::invalid_argument(
          fmt::format("GenerateTruss: {}: {}", param, detail)),
      param_(std::move(param)),
      detail_(std::move(detail)) {}

namespace {

// the length of a member between two box linkers of half size `h` whose
// centres are `d` apart: the centre distance less the parts inside the boxes
double LengthBetweenBoxes(const Eigen::Vector3d& d, double h) {
  const models::Linker box = BoxLinker("", Eigen::Vector3d::Zero(), h);
  return d.norm() - 2 * (box.SurfacePoint(d) - box.position).norm();
}

void ValidateLadder(const GeneratorParams& p) {
  const double h = p.linker_half_size;
  CheckCount("rungs", p.rungs, 1, 50);
  CheckRange("height", p.height, 0.9, 125.0, "metres");
  CheckRange("width", p.width, 0.9, 2.6, "metres");
  CheckImpliedLength("height", p.height, p.height / p.rungs - 2 * h,
                     fmt::format("the rail segments (height / rungs − 2 × "
                                 "linker_half_size, rungs = {})",
                                 p.rungs));
  CheckImpliedLength("width", p.width, p.width - 2 * h,
                     "the rungs (width − 2 × linker_half_size)");
}

void ValidateScaffoldBay(const GeneratorParams& p) {
  const double h = p.linker_half_size;
  CheckCount("lifts", p.lifts, 1, 20);
  CheckRange("bay_length", p.bay_length, 0.8, 2.4, "metres");
  CheckRange("bay_width", p.bay_width, 0.8, 2.4, "metres");
  CheckRange("lift_height", p.lift_height, 0.8, 2.6, "metres");
  CheckImpliedLength("bay_length", p.bay_length, p.bay_length - 2 * h,
                     "the ledgers (bay_length − 2 × linker_half_size)");
  CheckImpliedLength("bay_width", p.bay_width, p.bay_width - 2 * h,
                     "the transoms (bay_width − 2 × linker_half_size)");
  CheckImpliedLength("lift_height", p.lift_height, p.lift_height - 2 * h,
                     "the standards (lift_height − 2 × linker_half_size)");
  CheckImpliedLength("lift_height", p.lift_height,
                     LengthBetweenBoxes(BraceDirection(p), h),
                     fmt::format("the brace (across bay_length {:g} and one "
                                 "lift, minus the linkers)",
                                 p.bay_length));
}

void CheckChoice(const std::string& param, const std::string& value,
                 const std::vector<std::string>& allowed) {
  if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) {
    return;
  }
  Fail(param, fmt::format("'{}' is not allowed; expected one of: {}", value,
                          fmt::join(allowed, ", ")));
}

void ValidateTower(const GeneratorParams& p) {
  const double h = p.linker_half_size;
  CheckCount("lifts", p.lifts, 1, 40);
  CheckRange("bay_width", p.bay_width, 0.8, 2.6, "metres");
  CheckRange("lift_height", p.lift_height, 0.8, 2.6, "metres");
  CheckChoice("bracing", p.bracing, {"none", "single", "alternating"});
  CheckImpliedLength("bay_width", p.bay_width, p.bay_width - 2 * h,
                     "the beams (bay_width − 2 × linker_half_size)");
  CheckImpliedLength("lift_height", p.lift_height, p.lift_height - 2 * h,
                     "the legs (lift_height − 2 × linker_half_size)");
  if (p.bracing == "none") return;
  CheckImpliedLength(
      "lift_height", p.lift_height,
      LengthBetweenBoxes(Eigen::Vector3d(p.bay_width, 0, p.lift_height), h),
      fmt::format("the diagonals (across bay_width {:g} and one lift, minus "
                  "the linkers)",
                  p.bay_width));
}

void ValidateGirder(const GeneratorParams& p) {
  const double h = p.linker_half_size;
  CheckChoice("pattern", p.pattern, {"pratt", "warren"});
  CheckCount("panels", p.panels, 1, 40);
  CheckRange("span", p.span, 0.9, 100.0, "metres");
  CheckRange("depth", p.depth, 0.8, 2.6, "metres");
  CheckRange("elevation", p.elevation, 0.8, 2.6, "metres");
  const double panel = p.span / p.panels;
  const bool pratt = p.pattern == "pratt";
  CheckImpliedLength("span", p.span, panel - 2 * h,
                     fmt::format("the chords (span / panels − 2 × "
                                 "linker_half_size, panels = {})",
                                 p.panels));
  CheckImpliedLength("elevation", p.elevation, p.elevation - 2 * h,
                     "the posts (elevation − 2 × linker_half_size)");
  if (pratt) {
    CheckImpliedLength("depth", p.depth, p.depth - 2 * h,
                       "the verticals (depth − 2 × linker_half_size)");
  }
  const Eigen::Vector3d diagonal(pratt ? panel : 0.5 * panel, 0, p.depth);
  CheckImpliedLength("depth", p.depth, LengthBetweenBoxes(diagonal, h),
                     fmt::format("the diagonals (across {} panel of {:.4g} m "
                                 "and the depth, minus the linkers)",
                                 pratt ? "a" : "half a", panel));
}

}  // namespace

void ValidateGeneratorParams(const GeneratorParams& p,
                             const models::ClimbotParams& robot) {
  CheckChoice("type", p.type,
              {"random", "ladder", "scaffold_bay", "tower", "girder"});

  // radii the gripper can hold, members no thicker than the linker boxes
  const double r_lo = 0.5 * robot.min_pole_diameter;
  const double r_hi = 0.5 * robot.max_pole_diameter;
  CheckRange("radius_min", p.radius_min, r_lo, r_hi,
             "metres, the gripper's range");
  CheckRange("radius_max", p.radius_max, r_lo, r_hi,
             "metres, the gripper's range");
  if (p.radius_max < p.radius_min) {
    Fail("radius_max", fmt::format("{:g} is not allowed; expected a number >= "
                                   "radius_min = {:g} (metres)",
                                   p.radius_max, p.radius_min));
  }
  CheckRange("linker_half_size", p.linker_half_size, 0.02, 0.2, "metres");
  if (p.linker_half_size < p.radius_max) {
    Fail("linker_half_size",
         fmt::format("{:g} is not allowed; expected a number >= radius_max = "
                     "{:g} (metres), so member ends fit on the linker faces",
                     p.linker_half_size, p.radius_max));
  }
  if (p.type == "random") {
    CheckCount("members", p.members, 1, 500);
    CheckRange("spacing", p.spacing, 1.0, 2.4, "metres");
    CheckRange("jitter", p.jitter, 0.0, 0.2, "metres");
  } else if (p.type == "ladder") {
    ValidateLadder(p);
  } else if (p.type == "scaffold_bay") {
    ValidateScaffoldBay(p);
  } else if (p.type == "tower") {
    ValidateTower(p);
  } else {
    ValidateGirder(p);
  }
}

models::Truss GenerateTruss(const GeneratorParams& params,
                            const models::ClimbotParams& robot) {
  ValidateGeneratorParams(params, robot);
  models::Truss truss = params.type == "random"   ? GenerateRandom(params)
                        : params.type == "ladder" ? GenerateLadder(params)
                        : params.type == "scaffold_bay"
                            ? GenerateScaffoldBay(params)
                        : params.type == "tower" ? GenerateTower(params)
                                                 : GenerateGirder(params);
  // the construction guarantees this; a failure is a bug here
  models::ValidateTruss(truss);
  return truss;
}

}  // namespace climb::scenarios
