#include "scenarios/scenario.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <queue>
#include <sstream>
#include <utility>

#include "models/camera.h"
#include "models/check.h"
#include "models/climbot.h"
#include "planner/motion.h"
#include "scenarios/generators.h"
#include "sensors/noise.h"
#include "sensors/scan.h"

#ifndef CLIMB_SCENARIO_DIR
#define CLIMB_SCENARIO_DIR "scenarios"
#endif

namespace climb::scenarios {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// defaults of explicit trusses (metres)
constexpr double kDefaultRadius = 0.025;
constexpr double kDefaultLinkerHalfSize = 0.05;
// a member end closer than this to a linker's bounding sphere is at that
// linker (metres); generated and linker-id ends lie exactly on the surface
constexpr double kAtLinkerTolerance = 0.01;

// ---------------------------------------------------------- messages ----

// a YAML node with the key path that leads to it; `mark` is the node's
// position, or its parent's when the key is missing
struct Item {
  YAML::Node node;
  std::string path;
  YAML::Mark mark;

  bool Given() const { return node.IsDefined(); }
};

// the allowed values of a number, and how to say them: any finite number
// for the options of a stage (its Validate() owns their range), a range only
// for the values no stage checks (goal, truss sizes)
struct Range {
  double lo{-kInf};
  double hi{kInf};
  bool lo_open{false};
  bool hi_open{false};
  std::string unit;

  bool Contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string Describe(bool finite) const {
    std::string s = finite ? "a finite number" : "a number";
    const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
    if (has_lo && has_hi) {
      s += fmt::format(" in {}{:g}, {:g}{}", lo_open ? '(' : '[', lo, hi,
                       hi_open ? ')' : ']');
    } else if (has_lo) {
      s += fmt::format(" {} {:g}", lo_open ? ">" : ">=", lo);
    } else if (has_hi) {
      s += fmt::format(" {} {:g}", hi_open ? "<" : "<=", hi);
    }
    if (!unit.empty()) s += fmt::format(" ({})", unit);
    return s;
  }
};

Range AnyNumber(std::string unit) {
  return Range{-kInf, kInf, false, false, std::move(unit)};
}
Range Positive(std::string unit) {
  return Range{0.0, kInf, true, false, std::move(unit)};
}

// how a value reads in a message: scalars as written, quoted ones in quotes,
// collections in short flow style
std::string Show(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) {
    return node.Tag() == "!" ? fmt::format("'{}'", node.Scalar())
                             : node.Scalar();
  }
  YAML::Emitter out;
  out.SetMapFormat(YAML::Flow);
  out.SetSeqFormat(YAML::Flow);
  out << node;
  std::string s = out.c_str();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string Join(const std::vector<std::string>& words) {
  std::string s;
  for (const std::string& w : words) s += (s.empty() ? "" : ", ") + w;
  return s;
}

std::string MemberIds(const models::Truss& truss) {
  std::vector<std::string> ids;
  for (const models::Member& m : truss.members) ids.push_back(m.id);
  return Join(ids);
}

std::string Vec(const Eigen::Vector3d& v) {
  return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", v.x(), v.y(), v.z());
}

// ------------------------------------------------------------ reader ----

// typed, checked access to the YAML tree; every failure throws a
// ScenarioError that starts with "file:line:column: key.path: "
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& path,
                         const std::string& message) const {
    const int line = mark.is_null() ? 1 : mark.line + 1;
    const int column = mark.is_null() ? 1 : mark.column + 1;
    throw ScenarioError(fmt::format("{}:{}:{}: {}: {}", source_, line, column,
                                    path.empty() ? "scenario" : path, message));
  }
  [[noreturn]] void Fail(const Item& item, const std::string& message) const {
    Fail(item.mark, item.path, message);
  }

  // YAML::Node assignment rebinds the referenced node in the tree, so items
  // are only ever constructed, never assigned
  Item Child(const Item& map, const std::string& key) const {
    const std::string path = map.path.empty() ? key : map.path + "." + key;
    if (!map.Given() || !map.node.IsMap()) {
      return Item{YAML::Node(YAML::NodeType::Undefined), path, map.mark};
    }
    const YAML::Node& parent = map.node;
    const YAML::Node child = parent[key];
    if (!child.IsDefined()) {
      return Item{YAML::Node(YAML::NodeType::Undefined), path, map.mark};
    }
    return Item{child, path, child.Mark().is_null() ? map.mark : child.Mark()};
  }

  Item Element(const Item& seq, size_t i) const {
    const YAML::Node& parent = seq.node;
    const YAML::Node element = parent[i];
    return Item{element, fmt::format("{}[{}]", seq.path, i),
                element.Mark().is_null() ? seq.mark : element.Mark()};
  }

  // a mapping whose keys are all in `allowed` (and none twice); a missing
  // item counts as an empty mapping
  void CheckMap(const Item& item, const std::vector<std::string>& allowed,
                const std::string& note = "") const {
    if (!item.Given()) return;
    if (!item.node.IsMap()) {
      Fail(item,
           fmt::format("{} is not allowed; expected a mapping with keys {}",
                       Show(item.node), Join(allowed)));
    }
    std::map<std::string, int> seen;
    for (auto it = item.node.begin(); it != item.node.end(); ++it) {
      const YAML::Node key = it->first;
      const std::string name = key.IsScalar() ? key.Scalar() : Show(key);
      const std::string path =
          item.path.empty() ? name : item.path + "." + name;
      if (!key.IsScalar() ||
          std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        Fail(key.Mark(), path,
             fmt::format("unknown key{}; allowed keys: {}", note,
                         Join(allowed)));
      }
      if (seen.count(name)) {
        Fail(key.Mark(), path,
             fmt::format("duplicate key (first given on line {})", seen[name]));
      }
      seen[name] = key.Mark().line + 1;
    }
  }

  void CheckSequence(const Item& item, const std::string& expected) const {
    if (!item.node.IsSequence()) {
      Fail(item, fmt::format("{} is not allowed; expected {}", Show(item.node),
                             expected));
    }
  }

  double Number(const Item& item, const Range& range) const {
    if (!item.node.IsScalar()) {
      Fail(item, fmt::format("{} is not a number; expected {}", Show(item.node),
                             range.Describe(false)));
    }
    double v = 0.0;
    if (item.node.Tag() == "!" ||
        !YAML::convert<double>::decode(item.node, v)) {
      Fail(item, fmt::format("{} is not a number; expected {}", Show(item.node),
                             range.Describe(false)));
    }
    if (!std::isfinite(v)) {
      Fail(item, fmt::format("{} is not allowed; expected {}", Show(item.node),
                             range.Describe(true)));
    }
    if (!range.Contains(v)) {
      Fail(item, fmt::format("{} is not allowed; expected {}", Show(item.node),
                             range.Describe(false)));
    }
    return v;
  }
  double Number(const Item& item, const Range& range, double fallback) const {
    return item.Given() ? Number(item, range) : fallback;
  }

  // decimal integers only, so 2.5 or 1e3 are not silently truncated
  long long Integer(const Item& item, long long lo, long long hi,
                    const std::string& unit = "") const {
    // the full range of long long means any integer (checked elsewhere)
    const bool any = lo == std::numeric_limits<long long>::min() &&
                     hi == std::numeric_limits<long long>::max();
    const std::string expected =
        (any ? std::string("an integer")
             : fmt::format("an integer in [{}, {}]", lo, hi)) +
        (unit.empty() ? "" : fmt::format(" ({})", unit));
    const std::string text = item.node.IsScalar() ? item.node.Scalar() : "";
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(text.c_str(), &end, 10);
    if (!item.node.IsScalar() || item.node.Tag() == "!" || text.empty() ||
        std::isspace(static_cast<unsigned char>(text[0])) || *end != '\0') {
      Fail(item, fmt::format("{} is not an integer; expected {}",
                             Show(item.node), expected));
    }
    if (errno == ERANGE || v < lo || v > hi) {
      Fail(item, fmt::format("{} is not allowed; expected {}", Show(item.node),
                             expected));
    }
    return v;
  }
  // any int; the stage's Validate() checks the range
  int Int(const Item& item, int fallback, const std::string& unit = "") const {
    if (!item.Given()) return fallback;
    const long long v = Integer(item, std::numeric_limits<long long>::min(),
                                std::numeric_limits<long long>::max(), unit);
    if (v < std::numeric_limits<int>::min() ||
        v > std::numeric_limits<int>::max()) {
      Fail(item,
           fmt::format("{} is not allowed; expected an integer in [{}, {}]",
                       Show(item.node), std::numeric_limits<int>::min(),
                       std::numeric_limits<int>::max()));
    }
    return static_cast<int>(v);
  }

  std::uint64_t Seed(const Item& item, std::uint64_t fallback) const {
    if (!item.Given()) return fallback;
    const std::string text = item.node.IsScalar() ? item.node.Scalar() : "";
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (!item.node.IsScalar() || item.node.Tag() == "!" || text.empty() ||
        !std::isdigit(static_cast<unsigned char>(text[0])) || *end != '\0' ||
        errno == ERANGE) {
      Fail(item, fmt::format("{} is not allowed; expected a non-negative "
                             "integer below 2^64",
                             Show(item.node)));
    }
    return v;
  }

  bool Bool(const Item& item, bool fallback) const {
    if (!item.Given()) return fallback;
    bool v = false;
    if (!item.node.IsScalar() || item.node.Tag() == "!" ||
        !YAML::convert<bool>::decode(item.node, v)) {
      Fail(item, fmt::format("{} is not allowed; expected true or false",
                             Show(item.node)));
    }
    return v;
  }

  std::string String(const Item& item, const std::string& what) const {
    if (!item.node.IsScalar() || item.node.Scalar().empty()) {
      Fail(item, fmt::format("{} is not allowed; expected {}", Show(item.node),
                             what));
    }
    return item.node.Scalar();
  }
  std::string String(const Item& item, const std::string& what,
                     const std::string& fallback) const {
    return item.Given() ? String(item, what) : fallback;
  }

  std::string Choice(const Item& item, const std::vector<std::string>& options,
                     const std::string& fallback) const {
    if (!item.Given()) return fallback;
    const std::string expected = options.size() == 1
                                     ? fmt::format("'{}'", options[0])
                                     : fmt::format("one of: {}", Join(options));
    const std::string v = String(item, expected);
    if (std::find(options.begin(), options.end(), v) == options.end()) {
      Fail(item, fmt::format("'{}' is not allowed; expected {}", v, expected));
    }
    return v;
  }

  Eigen::Vector3d Vector3(const Item& item, const std::string& unit) const {
    if (!item.node.IsSequence() || item.node.size() != 3) {
      Fail(item, fmt::format("{} is not allowed; expected [x, y, z] (three "
                             "finite numbers, {})",
                             Show(item.node), unit));
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i)
      v[i] = Number(Element(item, i), AnyNumber(unit));
    return v;
  }
  Eigen::Vector3d Vector3(const Item& item, const std::string& unit,
                          const Eigen::Vector3d& fallback) const {
    return item.Given() ? Vector3(item, unit) : fallback;
  }

  [[noreturn]] void Missing(const Item& item,
                            const std::string& expected) const {
    Fail(item, fmt::format("missing; expected {}", expected));
  }

  // Runs a stage's check of the values read from `item` (its Validate()):
  // the stage owns the allowed ranges, this points at the line. A
  // models::FieldError points at the key of its field; any other
  // std::invalid_argument at `item`.
  template <typename Check>
  void Validate(const Item& item, const Check& check) const {
    try {
      check();
    } catch (const models::FieldError& e) {
      FailField(item, e);
    } catch (const std::invalid_argument& e) {
      Fail(item, e.what());
    }
  }

 private:
  // the item at a dotted path of keys below `item` ("drift.rotation_per_metre")
  Item Descendant(const Item& item, const std::string& path) const {
    const size_t dot = path.find('.');
    const Item child = Child(item, path.substr(0, dot));
    return dot == std::string::npos ? child
                                    : Descendant(child, path.substr(dot + 1));
  }

  // the value as written when its key is given; otherwise the default broke
  // a rule (with another value that was given), and the message says so
  [[noreturn]] void FailField(const Item& item,
                              const models::FieldError& e) const {
    const Item key = Descendant(item, e.field());
    if (key.Given()) {
      Fail(key, fmt::format("{} is not allowed; expected {}", Show(key.node),
                            e.rule()));
    }
    Fail(key, fmt::format("{} is not allowed; expected {} (not given, so this "
                          "is the default)",
                          e.value(), e.rule()));
  }

  std::string source_;
};

