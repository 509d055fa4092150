#pragma once

#include <Eigen/Geometry>
#include <array>
#include <utility>
#include <vector>

#include "models/truss.h"
#include "sim/world.h"

namespace climb::planner {

/// What the primitive collision model can tell about one configuration
/// without MuJoCo.
enum class Verdict {
  kFree,     // every contact the rule forbids is certainly absent
  kContact,  // a forbidden contact certainly exists
  kUnsure    // neither: ask MuJoCo
};

/// The contacts MotionPlanner's validity rule allows in a configuration:
/// the base gripper's on its member, and the swing gripper's on the member
/// it leaves or the member it grasps while near that grasp (indices into
/// the truss's members, −1 for none).
struct AllowedContacts {
  int base_gripper{1};
  int base_member{-1};
  int swing_target{-1};  // allowed now (within the contact zone), or −1
  int swing_from{-1};    // likewise
};

/// The robot and the truss as primitives, for the planner's validity
/// checks: robot cylinders and truss members as the capsules and boxes
/// around them (outer) and the capsules inside them (inner), boxes as boxes,
/// sphere linkers as spheres, the ground as its plane. A pair whose outer
/// shapes are apart cannot touch in MuJoCo; a pair whose inner shapes overlap
/// by more than kSureDepth touches there whatever MuJoCo's narrow phase does.
/// The rest is unsure and goes to MuJoCo, so the verdicts never differ from
/// MuJoCo's, only some of them come cheaper (tests/planner: the property
/// test against MuJoCo on random configurations).
class PrimitiveModel {
 public:
  /// Gaps between outer shapes under kFreeGap (m) are unsure rather than
  /// free (MuJoCo's convex narrow phase works to ~1e-6 m); overlaps of inner
  /// shapes under kSureDepth are unsure rather than contacts.
  static constexpr double kFreeGap = 1e-4;
  static constexpr double kSureDepth = 5e-4;

  /// `robot` and `self_pairs` as sim::World gives them for the planner's
  /// scene of `truss`. Throws std::invalid_argument for a robot geom that is
  /// neither a cylinder nor a box.
  PrimitiveModel(const std::vector<sim::RobotGeomShape>& robot,
                 const std::vector<std::pair<int, int>>& self_pairs,
                 const models::Truss& truss);

  /// The verdict for the robot with its chain bodies at X_WB (g1, i1, t1,
  /// t2, t3, i2, g2; models::BodyFrames placed in W).
  Verdict Classify(const std::array<Eigen::Isometry3d, 7>& X_WB,
                   const AllowedContacts& allowed);

  /// One shape in W: a capsule (segment p0–p1, radius r; a sphere when
  /// p0 = p1) or a box (centre p0, axes R, half extents h).
  struct Shape {
    bool box{false};
    Eigen::Vector3d p0{Eigen::Vector3d::Zero()};
    Eigen::Vector3d p1{Eigen::Vector3d::Zero()};
    double r{0};
    Eigen::Matrix3d R{Eigen::Matrix3d::Identity()};
    Eigen::Vector3d h{Eigen::Vector3d::Zero()};
  };
  /// Signed distance bound between two shapes: > kFreeGap apart by at least
  /// that; otherwise their distance, ≤ 0 touching or overlapping (then
  /// −depth: the overlap of a box pair, the part of a capsule's radius
  /// within the other shape).
  static double Gap(const Shape& a, const Shape& b);

  /// A geom's shapes: `outer` and, for a cylinder, `box` (its bounding
  /// box) contain it; `inner` and, for a cylinder, `inner_box` lie inside.
  struct Bounds {
    Shape outer, box, inner, inner_box;
    bool cylinder{false};
  };

 private:
  struct RobotPart {
    int body{0};
    int gripper{0};
    bool box{false};
    Eigen::Isometry3d X_BG{Eigen::Isometry3d::Identity()};
    double radius{0}, half_length{0};               // cylinder
    Eigen::Vector3d half{Eigen::Vector3d::Zero()};  // box
  };
  struct TrussObject {
    int member{-1};  // member index, −1 for a linker
    Bounds bounds;
  };
  struct Placed {
    Bounds bounds;
    Eigen::Vector3d lo, hi;  // the outer shape's bounding box
  };
  static Verdict PairVerdict(const Bounds& a, const Bounds& b);

  void Place(const std::array<Eigen::Isometry3d, 7>& X_WB);
  Verdict Ground() const;
  Verdict Self() const;
  Verdict Truss(const AllowedContacts& allowed);

  std::vector<RobotPart> parts_;
  std::vector<std::pair<int, int>> self_pairs_;
  std::vector<TrussObject> objects_;
  // the objects' outer bounding boxes, one array per coordinate, so that the
  // scan over them vectorises
  std::array<std::vector<double>, 3> lo_, hi_;
  double ground_{0};
  std::vector<Placed> placed_;
  std::vector<int> near_;  // scratch: objects near the robot
};

}  // namespace climb::planner
