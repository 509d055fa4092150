#include "models/truss.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

namespace climb::models {
namespace {

constexpr double kMinMemberLength = 1e-3;

std::string Vec(const Eigen::Vector3d& v) {
  return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", v.x(), v.y(), v.z());
}

}  // namespace

bool Linker::Contains(const Eigen::Vector3d& p, double margin) const {
  const Eigen::Vector3d d = (p - position).cwiseAbs();
  if (shape == LinkerShape::kSphere) return d.norm() <= size.x() + margin;
  return (d.array() <= size.array() + margin).all();
}

double Linker::BoundingRadius() const {
  return shape == LinkerShape::kSphere ? size.x() : size.norm();
}

Eigen::Vector3d Linker::SurfacePoint(const Eigen::Vector3d& direction) const {
  if (!(direction.norm() > 0)) return position;  // no direction: the centre
  const Eigen::Vector3d u = direction.normalized();
  if (shape == LinkerShape::kSphere) return position + size.x() * u;
  // the ray leaves the box through the face it reaches first
  double t = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(u[i]) > 1e-12) t = std::min(t, size[i] / std::abs(u[i]));
  }
  return position + t * u;
}

std::string ToString(LinkerShape shape) {
  return shape == LinkerShape::kSphere ? "sphere" : "box";
}

LinkerShape LinkerShapeFromString(const std::string& name) {
  if (name == "box") return LinkerShape::kBox;
  if (name == "sphere") return LinkerShape::kSphere;
  throw std::invalid_argument(fmt::format(
      "linker shape '{}' is not allowed; expected 'box' or 'sphere'", name));
}

std::optional<size_t> Truss::FindMember(const std::string& id) const {
  for (size_t i = 0; i < members.size(); ++i) {
    if (members[i].id == id) return i;
  }
  return std::nullopt;
}

const Member& Truss::MemberById(const std::string& id) const {
  const auto i = FindMember(id);
  if (!i) throw TrussError(fmt::format("truss has no member '{}'", id));
  return members[*i];
}

double SegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0, const Eigen::Vector3d& q1,
                       double* s_out, double* t_out) {
  // closest points of two segments (Ericson, Real-Time Collision Detection
  // 5.1.9), clamped to both segments
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 1e-18 && e <= 1e-18) {
    s = t = 0.0;
  } else if (a <= 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  if (s_out) *s_out = s;
  if (t_out) *t_out = t;
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

double DistanceToAxis(const Eigen::Vector3d& p, const Member& member,
                      double* s) {
  double t = 0.0;
  const double d = SegmentDistance(p, p, member.a, member.b, nullptr, &t);
  if (s) *s = t * member.Length();
  return d;
}

namespace {

// every member: a unique, non-empty id (added to `ids`), finite ends at least
// kMinMemberLength apart and a finite radius > 0
void ValidateMembers(const Truss& truss, std::set<std::string>* ids) {
  for (const Member& m : truss.members) {
    if (m.id.empty()) throw TrussError("a truss member has an empty id");
    if (!ids->insert(m.id).second) {
      throw TrussError(fmt::format(
          "duplicate id '{}': every member and linker needs its own id", m.id));
    }
    if (!m.a.allFinite() || !m.b.allFinite()) {
      throw TrussError(
          fmt::format("member '{}' has a non-finite end: a = {}, b = {}", m.id,
                      Vec(m.a), Vec(m.b)));
    }
    if (m.Length() < kMinMemberLength) {
      throw TrussError(fmt::format(
          "member '{}' has length {:.6g} m (a = {}, b = {}); expected at "
          "least {} m",
          m.id, m.Length(), Vec(m.a), Vec(m.b), kMinMemberLength));
    }
    if (!(m.radius > 0.0) || !std::isfinite(m.radius)) {
      throw TrussError(fmt::format(
          "member '{}' has radius {}; expected a finite number > 0 (metres)",
          m.id, m.radius));
    }
  }
}

// every linker: a unique, non-empty id (among members' too), a finite
// position and finite sizes > 0 (the radius of a sphere, half-sizes of a box)
void ValidateLinkers(const Truss& truss, std::set<std::string>* ids) {
  for (const Linker& l : truss.linkers) {
    if (l.id.empty()) throw TrussError("a truss linker has an empty id");
    if (!ids->insert(l.id).second) {
      throw TrussError(fmt::format(
          "duplicate id '{}': every member and linker needs its own id", l.id));
    }
    if (!l.position.allFinite()) {
      throw TrussError(fmt::format("linker '{}' has a non-finite position {}",
                                   l.id, Vec(l.position)));
    }
    const int n = l.shape == LinkerShape::kSphere ? 1 : 3;
    for (int i = 0; i < n; ++i) {
      if (!(l.size[i] > 0.0) || !std::isfinite(l.size[i])) {
        throw TrussError(fmt::format(
            "linker '{}' ({}) has size {}; expected finite sizes > 0 (metres)",
            l.id, ToString(l.shape), Vec(l.size)));
      }
    }
  }
}

// the free part [t_a, t_b] of each member's axis (t in 0..1 from a to b): its
// ends clipped where they lie inside a linker's zone, its bounding sphere
// grown by the thickest member
std::vector<std::pair<double, double>> FreeParts(const Truss& truss) {
  double thickest = 0;
  for (const Member& m : truss.members) thickest = std::max(thickest, m.radius);
  std::vector<std::pair<double, double>> free(truss.members.size(), {0.0, 1.0});
  for (size_t i = 0; i < truss.members.size(); ++i) {
    const Member& m = truss.members[i];
    const Eigen::Vector3d d = m.b - m.a;
    for (const Linker& l : truss.linkers) {
      const double zone = l.BoundingRadius() + thickest;
      // the part of the axis inside the zone sphere: |a + t d − c| <= zone
      const Eigen::Vector3d f = m.a - l.position;
      const double A = d.squaredNorm(), B = 2 * f.dot(d),
                   C = f.squaredNorm() - zone * zone;
      const double disc = B * B - 4 * A * C;
      if (disc <= 0) continue;
      const double t0 = (-B - std::sqrt(disc)) / (2 * A),
                   t1 = (-B + std::sqrt(disc)) / (2 * A);
      if (t0 <= 0.0 && t1 > 0.0) free[i].first = std::max(free[i].first, t1);
      if (t1 >= 1.0 && t0 < 1.0) free[i].second = std::min(free[i].second, t0);
    }
  }
  return free;
}

// a member's free part, and its bounding box grown by half the distance
// it must keep: two members whose boxes are apart are farther than that
struct FreePart {
  Eigen::Vector3d p0, p1;
  Eigen::AlignedBox3d box;
};

std::vector<FreePart> FreeSegments(
    const Truss& truss, const std::vector<std::pair<double, double>>& free,
    const TrussValidationOptions& options) {
  std::vector<FreePart> parts;
  parts.reserve(truss.members.size());
  for (size_t i = 0; i < truss.members.size(); ++i) {
    const Member& m = truss.members[i];
    FreePart part;
    part.p0 = m.a + free[i].first * (m.b - m.a);
    part.p1 = m.a + free[i].second * (m.b - m.a);
    // never negative: the two grown boxes then still span the limit
    const Eigen::Vector3d grow = Eigen::Vector3d::Constant(
        std::max(0.0, m.radius + 0.5 * options.contact_clearance));
    part.box = Eigen::AlignedBox3d(part.p0.cwiseMin(part.p1) - grow,
                                   part.p0.cwiseMax(part.p1) + grow);
    parts.push_back(part);
  }
  return parts;
}

// no two members' free parts may come closer than their radii (plus the
// clearance): they would pass through each other where no linker is. The
// first such pair in member order is reported; pairs whose grown boxes are
// apart are skipped without computing their distance.
void CheckCrossings(const Truss& truss,
                    const std::vector<std::pair<double, double>>& free,
                    const TrussValidationOptions& options) {
  const std::vector<FreePart> parts = FreeSegments(truss, free, options);
  for (size_t i = 0; i < truss.members.size(); ++i) {
    for (size_t j = i + 1; j < truss.members.size(); ++j) {
      const Member& m = truss.members[i];
      const Member& n = truss.members[j];
      if (free[i].first >= free[i].second || free[j].first >= free[j].second)
        continue;
      if (!parts[i].box.intersects(parts[j].box)) continue;
      const FreePart& pm = parts[i];
      const FreePart& pn = parts[j];
      double s = 0, t = 0;
      const double dist = SegmentDistance(pm.p0, pm.p1, pn.p0, pn.p1, &s, &t);
      const double limit = m.radius + n.radius + options.contact_clearance;
      if (dist >= limit) continue;
      const Eigen::Vector3d p =
          0.5 * (pm.p0 + s * (pm.p1 - pm.p0) + pn.p0 + t * (pn.p1 - pn.p0));
      throw TrussError(fmt::format(
          "members '{}' and '{}' pass through each other near {}: their "
          "axes are {:.4g} m apart, less than the sum of their radii "
          "{:.4g} m, and no linker is there; move one member or add a "
          "linker at the joint",
          m.id, n.id, Vec(p), dist, m.radius + n.radius));
    }
  }
}

}  // namespace

void ValidateTruss(const Truss& truss, const TrussValidationOptions& options) {
  if (!std::isfinite(truss.ground_height)) {
    throw TrussError(
        fmt::format("truss ground_height is {}; expected a finite "
                    "number (metres)",
                    truss.ground_height));
  }
  std::set<std::string> ids;
  ValidateMembers(truss, &ids);
  ValidateLinkers(truss, &ids);
  // members may touch only at a linker: clip each member's ends where they
  // lie inside a linker's zone, then no two clipped members may come closer
  // than their radii
  CheckCrossings(truss, FreeParts(truss), options);
}

Eigen::Vector3d ReferencePerpendicular(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d u = axis.normalized();
  const Eigen::Vector3d ref = std::abs(u.z()) > 0.99 ? Eigen::Vector3d::UnitX()
                                                     : Eigen::Vector3d::UnitZ();
  return (ref - ref.dot(u) * u).normalized();
}

Eigen::Isometry3d GraspFrame(const Member& member, double s, double angle) {
  const Eigen::Vector3d x = member.Direction();
  const Eigen::Vector3d e0 = ReferencePerpendicular(x);
  const Eigen::Vector3d z =
      std::cos(angle) * e0 + std::sin(angle) * x.cross(e0);
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  X_WG.linear().col(0) = x;
  X_WG.linear().col(1) = y;
  X_WG.linear().col(2) = z;
  X_WG.translation() = member.PointAt(s);
  return X_WG;
}

Eigen::Isometry3d CentreOnAxis(const Member& member,
                               const Eigen::Isometry3d& X_WG) {
  const Eigen::Vector3d d = member.Direction();
  const Eigen::Vector3d p = X_WG.translation();
  const Eigen::Vector3d x = X_WG.linear().col(0).dot(d) >= 0 ? d : -d;
  Eigen::Vector3d z = X_WG.linear().col(2);
  z = (z - z.dot(x) * x).normalized();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = member.a + (p - member.a).dot(d) * d;
  return X;
}

// ---------------------------------------------------------------- JSON ----

namespace {

using nlohmann::json;

Eigen::Vector3d ReadVec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) {
    throw TrussError(fmt::format(
        "{}: expected [x, y, z] (three numbers), got {}", where, j.dump()));
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) {
      throw TrussError(fmt::format("{}: element {} is {}, expected a number",
                                   where, i, j[i].dump()));
    }
    v[i] = j[i].get<double>();
  }
  return v;
}