// ------------------------------------------------------------- truss ----

struct ParsedTruss {
  models::Truss truss;
  bool generated{false};
  GeneratorParams generator;
};

// members and linkers as written, ends resolved onto linker surfaces
// Every member and linker id read so far, with where it was given: a
// second use of an id fails at its key.
class IdRegistry {
 public:
  explicit IdRegistry(const Reader& r) : r_(r) {}
  void Claim(const Item& id_item, const std::string& id) {
    const auto [it, fresh] = ids_.emplace(id, id_item);
    if (!fresh) {
      r_.Fail(id_item,
              fmt::format("'{}' is not allowed; the id is already used "
                          "by {} (line {}); every member and linker "
                          "needs its own id",
                          id, it->second.path, it->second.mark.line + 1));
    }
  }

 private:
  const Reader& r_;
  std::map<std::string, Item> ids_;
};

// a linker's size: three half-extents of a box, or [radius] of a sphere
Eigen::Vector3d ReadLinkerSize(const Reader& r, const Item& size,
                               models::LinkerShape shape) {
  if (!size.Given()) return Eigen::Vector3d::Constant(kDefaultLinkerHalfSize);
  Eigen::Vector3d half = Eigen::Vector3d::Constant(kDefaultLinkerHalfSize);
  const size_t n = shape == models::LinkerShape::kBox ? 3 : 1;
  const std::string expected =
      n == 3 ? "[hx, hy, hz], three half-extents > 0 (metres) for a box"
             : "[r], one radius > 0 (metres) for a sphere";
  if (!size.node.IsSequence() || size.node.size() != n) {
    r.Fail(size, fmt::format("{} is not allowed; expected {}", Show(size.node),
                             expected));
  }
  for (size_t k = 0; k < n; ++k) {
    half[k] = r.Number(r.Element(size, k), Positive("metres"));
  }
  if (n == 1) half = Eigen::Vector3d::Constant(half.x());
  return half;
}

