#pragma once

#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/climbot.h"

struct mjModel_;
struct mjData_;

namespace climb::sim {

/// A MuJoCo error (load failure or a runtime error), with MuJoCo's message.
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The version of the MuJoCo library in use ("2.2.2").
std::string MujocoVersion();

/// An unplanned robot–truss contact reported by World::RobotTrussContacts.
struct RobotContact {
  std::string robot_geom;    // e.g. "t2_link"
  std::string truss_object;  // member or linker id, or "ground"
  bool is_member{false};
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};  // contact point
  double penetration{0.0};  // metres, > 0 when the geoms overlap
  /// 1 or 2 when robot_geom is part of that gripper (fingers included), else 0.
  int gripper{0};
};

/// A robot collision geom as MuJoCo compiled it, in the frame of the chain
/// body it moves with, for a collision model of the robot's own.
struct RobotGeomShape {
  enum class Type { kCylinder, kBox, kOther };
  std::string name;  // e.g. "t2_link"
  /// 0 = g1, 1..5 = i1, t1, t2, t3, i2, 6 = g2 (models::BodyFrames); a
  /// finger's geoms belong to its gripper's body, at the fingers' opening
  /// when RobotGeomShapes() was called.
  int body{0};
  int gripper{0};  // 1 or 2 for a gripper's geoms (fingers included), else 0
  Type type{Type::kOther};
  /// MuJoCo's geom size: (radius, half-length, −) for a cylinder (its axis
  /// is the geom's z), half extents for a box.
  Eigen::Vector3d size{Eigen::Vector3d::Zero()};
  Eigen::Isometry3d X_BG{Eigen::Isometry3d::Identity()};
};

/// Owns a compiled scene (mjModel) and its state (mjData). Built from MJCF
/// text of BuildScene (or any MJCF with the same names). MuJoCo's error and
/// warning handlers are replaced process-wide: errors throw MujocoError.
/// Not copyable; movable.
class World {
 public:
  /// Compiles `mjcf`; `name` is used in error messages. Throws MujocoError
  /// with MuJoCo's message (which ends with the element and line).
  explicit World(const std::string& mjcf,
                 const std::string& name = "scene.xml");
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const mjModel_* model() const { return model_.get(); }
  mjData_* data() { return data_.get(); }
  const mjData_* data() const { return data_.get(); }

  double time() const;
  double timestep() const;
  /// Advances the simulation by n steps of the model's timestep.
  void Step(int n = 1);
  /// Recomputes positions, contacts and forces without advancing time.
  void Forward();

  bool has_robot() const { return robot_.present; }
  /// Joint positions (i1, t1, t2, t3, i2), radians.
  models::JointVector JointPositions() const;
  /// Sets the joint positions (and zero velocities) directly, e.g. for
  /// kinematics checks; call Forward() to update poses.
  void SetJointPositions(const models::JointVector& q);
  /// Places the robot's root (gripper 1's body, whose origin and axes are its
  /// grasp frame) at X_WG1 with zero velocity, e.g. to check a configuration
  /// held by gripper 2; call Forward() or UpdateCollisions() afterwards.
  void SetRootPose(const Eigen::Isometry3d& X_WG1);
  /// Recomputes poses and contacts only (mj_kinematics + mj_collision, no
  /// dynamics): the cheap update for collision queries such as
  /// RobotTrussContacts() and SelfContacts() at a set configuration.
  void UpdateCollisions();
  /// Gravity compensation of the five joints (off by default): before every
  /// step each joint gets, on top of its position servo, the torque that
  /// holds the robot still against gravity while the welded gripper carries
  /// it (the feed-forward term of an industrial joint controller; without it
  /// the servos sag ~0.02 rad, ~25 mm at the far gripper). The torque is
  /// clamped to the actuator's force range. With both or neither gripper
  /// welded nothing is added.
  void SetGravityCompensation(bool on);
  bool gravity_compensation() const { return gravity_compensation_; }
  /// The torques the last step added (N·m, zero when off).
  const models::JointVector& compensation_torques() const {
    return compensation_;
  }

