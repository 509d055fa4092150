#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace climb::models {

/// Joint vector of Climbot-5D, in the order of the chain from gripper 1:
/// (i1, t1, t2, t3, i2), radians; q = 0 is the straight pose.
using JointVector = Eigen::Matrix<double, 5, 1>;

/// One row of a standard Denavit–Hartenberg table. Joint i's DH angle is
/// θ_i = q_i + theta_offset.
struct DhRow {
  double d{0};
  double a{0};
  double alpha{0};
  double theta_offset{0};
};

struct JointLimit {
  bool limited{true};
  double lower{0};      // rad
  double upper{0};      // rad
  double max_speed{0};  // rad/s
};

/// Climbot-5D (G1-I1-T1-T2-T3-I2-G2), the one source of truth for its
/// kinematics, dynamics and the MJCF generated from them. Values are from the
/// robot's lab code (see shared/platform-notes.md); where the lab gives a
/// range, the choice is noted.
struct ClimbotParams {
  /// Grasp centre of G1 (frame 0) to grasp centre of G2 (frame 5).
  std::array<DhRow, 5> dh{{
      {0.3407, 0.0, M_PI / 2, 0.0},
      {0.0, 0.2932, 0.0, M_PI / 2},
      {0.0, 0.2932, 0.0, 0.0},
      {0.0, 0.0, M_PI / 2, M_PI / 2},
      {0.3407, 0.0, 0.0, 0.0},
  }};
  std::array<std::string, 5> joint_names{{"i1", "t1", "t2", "t3", "i2"}};
  /// I joints are unlimited in the lab model; T joints ±2.07 rad; ~1.05 rad/s.
  std::array<JointLimit, 5> limits{{
      {false, -M_PI, M_PI, 1.05},
      {true, -2.07, 2.07, 1.05},
      {true, -2.07, 2.07, 1.05},
      {true, -2.07, 2.07, 1.05},
      {false, -M_PI, M_PI, 1.05},
  }};

  // gripper: two fingers with 0..finger_stroke travel each (metres); the
  // graspable pole diameters (the lab quotes roughly 40–80 mm)
  double finger_stroke{0.040};
  double min_pole_diameter{0.040};
  double max_pole_diameter{0.080};

  // module masses (kg) and outer diameters (m; the lab gives 85–100 mm)
  double gripper_mass{2.8};
  double i_module_mass{1.78};
  double t_module_mass{2.26};
  double gripper_diameter{0.100};
  double i_module_diameter{0.090};
  double t_module_diameter{0.085};

  // actuation (assumed: the lab code has no gains). kp keeps the static sag
  // of the worst cantilever (~61 N·m at t1) under 0.02 rad.
  double t_kp{4000.0};               // N·m/rad
  double i_kp{1000.0};               // N·m/rad
  double t_force_limit{150.0};       // N·m
  double i_force_limit{60.0};        // N·m
  double t_damping{60.0};            // N·m·s/rad
  double i_damping{15.0};            // N·m·s/rad
  double armature{0.1};              // kg·m², reflected rotor inertia
  double finger_kp{2000.0};          // N/m
  double finger_force_limit{200.0};  // N

  /// Distance between the grasp centres in the straight pose (1.2678 m).
  double StraightLength() const;
  /// Total robot mass (kg).
  double TotalMass() const;
};

/// The pose of DH frame i (i = 0..5) in frame 0 for joint vector q.
Eigen::Isometry3d DhFrame(const ClimbotParams& params, const JointVector& q,
                          int i);

/// The fixed tool rotation that turns DH frame 5 into the grasp frame of G2,
/// so that both grasp frames share one convention: x along the pole, z from
/// the pole into the robot. X_5G2 = Rx(π).
Eigen::Isometry3d ToolTransform();

/// The frames of the MJCF bodies g1, i1, t1, t2, t3, i2, g2 (index 0..6) in
/// G1's grasp frame for joint vector q: g1 is G1's grasp frame, body k
/// (1..5) is DH frame k−1 turned by joint k−1's DH angle, g2 is G2's grasp
/// frame. The planner places its collision primitives with them.
std::array<Eigen::Isometry3d, 7> BodyFrames(const ClimbotParams& params,
                                            const JointVector& q);

/// X_G1G2: pose of gripper 2's grasp frame in gripper 1's (DH frames 0..5
/// followed by ToolTransform()).
Eigen::Isometry3d ForwardKinematics(const ClimbotParams& params,
                                    const JointVector& q);

/// MJCF options for the robot.
struct ClimbotMjcfOptions {
  /// Pose of G1's grasp frame in W at qpos0 (the robot's reference pose).
  Eigen::Isometry3d X_WG1{Eigen::Isometry3d::Identity()};
  /// Which gripper's weld is active at load (1 or 2; 0 for none).
  int active_gripper{1};
  /// Weld stiffness (MuJoCo solref time constant, s; ≥ 2 × timestep).
  double weld_timeconst{0.005};
};

/// The MJCF fragments of the robot: `worldbody` goes inside <worldbody>,
/// `actuator` inside <actuator>, `equality` inside <equality>, `defaults`
/// inside <default>. Bodies g1 i1 t1 t2 t3 i2 g2; hinge joints i1..i2
/// (q = 0 straight); finger slide joints g{1,2}_finger_{a,b} (0 = open);
/// sites grasp1 / grasp2 at the grasp centres; welds grip1 / grip2 between
/// the world and each gripper body. Geom classes: "robot".
struct ClimbotMjcf {
  std::string defaults;
  std::string worldbody;
  std::string actuator;
  std::string equality;
};
ClimbotMjcf BuildClimbotMjcf(const ClimbotParams& params,
                             const ClimbotMjcfOptions& options);

/// Names used in the MJCF, so sim/ and tests don't spell them twice.
std::string GripperBodyName(int gripper);              // "g1", "g2"
std::string GraspSiteName(int gripper);                // "grasp1", "grasp2"
std::string WeldName(int gripper);                     // "grip1", "grip2"
std::string FingerJointName(int gripper, int finger);  // "g1_finger_a"
std::string FingerActuatorName(int gripper, int finger);

/// Formats a pose as MJCF pos="..." quat="..." attributes (w-first quaternion).
std::string MjcfPoseAttributes(const Eigen::Isometry3d& X);

/// Where the robot starts: `gripper` (1 or 2) holds `member` at `s` metres
/// from its end a, at `angle` radians around its axis (GraspFrame),
/// with every joint at 0 (straight).
struct RobotPlacement {
  std::string member;
  double s{0.0};
  double angle{0.0};
  int gripper{1};
};

}  // namespace climb::models