// linker i of truss.linkers: a box (half-extents) or a sphere ([radius])
models::Linker ReadLinker(const Reader& r, const Item& li, size_t i,
                          IdRegistry* ids) {
  r.CheckMap(li, {"id", "position", "shape", "size"});
  models::Linker l;
  const Item id = r.Child(li, "id");
  l.id = r.String(id, "a linker id (a string)", fmt::format("l{}", i));
  ids->Claim(id.Given() ? id : li, l.id);
  const Item position = r.Child(li, "position");
  if (!position.Given())
    r.Missing(position, "[x, y, z] (metres), the linker centre");
  l.position = r.Vector3(position, "metres");
  l.shape = r.Choice(r.Child(li, "shape"), {"box", "sphere"}, "box") == "sphere"
                ? models::LinkerShape::kSphere
                : models::LinkerShape::kBox;
  l.size = ReadLinkerSize(r, r.Child(li, "size"), l.shape);
  return l;
}

// a member's end: a point, or the linker it starts on (its index, else -1)
std::pair<Eigen::Vector3d, int> ReadMemberEnd(const Reader& r, const Item& mi,
                                              const std::string& key,
                                              const models::Truss& truss) {
  const Item end = r.Child(mi, key);
  const std::string expected = "[x, y, z] (metres) or the id of a linker";
  if (!end.Given()) r.Missing(end, expected);
  if (end.node.IsSequence()) return {r.Vector3(end, "metres"), -1};
  if (end.node.IsScalar()) {
    for (size_t k = 0; k < truss.linkers.size(); ++k) {
      if (truss.linkers[k].id == end.node.Scalar()) {
        return {truss.linkers[k].position, static_cast<int>(k)};
      }
    }
  }
  std::vector<std::string> names;
  for (const models::Linker& l : truss.linkers) names.push_back(l.id);
  r.Fail(end, fmt::format("{} is not allowed; expected {} (linkers: {})",
                          Show(end.node), expected,
                          names.empty() ? "none" : Join(names)));
}

// member i of truss.members; an end on a linker starts at its surface
models::Member ReadMember(const Reader& r, const Item& mi, size_t i,
                          const models::Truss& truss, IdRegistry* ids) {
  r.CheckMap(mi, {"id", "a", "b", "radius"});
  models::Member m;
  const Item id = r.Child(mi, "id");
  m.id = r.String(id, "a member id (a string)", fmt::format("m{}", i));
  ids->Claim(id.Given() ? id : mi, m.id);
  m.radius =
      r.Number(r.Child(mi, "radius"), Positive("metres"), kDefaultRadius);
  const auto [p_a, la] = ReadMemberEnd(r, mi, "a", truss);
  const auto [p_b, lb] = ReadMemberEnd(r, mi, "b", truss);
  if (la >= 0 && la == lb) {
    r.Fail(r.Child(mi, "b"),
           fmt::format("'{}' is not allowed; a and b name the same "
                       "linker, which gives a zero-length member",
                       truss.linkers[lb].id));
  }
  const Eigen::Vector3d d = p_b - p_a;
  m.a = la >= 0 && d.norm() > 0 ? truss.linkers[la].SurfacePoint(d) : p_a;
  m.b = lb >= 0 && d.norm() > 0 ? truss.linkers[lb].SurfacePoint(-d) : p_b;

  // linkers that overlap, or ends that coincide, leave no member
  if ((m.b - m.a).dot(d) <= 0.0 || m.Length() < 1e-3) {
    r.Fail(mi, fmt::format("zero length: a = {} and b = {} are {:.6g} m apart; "
                           "expected a member at least 0.001 m long (check "
                           "its ends and the linker sizes)",
                           Vec(m.a), Vec(m.b),
                           (m.b - m.a).dot(d) <= 0.0 ? 0.0 : m.Length()));
  }
  return m;
}

// The pairwise rules of ValidateTruss; the shortest failing prefix names
// the member that broke them (or the linkers, with no member yet).
void CheckTrussRules(const Reader& r, const Item& item, const Item& linkers,
                     const models::Truss& truss,
                     const std::vector<Item>& member_items) {
  try {
    models::ValidateTruss(truss);
  } catch (const models::TrussError& error) {
    models::Truss prefix = truss;
    for (size_t n = 0; n <= truss.members.size(); ++n) {
      prefix.members.assign(truss.members.begin(), truss.members.begin() + n);
      try {
        models::ValidateTruss(prefix);
      } catch (const models::TrussError& e) {
        if (n == 0) r.Fail(linkers.Given() ? linkers : item, e.what());
        r.Fail(member_items[n - 1], e.what());
      }
    }
    r.Fail(item, error.what());
  }
}

models::Truss ReadExplicitTruss(const Reader& r, const Item& item) {
  models::Truss truss;
  truss.ground_height =
      r.Number(r.Child(item, "ground"), AnyNumber("metres"), 0.0);
  IdRegistry ids(r);
  const Item linkers = r.Child(item, "linkers");
  if (linkers.Given()) {
    r.CheckSequence(linkers, "a list of linkers {id, position, shape, size}");
    for (size_t i = 0; i < linkers.node.size(); ++i)
      truss.linkers.push_back(ReadLinker(r, r.Element(linkers, i), i, &ids));
  }
  const Item members = r.Child(item, "members");
  r.CheckSequence(members, "a list of members {id, a, b, radius}");
  if (members.node.size() == 0) {
    r.Fail(members, "[] is not allowed; expected at least one member");
  }
  std::vector<Item> member_items;
  for (size_t i = 0; i < members.node.size(); ++i) {
    member_items.push_back(r.Element(members, i));
    truss.members.push_back(ReadMember(r, member_items.back(), i, truss, &ids));
  }
  CheckTrussRules(r, item, linkers, truss, member_items);
  return truss;
}

// truss.generator: the keys every type takes, and those of each type
const std::vector<std::string>& GeneratorKeys(const std::string& type) {
  static const std::map<std::string, std::vector<std::string>> keys = {
      {"random",
       {"type", "seed", "radius_min", "radius_max", "linker_half_size",
        "members", "spacing", "jitter"}},
      {"ladder",
       {"type", "seed", "radius_min", "radius_max", "linker_half_size",
        "height", "width", "rungs"}},
      {"scaffold_bay",
       {"type", "seed", "radius_min", "radius_max", "linker_half_size",
        "bay_length", "bay_width", "lift_height", "lifts"}},
      {"tower",
       {"type", "seed", "radius_min", "radius_max", "linker_half_size",
        "bay_width", "lift_height", "lifts", "bracing"}},
      {"girder",
       {"type", "seed", "radius_min", "radius_max", "linker_half_size",
        "pattern", "span", "depth", "panels", "elevation"}},
  };
  return keys.at(type);
}