  /// Position-actuator targets of the five joints.
  void SetJointTargets(const models::JointVector& q);
  models::JointVector JointTargets() const;
  /// The five position servos' torques after the last step (N·m, within
  /// their force ranges; gravity compensation is not included).
  models::JointVector ServoTorques() const;

  /// X_WG: pose of gripper g's grasp site (g = 1 or 2) in W.
  Eigen::Isometry3d GraspPose(int gripper) const;
  /// Pose of a named site in W; throws std::invalid_argument if unknown.
  Eigen::Isometry3d SitePose(const std::string& site) const;

  /// Welds gripper g where it is now, or at X_WG when given (its grasp
  /// frame's pose in W: the soft weld then pulls it there within ~0.05 s):
  /// rewrites its weld's relative pose, enables it, records `member_id` as
  /// held (contacts between this gripper and that member are then ignored)
  /// and closes the fingers onto the member's radius. Throws
  /// std::invalid_argument for an unknown gripper or member.
  void Grasp(int gripper, const std::string& member_id,
             const std::optional<Eigen::Isometry3d>& X_WG = std::nullopt);
  /// Disables gripper g's weld and opens its fingers.
  void Release(int gripper);
  /// Contacts between gripper g (its geoms, fingers included) and member
  /// `member_id` are not generated at all, as for a held member but with no
  /// weld; "" ends that. For collision queries that allow a contact (the
  /// planner's base gripper on its member): MuJoCo then skips the pair's
  /// narrow phase. Throws std::invalid_argument for an unknown gripper or
  /// member.
  void IgnoreContacts(int gripper, const std::string& member_id);
  /// Whether the contact filter drops geom pairs whose bounding capsules
  /// are apart before MuJoCo's narrow phase (on by default). The capsules
  /// contain the geoms, so this changes no contact; it saves libccd's MPR
  /// for pairs within each other's bounding spheres but not near (a 1 m
  /// member's sphere is 1 m wide). Off is for checking exactly that.
  void SetCapsulePrefilter(bool on) { capsule_prefilter_ = on; }
  /// The member gripper g holds, if any (empty optional when released).
  std::optional<std::string> HeldMember(int gripper) const;
  bool WeldActive(int gripper) const;

  /// Robot–truss contacts in the current state, other than between a
  /// gripper and the member it holds (those are filtered out of the physics
  /// too). Call after Step() or Forward().
  std::vector<RobotContact> RobotTrussContacts() const;
  /// Robot–robot contacts (pairs of geom names).
  std::vector<std::pair<std::string, std::string>> SelfContacts() const;

  /// The robot's collision geoms at the present state (after Forward() or
  /// UpdateCollisions()), in geom order; empty without a robot.
  std::vector<RobotGeomShape> RobotGeomShapes() const;
  /// The pairs of them (indices into RobotGeomShapes()) that MuJoCo's
  /// contact filter lets collide: contype/conaffinity, not one body, not
  /// parent and child.
  std::vector<std::pair<int, int>> RobotSelfPairs() const;

  /// Whether the last collision update filled MuJoCo's contact buffer
  /// (then contacts may be missing).
  bool ContactBufferFull() const;

  /// MuJoCo warnings raised since construction (counts by kind, then the
  /// messages that the warning handler received).
  std::vector<std::string> Warnings() const;

  /// Member ids in the scene, in geom order.
  std::vector<std::string> MemberIds() const;

  /// What a MuJoCo geom is part of.
  enum class GeomKind : unsigned char {
    kOther,
    kGround,
    kMember,
    kLinker,
    kGripper1,
    kGripper2,
    kRobot
  };
  struct GeomInfo {
    GeomKind kind{GeomKind::kOther};
    /// Member index (order of MemberIds()) for kMember, linker index (scene
    /// order) for kLinker, MuJoCo body id for robot parts, −1 otherwise.
    int index{-1};
  };
  /// Classification of geom `geom_id`; kOther for an out-of-range id.
  GeomInfo Geom(int geom_id) const;
  static bool IsRobotKind(GeomKind kind);  // robot body or either gripper
  static bool IsTrussKind(GeomKind kind);  // member, linker or ground

