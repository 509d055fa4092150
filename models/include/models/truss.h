#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace climb::models {

/// A truss member: a solid cylinder whose axis runs from `a` to `b` (world
/// frame W, metres). `a` and `b` are the cylinder's end faces, i.e. where the
/// member meets the surface of the linker at each joint.
struct Member {
  std::string id;
  Eigen::Vector3d a{Eigen::Vector3d::Zero()};
  Eigen::Vector3d b{Eigen::Vector3d::Zero()};
  double radius{0.0};

  double Length() const { return (b - a).norm(); }
  /// Unit axis direction a → b. Undefined for a zero-length member.
  Eigen::Vector3d Direction() const { return (b - a).normalized(); }
  /// Point at distance `s` (metres) from `a` along a → b.
  Eigen::Vector3d PointAt(double s) const { return a + s * Direction(); }
};

enum class LinkerShape { kBox, kSphere };

/// A linker (node) joining members. Boxes are axis-aligned in W.
struct Linker {
  std::string id;
  Eigen::Vector3d position{Eigen::Vector3d::Zero()};
  LinkerShape shape{LinkerShape::kBox};
  /// Box: half-extents along W's x, y, z. Sphere: size.x() is the radius.
  Eigen::Vector3d size{0.05, 0.05, 0.05};

  /// Radius of the smallest sphere around the linker centre containing it.
  double BoundingRadius() const;
  /// The point where the ray from the centre along `direction` leaves the
  /// linker's surface (the centre itself for a zero direction).
  Eigen::Vector3d SurfacePoint(const Eigen::Vector3d& direction) const;
  /// Whether p lies inside the linker grown by `margin` (m) on every side.
  bool Contains(const Eigen::Vector3d& p, double margin = 0) const;
};

std::string ToString(LinkerShape shape);
/// Parses "box" or "sphere"; throws std::invalid_argument otherwise.
LinkerShape LinkerShapeFromString(const std::string& name);

/// Members and linkers of a truss plus the height of the ground plane (W's z).
struct Truss {
  std::vector<Member> members;
  std::vector<Linker> linkers;
  double ground_height{0.0};

  /// Index of the member with this id, or nullopt.
  std::optional<size_t> FindMember(const std::string& id) const;
  const Member& MemberById(const std::string& id) const;  // throws
};

/// Thrown for a truss that breaks a rule of ValidateTruss or the JSON schema.
class TrussError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrussValidationOptions {
  /// Cylinders whose surfaces come closer than this are treated as touching
  /// (metres). Members that touch must do so at a linker.
  double contact_clearance{0.0};
};

/// Checks every rule a physical truss must satisfy: unique non-empty ids,
/// finite coordinates, members longer than 1 mm, radius > 0, linker sizes
/// > 0, and no two members whose cylinders overlap away from a linker: the
/// ends of each member inside a linker's zone (its bounding sphere grown by
/// the thickest member's radius) are exempt, the rest of the two axes must
/// stay apart by more than the sum of the radii. Throws TrussError naming the
/// member(s) and the offending value. (Not checked: a member passing through
/// a linker it does not end at.)
void ValidateTruss(const Truss& truss, const TrussValidationOptions& options =
                                           TrussValidationOptions{});

/// JSON in the schema of design.md: {"members": [{"id", "a", "b",
/// "radius"}], "linkers": [{"id", "position", "shape", "size"}],
/// "ground_height"}. `source` names the input in error messages.
Truss TrussFromJson(const std::string& text, const std::string& source);
std::string TrussToJson(const Truss& truss);
Truss ReadTrussFile(const std::string& path);

/// Closest points between segments [p0, p1] and [q0, q1]. Returns the
/// distance; writes the parameters (0..1) of the closest points.
double SegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0, const Eigen::Vector3d& q1,
                       double* s = nullptr, double* t = nullptr);

/// Distance from point p to the member's axis segment [a, b] (metres; the
/// surface is `member.radius` nearer). Writes `s`, how far along the axis
/// from a the closest point lies (0..Length()). SegmentDistance with a
/// point for the first segment.
double DistanceToAxis(const Eigen::Vector3d& p, const Member& member,
                      double* s = nullptr);

/// Unit vector perpendicular to the member's axis that defines angle 0 around
/// it: world +z projected off the axis, or world +x for (near-)vertical
/// members (|axis·z| > 0.99).
Eigen::Vector3d ReferencePerpendicular(const Eigen::Vector3d& axis);

/// The pose X_WG of a grasp frame on `member` at `s` metres from a and
/// `angle` radians around the axis. G's origin is on the axis, G's x axis is
/// the member direction a → b, and G's z axis points from the axis out to the
/// robot: z = cos(angle)·e0 + sin(angle)·(axis × e0), e0 =
/// ReferencePerpendicular(axis).
Eigen::Isometry3d GraspFrame(const Member& member, double s, double angle);

/// X_WG moved onto the member's axis and turned to it: the origin projected
/// onto the axis line, x along the axis in the sense nearest X_WG's x, z
/// X_WG's z made perpendicular to the axis (the position along the axis and
/// the angle around it kept). What V-shaped jaws do to a pole they close on.
Eigen::Isometry3d CentreOnAxis(const Member& member,
                               const Eigen::Isometry3d& X_WG);

}  // namespace climb::models