ParsedTruss ReadGeneratedTruss(const Reader& r, const Item& item,
                               std::uint64_t scenario_seed) {
  ParsedTruss parsed;
  parsed.generated = true;
  GeneratorParams& p = parsed.generator;
  const Item gen = r.Child(item, "generator");
  if (!gen.node.IsMap()) {
    r.Fail(gen, fmt::format("{} is not allowed; expected a mapping with keys "
                            "type, seed and the parameters of that type",
                            Show(gen.node)));
  }
  p.type =
      r.Choice(r.Child(gen, "type"),
               {"random", "ladder", "scaffold_bay", "tower", "girder"}, p.type);
  r.CheckMap(gen, GeneratorKeys(p.type),
             fmt::format(" for generator type '{}'", p.type));

  // numbers as written; ValidateGeneratorParams checks the ranges
  const Range metres = AnyNumber("metres");
  p.seed = r.Seed(r.Child(gen, "seed"), scenario_seed);
  p.radius_min = r.Number(r.Child(gen, "radius_min"), metres, p.radius_min);
  p.radius_max = r.Number(r.Child(gen, "radius_max"), metres, p.radius_max);
  p.linker_half_size =
      r.Number(r.Child(gen, "linker_half_size"), metres, p.linker_half_size);
  p.members = r.Int(r.Child(gen, "members"), p.members);
  p.spacing = r.Number(r.Child(gen, "spacing"), metres, p.spacing);
  p.jitter = r.Number(r.Child(gen, "jitter"), metres, p.jitter);
  p.height = r.Number(r.Child(gen, "height"), metres, p.height);
  p.width = r.Number(r.Child(gen, "width"), metres, p.width);
  p.rungs = r.Int(r.Child(gen, "rungs"), p.rungs);
  p.bay_length = r.Number(r.Child(gen, "bay_length"), metres, p.bay_length);
  p.bay_width = r.Number(r.Child(gen, "bay_width"), metres, p.bay_width);
  p.lift_height = r.Number(r.Child(gen, "lift_height"), metres, p.lift_height);
  p.lifts = r.Int(r.Child(gen, "lifts"), p.lifts);
  // strings as written; ValidateGeneratorParams names the allowed ones
  p.bracing = r.String(r.Child(gen, "bracing"), "a string", p.bracing);
  p.pattern = r.String(r.Child(gen, "pattern"), "a string", p.pattern);
  p.span = r.Number(r.Child(gen, "span"), metres, p.span);
  p.depth = r.Number(r.Child(gen, "depth"), metres, p.depth);
  p.panels = r.Int(r.Child(gen, "panels"), p.panels);
  p.elevation = r.Number(r.Child(gen, "elevation"), metres, p.elevation);

  // a bad parameter points at its own key (or the generator when defaulted)
  try {
    parsed.truss = GenerateTruss(p);
  } catch (const GeneratorError& e) {
    const Item key = r.Child(gen, e.param());
    if (key.Given()) r.Fail(key, e.detail());
    r.Fail(gen.mark, key.path,
           fmt::format("{} (not given, so this is the default)", e.detail()));
  } catch (const models::TrussError& e) {
    r.Fail(gen, fmt::format("the generated truss is invalid (a bug in the "
                            "generator): {}",
                            e.what()));
  }

  // the generators build on z = 0; move the truss onto the ground
  const double ground =
      r.Number(r.Child(item, "ground"), AnyNumber("metres"), 0.0);
  const Eigen::Vector3d up(0, 0, ground);
  for (models::Member& m : parsed.truss.members) {
    m.a += up;
    m.b += up;
  }
  for (models::Linker& l : parsed.truss.linkers) l.position += up;
  parsed.truss.ground_height = ground;
  return parsed;
}

ParsedTruss ReadTruss(const Reader& r, const Item& root, std::uint64_t seed) {
  const Item item = r.Child(root, "truss");
  if (!item.Given()) {
    r.Missing(item, "a mapping with members (and linkers) or a generator");
  }
  r.CheckMap(item, {"ground", "linkers", "members", "generator"});
  const Item generator = r.Child(item, "generator");
  if (generator.Given()) {
    for (const char* key : {"members", "linkers"}) {
      const Item other = r.Child(item, key);
      if (other.Given()) {
        r.Fail(generator, fmt::format("not allowed together with {}; give "
                                      "either explicit members (and linkers) "
                                      "or a generator",
                                      other.path));
      }
    }
    return ReadGeneratedTruss(r, item, seed);
  }
  if (!r.Child(item, "members").Given()) {
    r.Missing(r.Child(item, "members"),
              "a list of members {id, a, b, radius}, or truss.generator");
  }
  ParsedTruss parsed;
  parsed.truss = ReadExplicitTruss(r, item);
  return parsed;
}

// ------------------------------------------------------ robot, goal ----

const models::Member& ReadMemberId(const Reader& r, const Item& item,
                                   const models::Truss& truss) {
  const std::string id = r.String(item, "a member id");
  const auto index = truss.FindMember(id);
  if (!index) {
    r.Fail(item, fmt::format("'{}' does not exist; expected one of the truss "
                             "members: {}",
                             id, MemberIds(truss)));
  }
  return truss.members[*index];
}

// The first clear start on a generated truss: members in order, at the
// middle of each, angles from the upward one (0) outward in steps of π/6, the
// straight robot (a 1.27 m segment along the grasp frame's z, from 0.07 m
// above the axis: the gripper housing) at least `clearance` beyond every
// other member's surface, every linker's bounding sphere and the ground.
// Members outside the gripper's diameter range are skipped. nullopt when no
// member has a clear start.
std::optional<models::RobotPlacement> ClearStart(const models::Truss& truss,
                                                 double clearance = 0.08) {
  const models::ClimbotParams params;
  const double length = params.StraightLength();
  for (const models::Member& m : truss.members) {
    const double diameter = 2 * m.radius;
    if (diameter < params.min_pole_diameter ||
        diameter > params.max_pole_diameter)
      continue;
    for (int k = 0; k < 12; ++k) {
      // 0, π/6, −π/6, 2π/6, −2π/6, ..., π
      const int step = (k + 1) / 2;
      const double angle = (k % 2 == 1 ? 1 : -1) * step * M_PI / 6;
      const double s = 0.5 * m.Length();
      const Eigen::Isometry3d X = models::GraspFrame(m, s, angle);
      const Eigen::Vector3d z = X.linear().col(2);
      const Eigen::Vector3d p0 = X.translation() + 0.07 * z;
      const Eigen::Vector3d p1 = X.translation() + length * z;
      bool clear = std::min(p0.z(), p1.z()) - truss.ground_height > clearance;
      for (const models::Member& o : truss.members) {
        if (!clear) break;
        if (&o == &m) continue;
        clear =
            models::SegmentDistance(p0, p1, o.a, o.b) > o.radius + clearance;
      }
      for (const models::Linker& l : truss.linkers) {
        if (!clear) break;
        clear = models::SegmentDistance(p0, p1, l.position, l.position) >
                l.BoundingRadius() + clearance;
      }
      if (clear) {
        models::RobotPlacement p;
        p.member = m.id;
        p.s = s;
        p.angle = angle;
        return p;
      }
    }
  }
  return std::nullopt;
}