 private:
  friend int ContactFilterTrampoline(const mjModel_*, mjData_*, int, int);
  bool RejectPair(int geom1, int geom2) const;
  void Classify();
  void ClassifyGeoms();
  void DetectHeldMembers();
  void ApplyGravityCompensation();
  int Joint(const std::string& name) const;
  /// Index 0..6 of the chain body that moves geom `geom`, −1 for none.
  int ChainBody(int geom) const;

  struct ModelDeleter {
    void operator()(mjModel_* m) const;
  };
  struct DataDeleter {
    void operator()(mjData_* d) const;
  };
  std::unique_ptr<mjModel_, ModelDeleter> model_;
  std::unique_ptr<mjData_, DataDeleter> data_;

  struct Robot {
    bool present{false};
    std::array<int, 5> qpos{};      // qpos address of each joint
    std::array<int, 5> dof{};       // dof address
    std::array<int, 5> actuator{};  // actuator index
    std::array<std::array<int, 2>, 2> finger_actuator{};
    std::array<int, 2> gripper_body{};
    std::array<int, 2> grasp_site{};
    std::array<int, 2> weld{};
    int root_qpos{-1};  // qpos address of the free joint of g1, if any
    int root_dof{-1};   // its dof address
    /// MuJoCo body ids of g1, i1, t1, t2, t3, i2, g2
    std::array<int, 7> chain_body{};
    double finger_stroke{0.04};
  } robot_;
  std::vector<GeomKind> geom_kind_;
  std::vector<int> geom_member_;  // member index per geom, −1 otherwise
  std::vector<int> geom_linker_;  // linker index per geom, −1 otherwise
  std::vector<std::string> member_ids_;
  std::vector<double> member_radius_;
  std::array<int, 2> held_{{-1, -1}};     // member index per gripper
  std::array<int, 2> ignored_{{-1, -1}};  // IgnoreContacts, per gripper
  bool capsule_prefilter_ = true;         // SetCapsulePrefilter
  bool gravity_compensation_{false};
  models::JointVector compensation_{models::JointVector::Zero()};
};

/// Time-stamped joint waypoints (t strictly increasing, seconds from the
/// start of the trajectory). Sample() interpolates linearly and holds the end
/// values outside [t.front(), t.back()].
struct JointTrajectory {
  std::vector<double> t;
  std::vector<models::JointVector> q;

  /// Throws std::invalid_argument naming the waypoint that breaks a rule.
  void Validate() const;
  models::JointVector Sample(double time) const;
  double Duration() const { return t.empty() ? 0.0 : t.back() - t.front(); }
};

struct TrackingOptions {
  double settle_time{0.5};  // s held at the final waypoint after the end
};

struct TrackingSummary {
  double duration{0};  // simulated seconds
  int steps{0};
  double max_error{0};    // max over time of max |q − q_ref|, rad
  double final_error{0};  // at the end of the settle time, rad
  double wall_seconds{0};
  bool stopped{false};  // the monitor ended it early
};

/// Called after every physics step with the reference the joints should be
/// at; returning false stops the tracking there.
using TrackingMonitor = std::function<bool(const models::JointVector& q_ref)>;

/// Drives the position actuators along `trajectory` from the world's current
/// time, then holds the last waypoint for options.settle_time (or until
/// `monitor` returns false: then summary.stopped is set).
TrackingSummary FollowTrajectory(
    World& world, const JointTrajectory& trajectory,
    const TrackingOptions& options = TrackingOptions{},
    const TrackingMonitor& monitor = nullptr);

}  // namespace climb::sim