void CheckKeys(const json& j, const std::set<std::string>& allowed,
               const std::string& where) {
  if (!j.is_object()) {
    throw TrussError(
        fmt::format("{}: expected an object, got {}", where, j.dump()));
  }
  for (const auto& item : j.items()) {
    if (!allowed.count(item.key())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw TrussError(fmt::format("{}: unknown key '{}'; allowed keys: {}",
                                   where, item.key(), list));
    }
  }
}

// the value of a key the JSON schema requires (not an options check: those
// are RequireField in models/check.h)
const json& RequireKey(const json& j, const std::string& key,
                       const std::string& where) {
  if (!j.contains(key)) {
    throw TrussError(fmt::format("{}: missing key '{}'", where, key));
  }
  return j.at(key);
}

json Vec3Json(const Eigen::Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}

}  // namespace

Truss TrussFromJson(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    // a syntax error, or a number beyond double's range (out_of_range 406)
    throw TrussError(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  CheckKeys(root, {"members", "linkers", "ground_height"}, source);
  Truss truss;
  if (root.contains("ground_height")) {
    if (!root["ground_height"].is_number()) {
      throw TrussError(
          fmt::format("{}: ground_height must be a number", source));
    }
    truss.ground_height = root["ground_height"].get<double>();
  }
  const json& members = RequireKey(root, "members", source);
  if (!members.is_array()) {
    throw TrussError(fmt::format("{}: members must be an array", source));
  }
  for (size_t i = 0; i < members.size(); ++i) {
    const std::string where = fmt::format("{}: members[{}]", source, i);
    const json& jm = members[i];
    CheckKeys(jm, {"id", "a", "b", "radius"}, where);
    Member m;
    const json& id = RequireKey(jm, "id", where);
    if (!id.is_string()) throw TrussError(where + ": id must be a string");
    m.id = id.get<std::string>();
    m.a = ReadVec3(RequireKey(jm, "a", where), where + ".a");
    m.b = ReadVec3(RequireKey(jm, "b", where), where + ".b");
    const json& r = RequireKey(jm, "radius", where);
    if (!r.is_number()) throw TrussError(where + ".radius must be a number");
    m.radius = r.get<double>();
    truss.members.push_back(m);
  }
  if (root.contains("linkers")) {
    const json& linkers = root["linkers"];
    if (!linkers.is_array()) {
      throw TrussError(fmt::format("{}: linkers must be an array", source));
    }
    for (size_t i = 0; i < linkers.size(); ++i) {
      const std::string where = fmt::format("{}: linkers[{}]", source, i);
      const json& jl = linkers[i];
      CheckKeys(jl, {"id", "position", "shape", "size"}, where);
      Linker l;
      const json& id = RequireKey(jl, "id", where);
      if (!id.is_string()) throw TrussError(where + ": id must be a string");
      l.id = id.get<std::string>();
      l.position =
          ReadVec3(RequireKey(jl, "position", where), where + ".position");
      const json& shape = RequireKey(jl, "shape", where);
      try {
        l.shape = LinkerShapeFromString(
            shape.is_string() ? shape.get<std::string>() : shape.dump());
      } catch (const std::invalid_argument& e) {
        throw TrussError(where + ".shape: " + e.what());
      }
      const json& size = RequireKey(jl, "size", where);
      if (l.shape == LinkerShape::kSphere) {
        if (!size.is_array() || size.size() != 1 || !size[0].is_number()) {
          throw TrussError(where + ".size: a sphere takes [radius]");
        }
        l.size = Eigen::Vector3d::Constant(size[0].get<double>());
      } else {
        l.size = ReadVec3(size, where + ".size");
      }
      truss.linkers.push_back(l);
    }
  }
  try {
    ValidateTruss(truss);
  } catch (const TrussError& e) {
    throw TrussError(fmt::format("{}: {}", source, e.what()));
  }
  return truss;
}

std::string TrussToJson(const Truss& truss) {
  json root;
  root["members"] = json::array();
  for (const Member& m : truss.members) {
    root["members"].push_back({{"id", m.id},
                               {"a", Vec3Json(m.a)},
                               {"b", Vec3Json(m.b)},
                               {"radius", m.radius}});
  }
  root["linkers"] = json::array();
  for (const Linker& l : truss.linkers) {
    json size = l.shape == LinkerShape::kSphere ? json::array({l.size.x()})
                                                : Vec3Json(l.size);
    root["linkers"].push_back({{"id", l.id},
                               {"position", Vec3Json(l.position)},
                               {"shape", ToString(l.shape)},
                               {"size", size}});
  }
  root["ground_height"] = truss.ground_height;
  return root.dump(2) + "\n";
}

Truss ReadTrussFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TrussError(fmt::format("cannot open truss file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return TrussFromJson(ss.str(), path);
}

}  // namespace climb::models