models::RobotPlacement ReadStart(const Reader& r, const Item& root,
                                 const ParsedTruss& parsed) {
  const Item robot = r.Child(root, "robot");
  r.CheckMap(robot, {"start", "camera"});
  const Item start = r.Child(robot, "start");
  r.CheckMap(start, {"member", "s", "angle", "gripper"});

  // the member: required for explicit trusses
  const models::Truss& truss = parsed.truss;
  const Item member = r.Child(start, "member");
  if (!member.Given() && !parsed.generated) {
    r.Missing(member, fmt::format("the id of the member the robot starts on "
                                  "(one of: {})",
                                  MemberIds(truss)));
  }
  // a generated truss without a start member starts at the first clear one
  std::optional<models::RobotPlacement> clear;
  if (!member.Given()) {
    clear = ClearStart(truss);
    if (!clear) {
      r.Fail(start,
             "no member of the generated truss has a clear start for the "
             "straight robot; give robot.start.member (and angle)");
    }
  }
  const models::Member& m = member.Given() ? ReadMemberId(r, member, truss)
                                           : truss.MemberById(clear->member);

  models::RobotPlacement placement;
  placement.member = m.id;
  placement.s =
      r.Number(r.Child(start, "s"),
               AnyNumber(fmt::format("metres from end a of '{}'", m.id)),
               0.5 * m.Length());
  placement.angle = r.Number(r.Child(start, "angle"), AnyNumber("radians"),
                             clear ? clear->angle : 0.0);
  placement.gripper = r.Int(r.Child(start, "gripper"), 1);

  // the simulator owns the ranges (s on the member, gripper 1 or 2)
  r.Validate(start, [&] {
    sim::PlacementPose(truss, placement, models::ClimbotParams{});
  });
  return placement;
}

// for every member, the linkers its ends are at
std::vector<std::vector<size_t>> LinkersOfMembers(const models::Truss& truss) {
  std::vector<std::vector<size_t>> at(truss.members.size());
  for (size_t i = 0; i < truss.members.size(); ++i) {
    for (size_t k = 0; k < truss.linkers.size(); ++k) {
      const models::Linker& l = truss.linkers[k];
      const double reach = l.BoundingRadius() + kAtLinkerTolerance;
      if ((truss.members[i].a - l.position).norm() <= reach ||
          (truss.members[i].b - l.position).norm() <= reach) {
        at[i].push_back(k);
      }
    }
  }
  return at;
}

// the midpoint of the member most transfers away from the start member
// (hops between members that share a linker), ties to the farthest one
Eigen::Vector3d FarthestMemberMidpoint(const models::Truss& truss,
                                       const models::RobotPlacement& start) {
  const auto at = LinkersOfMembers(truss);
  const size_t first = *truss.FindMember(start.member);
  std::vector<int> hops(truss.members.size(), -1);
  hops[first] = 0;
  std::queue<size_t> open;
  open.push(first);
  while (!open.empty()) {
    const size_t i = open.front();
    open.pop();
    for (size_t j = 0; j < truss.members.size(); ++j) {
      if (hops[j] >= 0) continue;
      const bool shared =
          std::any_of(at[i].begin(), at[i].end(), [&](size_t k) {
            return std::find(at[j].begin(), at[j].end(), k) != at[j].end();
          });
      if (!shared) continue;
      hops[j] = hops[i] + 1;
      open.push(j);
    }
  }
  const Eigen::Vector3d p_start = truss.members[first].PointAt(start.s);
  size_t best = first;
  double best_distance = -1.0;
  for (size_t j = 0; j < truss.members.size(); ++j) {
    const models::Member& m = truss.members[j];
    const double distance = (0.5 * (m.a + m.b) - p_start).norm();
    if (hops[j] > hops[best] ||
        (hops[j] == hops[best] && distance > best_distance)) {
      best = j;
      best_distance = distance;
    }
  }
  const models::Member& m = truss.members[best];
  return 0.5 * (m.a + m.b);
}

Goal ReadGoal(const Reader& r, const Item& root, const ParsedTruss& parsed,
              const models::RobotPlacement& start) {
  const Item item = r.Child(root, "goal");
  r.CheckMap(item, {"point", "member", "s", "tolerance"});
  const Item point = r.Child(item, "point");
  const Item member = r.Child(item, "member");
  const Item s = r.Child(item, "s");
  const std::string expected =
      "goal.point [x, y, z] or goal.member (and goal.s); an explicit truss "
      "needs a goal";
  Goal goal;
  if (point.Given() && member.Given()) {
    r.Fail(member,
           "not allowed together with goal.point; give either a point "
           "or a member (and s)");
  }
  if (s.Given() && !member.Given()) {
    r.Fail(s, "only allowed with goal.member (metres along that member)");
  }
  if (point.Given()) {
    goal.point = r.Vector3(point, "metres");
  } else if (member.Given()) {
    const models::Member& m = ReadMemberId(r, member, parsed.truss);
    const double along =
        r.Number(s,
                 Range{0.0, m.Length(), false, false,
                       fmt::format("metres from end a of '{}'", m.id)},
                 0.5 * m.Length());
    goal.point = m.PointAt(along);
  } else if (parsed.generated) {
    goal.point = FarthestMemberMidpoint(parsed.truss, start);
  } else {
    r.Missing(item.Given() ? point : item, expected);
  }
  goal.tolerance =
      r.Number(r.Child(item, "tolerance"), Positive("metres"), goal.tolerance);
  return goal;
}

// ------------------------------------------------------------ sensor ----

// the centre of the truss's axis-aligned bounding box (members and linkers)
Eigen::Vector3d BoundsCentre(const models::Truss& truss) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf), hi = -lo;
  for (const models::Member& m : truss.members) {
    lo = lo.cwiseMin(m.a).cwiseMin(m.b);
    hi = hi.cwiseMax(m.a).cwiseMax(m.b);
  }
  for (const models::Linker& l : truss.linkers) {
    lo = lo.cwiseMin(l.position - l.size);
    hi = hi.cwiseMax(l.position + l.size);
  }
  return 0.5 * (lo + hi);
}

CameraParams ReadCamera(const Reader& r, const Item& item,
                        const CameraParams& defaults = {}) {
  r.CheckMap(item, {"width", "height", "fovy", "min_range", "max_range"});
  // numbers as written; sensors::ValidateCamera checks the ranges
  CameraParams c = defaults;
  c.width = r.Int(r.Child(item, "width"), c.width, "pixels");
  c.height = r.Int(r.Child(item, "height"), c.height, "pixels");
  c.fovy = r.Number(r.Child(item, "fovy"), AnyNumber("radians"), c.fovy);
  c.min_range =
      r.Number(r.Child(item, "min_range"), AnyNumber("metres"), c.min_range);
  c.max_range =
      r.Number(r.Child(item, "max_range"), AnyNumber("metres"), c.max_range);
  r.Validate(item, [&] { sensors::ValidateCamera(c); });
  return c;
}

SensorTrajectory ReadTrajectory(const Reader& r, const Item& item,
                                const models::Truss& truss) {
  r.CheckMap(item, {"type", "target", "radius", "height", "arc_start", "arc",
                    "frames", "poses", "gripper"});
  SensorTrajectory t;
  t.type = r.Choice(r.Child(item, "type"), {"orbit", "poses", "eye_in_hand"},
                    t.type);
  t.target = r.Vector3(r.Child(item, "target"), "metres", BoundsCentre(truss));
  // numbers as written; sensors::ValidateTrajectory checks the ranges
  t.radius = r.Number(r.Child(item, "radius"), AnyNumber("metres"), t.radius);
  t.height = r.Number(r.Child(item, "height"), AnyNumber("metres"), t.height);
  t.arc_start =
      r.Number(r.Child(item, "arc_start"), AnyNumber("radians"), t.arc_start);
  t.arc = r.Number(r.Child(item, "arc"), AnyNumber("radians"), t.arc);
  const Item frames = r.Child(item, "frames");
  t.frames = r.Int(frames, t.frames);
  t.gripper = r.Int(r.Child(item, "gripper"), t.gripper);

  // explicit poses: only for type poses, and then required
  const Item poses = r.Child(item, "poses");
  if (poses.Given() && t.type != "poses") {
    r.Fail(poses, fmt::format("only allowed with trajectory type 'poses' (the "
                              "type is '{}')",
                              t.type));
  }
  if (t.type == "poses") {
    const std::string expected =
        "a non-empty list of camera poses {position: [x, y, z], look_at: [x, "
        "y, z]}";
    if (!poses.Given()) r.Missing(poses, expected);
    r.CheckSequence(poses, expected);
    if (poses.node.size() == 0)
      r.Fail(poses, "[] is not allowed; expected " + expected);
    for (size_t i = 0; i < poses.node.size(); ++i) {
      const Item pose = r.Element(poses, i);
      if (!pose.node.IsMap()) {
        r.Fail(pose, fmt::format("{} is not allowed; expected a mapping with "
                                 "keys position, look_at",
                                 Show(pose.node)));
      }
      r.CheckMap(pose, {"position", "look_at"});
      const Item position = r.Child(pose, "position");
      const Item look_at = r.Child(pose, "look_at");
      if (!position.Given())
        r.Missing(position, "[x, y, z] (metres), the camera centre");
      if (!look_at.Given())
        r.Missing(look_at, "[x, y, z] (metres), a point the camera looks at");
      const Eigen::Vector3d p_WC = r.Vector3(position, "metres");
      const Eigen::Vector3d p_WT = r.Vector3(look_at, "metres");
      if ((p_WT - p_WC).norm() < 1e-6) {
        r.Fail(look_at, fmt::format("{} is not allowed; expected a point away "
                                    "from the camera position",
                                    Vec(p_WT)));
      }
      t.poses.push_back(models::LookAtOptical(p_WC, p_WT));
    }
    const int n = static_cast<int>(t.poses.size());
    if (frames.Given() && t.frames != n) {
      r.Fail(frames, fmt::format("{} is not allowed; expected {}, the number "
                                 "of poses (or leave frames out)",
                                 t.frames, n));
    }
    t.frames = n;
  }
  r.Validate(item, [&] { sensors::ValidateTrajectory(t); });
  return t;
}

NoiseParams ReadNoise(const Reader& r, const Item& item,
                      const NoiseParams& defaults = {}) {
  const std::vector<std::string> keys = {
      "model",         "axial_c0",           "axial_c1",
      "axial_c2",      "axial_c3",           "lateral_sigma_px",
      "grazing_angle", "drop_flying_pixels", "flying_pixel_threshold",
      "dropout",       "stereo_baseline",    "stereo_subpixel"};
  NoiseParams n = defaults;
  if (!item.Given()) return n;
  if (item.node.IsScalar() && item.node.Scalar() == "none") {
    n.enabled = false;
    return n;
  }
  if (!item.node.IsMap()) {
    r.Fail(item, fmt::format("{} is not allowed; expected none or a mapping "
                             "with keys {}",
                             Show(item.node), Join(keys)));
  }
  r.CheckMap(item, keys);
  // numbers as written; sensors::ValidateNoise checks the ranges
  n.model = r.Choice(r.Child(item, "model"), {"kinect2", "stereo"}, n.model);
  n.axial_c0 = r.Number(r.Child(item, "axial_c0"), AnyNumber("mm"), n.axial_c0);
  n.axial_c1 =
      r.Number(r.Child(item, "axial_c1"), AnyNumber("mm/m"), n.axial_c1);
  n.axial_c2 =
      r.Number(r.Child(item, "axial_c2"), AnyNumber("mm/m²"), n.axial_c2);
  n.axial_c3 = r.Number(r.Child(item, "axial_c3"), AnyNumber(""), n.axial_c3);
  n.lateral_sigma_px = r.Number(r.Child(item, "lateral_sigma_px"),
                                AnyNumber("pixels"), n.lateral_sigma_px);
  n.grazing_angle = r.Number(r.Child(item, "grazing_angle"),
                             AnyNumber("radians"), n.grazing_angle);
  n.drop_flying_pixels =
      r.Bool(r.Child(item, "drop_flying_pixels"), n.drop_flying_pixels);
  n.flying_pixel_threshold =
      r.Number(r.Child(item, "flying_pixel_threshold"), AnyNumber("metres"),
               n.flying_pixel_threshold);
  n.dropout = r.Number(r.Child(item, "dropout"),
                       AnyNumber("fraction of pixels"), n.dropout);
  n.stereo_baseline = r.Number(r.Child(item, "stereo_baseline"),
                               AnyNumber("metres"), n.stereo_baseline);
  n.stereo_subpixel = r.Number(r.Child(item, "stereo_subpixel"),
                               AnyNumber("pixels"), n.stereo_subpixel);
  r.Validate(item, [&] { sensors::ValidateNoise(n); });
  return n;
}

// A hand camera that can see the target when it looks, at the start of the
// final approach: outside the gripper's housing (a cylinder of the
// gripper's diameter around z_G; inside it the camera sees only the
// gripper), and with the target's surface, mount.z + approach_distance
// minus the pole's radius (at most 40 mm) away, within its range.
void CheckHandCameraSees(const Reader& r, const Item& item,
                         const sensors::HandCamera& h) {
  const models::ClimbotParams robot;
  const double housing = robot.gripper_diameter / 2;
  const double radial = std::hypot(h.mount.x(), h.mount.y());
  if (radial < housing) {
    r.Fail(r.Child(item, "mount"),
           fmt::format("{} is not allowed; expected a mount outside the "
                       "gripper's housing, >= {} m from its z axis (this one "
                       "is {:.3f} m from it)",
                       Vec(h.mount), housing, radial));
  }
  const double axis = h.mount.z() + planner::MotionOptions{}.approach_distance;
  const double nearest = axis - robot.max_pole_diameter / 2;
  const CameraParams& c = h.camera;
  if (c.min_range > nearest || c.max_range < axis) {
    r.Fail(
        r.Child(item, "camera"),
        fmt::format("the range {}..{} m can never see the target: when "
                    "the camera looks, the target's surface is {:.3f}..{:.3f} "
                    "m away (mount z {} m + the {} m approach, minus the "
                    "pole's radius); expected min_range <= {:.3f} and "
                    "max_range >= {:.3f}",
                    c.min_range, c.max_range, nearest, axis, h.mount.z(),
                    planner::MotionOptions{}.approach_distance, nearest, axis));
  }
}

// robot.camera: the cameras on the grippers (sensors::HandCamera)
sensors::HandCamera ReadHandCamera(const Reader& r, const Item& root) {
  const Item item = r.Child(r.Child(root, "robot"), "camera");
  sensors::HandCamera h;
  if (!item.Given()) return h;
  r.CheckMap(item, {"camera", "noise", "mount", "frames"});
  h.camera = ReadCamera(r, r.Child(item, "camera"), h.camera);
  h.noise = ReadNoise(r, r.Child(item, "noise"), h.noise);
  h.mount =
      r.Vector3(r.Child(item, "mount"), "metres in the grasp frame", h.mount);
  const Item frames = r.Child(item, "frames");
  h.frames = r.Int(frames, h.frames);
  if (h.frames < 1 || h.frames > 100) {
    r.Fail(frames, fmt::format("{} is not allowed; expected 1..100 frames per "
                               "look",
                               h.frames));
  }
  CheckHandCameraSees(r, item, h);
  return h;
}

SensorConfig ReadSensor(const Reader& r, const Item& root,
                        const models::Truss& truss) {
  const Item item = r.Child(root, "sensor");
  r.CheckMap(item, {"camera", "trajectory", "noise"});
  SensorConfig sensor;
  sensor.camera = ReadCamera(r, r.Child(item, "camera"));
  sensor.trajectory = ReadTrajectory(r, r.Child(item, "trajectory"), truss);
  sensor.noise = ReadNoise(r, r.Child(item, "noise"));
  return sensor;
}

// --------------------------------------------------------- modelling ----

// one option of a stage: its key and where it goes (the stage's Validate()
// says what is allowed; the unit only explains a value that is no number)
struct NumberField {
  const char* key;
  double* value;
  const char* unit;
};
struct IntField {
  const char* key;
  int* value;
};

void ReadFields(const Reader& r, const Item& item,
                const std::vector<NumberField>& numbers,
                const std::vector<IntField>& ints,
                const std::vector<std::pair<const char*, bool*>>& bools,
                const std::vector<std::string>& extra_keys = {}) {
  std::vector<std::string> keys = extra_keys;
  for (const auto& f : numbers) keys.push_back(f.key);
  for (const auto& f : ints) keys.push_back(f.key);
  for (const auto& f : bools) keys.push_back(f.first);
  std::sort(keys.begin(), keys.end());
  r.CheckMap(item, keys);
  for (const auto& f : numbers)
    *f.value = r.Number(r.Child(item, f.key), AnyNumber(f.unit), *f.value);
  for (const auto& f : ints) *f.value = r.Int(r.Child(item, f.key), *f.value);
  for (const auto& f : bools)
    *f.second = r.Bool(r.Child(item, f.first), *f.second);
}

tem::MappingOptions ReadMapping(const Reader& r, const Item& m) {
  tem::MappingOptions o;
  ReadFields(r, m,
             {{"leaf", &o.leaf, "m"},
              {"min_range", &o.min_range, "m"},
              {"max_range", &o.max_range, "m"},
              {"outlier_stddev", &o.outlier_stddev, ""},
              {"icp_max_distance", &o.icp_max_distance, "m"},
              {"icp_leaf", &o.icp_leaf, "m"},
              {"tsdf_truncation", &o.tsdf_truncation, "m"},
              {"odometry_depth_diff", &o.odometry_depth_diff, "m"},
              {"loop_distance", &o.loop_distance, "m"},
              {"loop_angle", &o.loop_angle, "rad"},
              {"refinement_leaf", &o.refinement_leaf, "m"},
              {"refinement_distance", &o.refinement_distance, "m"}},
             {{"outlier_neighbours", &o.outlier_neighbours},
              {"refinement_rounds", &o.refinement_rounds},
              {"icp_iterations", &o.icp_iterations},
              {"odometry_window", &o.odometry_window},
              {"keyframe_interval", &o.keyframe_interval}},
             {{"icp", &o.icp}, {"outlier_range_aware", &o.outlier_range_aware}},
             {"drift", "poses", "fusion", "seed"});
  o.poses = tem::PoseSourceFromString(
      r.Choice(r.Child(m, "poses"), {"truth", "odometry", "estimated"},
               tem::ToString(o.poses)));
  o.fusion = tem::FusionFromString(r.Choice(
      r.Child(m, "fusion"), {"tsdf", "voxel"}, tem::ToString(o.fusion)));
  o.seed = r.Seed(r.Child(m, "seed"), o.seed);
  ReadFields(r, r.Child(m, "drift"),
             {{"translation_per_metre", &o.drift.translation_per_metre, "m/m"},
              {"rotation_per_metre", &o.drift.rotation_per_metre, "rad/m"},
              {"rotation_per_radian", &o.drift.rotation_per_radian, "rad/rad"}},
             {}, {});
  r.Validate(m, [&] { o.Validate(); });
  return o;
}

tem::InitialOptions ReadInitial(const Reader& r, const Item& m) {
  tem::InitialOptions o;
  ReadFields(
      r, m,
      {{"leaf", &o.leaf, "m"},
       {"smoothing_radius", &o.smoothing_radius, "m"},
       {"run_bin", &o.run_bin, "m"},
       {"run_density", &o.run_density, ""},
       {"plane_threshold", &o.plane_threshold, "m"},
       {"plane_min_fill", &o.plane_min_fill, ""},
       {"plane_min_share", &o.plane_min_share, ""},
       {"cylinder_threshold", &o.cylinder_threshold, "m"},
       {"cylinder_normal_weight", &o.cylinder_normal_weight, ""},
       {"cylinder_cluster_tolerance", &o.cylinder_cluster_tolerance, "m"},
       {"radius_min", &o.radius_min, "m"},
       {"radius_max", &o.radius_max, "m"},
       {"run_gap", &o.run_gap, "m"},
       {"min_run_length", &o.min_run_length, "m"}},
      {{"plane_iterations", &o.plane_iterations},
       {"max_planes", &o.max_planes},
       {"normal_neighbours", &o.normal_neighbours},
       {"cylinder_iterations", &o.cylinder_iterations},
       {"cylinder_final_iterations", &o.cylinder_final_iterations},
       {"min_cylinder_points", &o.min_cylinder_points},
       {"max_cylinders", &o.max_cylinders},
       {"max_rejected", &o.max_rejected},
       {"min_run_points", &o.min_run_points}},
      {{"cylinder_shape_fits", &o.cylinder_shape_fits}});
  r.Validate(m, [&] { o.Validate(); });
  return o;
}

tem::TemOptions ReadTem(const Reader& r, const Item& m) {
  tem::TemOptions o;
  ReadFields(r, m,
             {{"lambda", &o.lambda, ""},
              {"epsilon", &o.epsilon, ""},
              {"min_gap", &o.min_gap, "m"},
              {"box_margin", &o.box_margin, "m"},
              {"surface_tolerance", &o.surface_tolerance, "m"},
              {"density_bin", &o.density_bin, "m"},
              {"normal_tolerance", &o.normal_tolerance, "rad"},
              {"min_density", &o.min_density, ""},
              {"merge_distance", &o.merge_distance, "m"},
              {"merge_gap", &o.merge_gap, "m"},
              {"bridge_gap", &o.bridge_gap, "m"},
              {"bridge_margin", &o.bridge_margin, "m"},
              {"joint_reach", &o.joint_reach, "m"},
              {"split_distance", &o.split_distance, "m"},
              {"refit_band", &o.refit_band, "m"},
              {"refit_max_radius_change", &o.refit_max_radius_change, "m"},
              {"refit_min_arc", &o.refit_min_arc, "rad"},
              {"refit_max_tilt", &o.refit_max_tilt, "rad"}},
             {{"max_slides", &o.max_slides},
              {"refit_iterations", &o.refit_iterations}},
             {{"repeat_gap_rule", &o.repeat_gap_rule},
              {"drop_doubled", &o.drop_doubled}});
  r.Validate(m, [&] { o.Validate(); });
  return o;
}

tem::EvaluationOptions ReadEvaluation(const Reader& r, const Item& m) {
  tem::EvaluationOptions o;
  ReadFields(r, m,
             {{"max_angle", &o.max_angle, "rad"},
              {"max_distance", &o.max_distance, "m"},
              {"min_coverage", &o.min_coverage, ""},
              {"visible_distance", &o.visible_distance, "m"},
              {"visible_end_margin", &o.visible_end_margin, "m"}},
             {{"min_visible_points", &o.min_visible_points}}, {});
  r.Validate(m, [&] { o.Validate(); });
  return o;
}

// the four sections, each checked by its stage's Validate()
ModellingConfig ReadModelling(const Reader& r, const Item& item) {
  ModellingConfig c;
  r.CheckMap(item, {"evaluation", "initial", "mapping", "tem"});
  c.mapping = ReadMapping(r, r.Child(item, "mapping"));
  c.initial = ReadInitial(r, r.Child(item, "initial"));
  c.tem = ReadTem(r, r.Child(item, "tem"));
  c.evaluation = ReadEvaluation(r, r.Child(item, "evaluation"));
  return c;
}

// the document's root; an empty file is an empty mapping
Item LoadRoot(const std::string& yaml, const std::string& source) {
  try {
    const YAML::Node document = YAML::Load(yaml);
    if (document.IsNull())
      return Item{YAML::Node(YAML::NodeType::Map), "", document.Mark()};
    return Item{document, "", document.Mark()};
  } catch (const YAML::Exception& e) {
    const int line = e.mark.is_null() ? 1 : e.mark.line + 1;
    const int column = e.mark.is_null() ? 1 : e.mark.column + 1;
    throw ScenarioError(fmt::format("{}:{}:{}: YAML syntax error: {}", source,
                                    line, column, e.msg));
  }
}

}  // namespace

Scenario ParseScenario(const std::string& yaml, const std::string& source,
                       std::optional<std::uint64_t> seed) {
  const Item root = LoadRoot(yaml, source);
  const Reader r(source);
  r.CheckMap(root,
             {"name", "seed", "truss", "robot", "goal", "sensor", "modelling"});

  try {
    Scenario sc;
    sc.source = source;
    sc.name = r.String(r.Child(root, "name"), "a name (a string)",
                       std::filesystem::path(source).stem().string());
    sc.seed = r.Seed(r.Child(root, "seed"), sc.seed);
    if (seed) sc.seed = *seed;
    const ParsedTruss parsed = ReadTruss(r, root, sc.seed);
    sc.truss = parsed.truss;
    sc.generated = parsed.generated;
    if (parsed.generated) sc.generator = parsed.generator;
    sc.start = ReadStart(r, root, parsed);
    sc.goal = ReadGoal(r, root, parsed, sc.start);
    sc.sensor = ReadSensor(r, root, sc.truss);
    sc.hand_camera = ReadHandCamera(r, root);
    sc.modelling = ReadModelling(r, r.Child(root, "modelling"));
    return sc;
  } catch (const YAML::Exception& e) {
    // conversions are checked before they run; this is a safety net
    const int line = e.mark.is_null() ? 1 : e.mark.line + 1;
    const int column = e.mark.is_null() ? 1 : e.mark.column + 1;
    throw ScenarioError(
        fmt::format("{}:{}:{}: YAML error: {}", source, line, column, e.msg));
  }
}

namespace {

std::string ReadText(const std::string& path, const char* what) {
  std::error_code ec;
  std::ifstream in(path);
  if (!std::filesystem::is_regular_file(path, ec) || !in) {
    throw ScenarioError(fmt::format("cannot open {} file '{}'", what, path));
  }
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

Scenario LoadScenario(const std::string& path,
                      std::optional<std::uint64_t> seed) {
  return ParseScenario(ReadText(path, "scenario"), path, seed);
}

ModellingConfig ParseModellingConfig(const std::string& yaml,
                                     const std::string& source) {
  const Item root = LoadRoot(yaml, source);
  const Reader r(source);
  return ReadModelling(r, root);
}

ModellingConfig LoadModellingConfig(const std::string& path) {
  return ParseModellingConfig(ReadText(path, "modelling config"), path);
}

std::string ShippedScenarioDir() { return CLIMB_SCENARIO_DIR; }

std::string ResolveScenario(const std::string& arg) {
  namespace fs = std::filesystem;
  // a file first, then a shipped name (even when a folder has that name,
  // e.g. the output folder of an earlier `--out exp2`)
  if (fs::is_regular_file(arg)) return arg;
  const fs::path shipped = fs::path(CLIMB_SCENARIO_DIR) / (arg + ".yaml");
  if (arg.find('/') == std::string::npos && fs::exists(shipped))
    return shipped.string();
  if (fs::is_directory(arg)) {
    throw UsageError(fmt::format(
        "scenario '{}' is a folder, not a scenario file: give a path to a "
        ".yaml file or the name of a shipped scenario in {}",
        arg, CLIMB_SCENARIO_DIR));
  }
  throw UsageError(fmt::format(
      "scenario '{}' not found: give a path to a .yaml file or the name of a "
      "shipped scenario in {}",
      arg, CLIMB_SCENARIO_DIR));
}

void LimitFrames(int frames, sensors::SensorTrajectory* t,
                 const std::string& option) {
  if (frames < 0) return;
  if (frames < 1 || frames > 100000)
    throw UsageError(fmt::format("{} {}: expected 1..100000", option, frames));
  if (t->type == "poses") {
    if (frames > static_cast<int>(t->poses.size())) {
      throw UsageError(fmt::format("{} {}: the scenario lists only {} poses",
                                   option, frames, t->poses.size()));
    }
    t->poses.resize(frames);
  }
  t->frames = frames;
}

}  // namespace climb::scenarios
