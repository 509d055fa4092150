#include "models/climbot.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <random>

namespace climb::models {
namespace {

// A minimal MJCF around the generated robot (no truss), no gravity.
std::string RobotOnlyMjcf(const ClimbotParams& p,
                          const Eigen::Isometry3d& X_WG1) {
  ClimbotMjcfOptions o;
  o.X_WG1 = X_WG1;
  o.active_gripper = 0;
  const ClimbotMjcf r = BuildClimbotMjcf(p, o);
  return "<mujoco><compiler angle=\"radian\" autolimits=\"true\"/>"
         "<option gravity=\"0 0 0\"/><default>" +
         r.defaults + "</default><worldbody>" + r.worldbody +
         "</worldbody><actuator>" + r.actuator + "</actuator><equality>" +
         r.equality + "</equality></mujoco>";
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

std::unique_ptr<mjModel, ModelDeleter> Compile(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  mj_makeEmptyFileVFS(vfs.get(), "robot.xml", static_cast<int>(xml.size()));
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "robot.xml")], xml.data(),
              xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML("robot.xml", vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  EXPECT_NE(m, nullptr) << error;
  return std::unique_ptr<mjModel, ModelDeleter>(m);
}

Eigen::Isometry3d SitePose(const mjModel* m, const mjData* d,
                           const char* name) {
  const int s = mj_name2id(m, mjOBJ_SITE, name);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    X.translation()[r] = d->site_xpos[3 * s + r];
    for (int c = 0; c < 3; ++c)
      X.linear()(r, c) = d->site_xmat[9 * s + 3 * r + c];
  }
  return X;
}

TEST(Climbot, StraightPoseMatchesLabLength) {
  const ClimbotParams p;
  // platform-notes: grasp centre to grasp centre 1.2678 m (2·0.3407 + 2·0.2932)
  EXPECT_NEAR(p.StraightLength(), 1.2678, 1e-12);
  // straight: G2 on G1's z axis, facing back (x along the pole reversed)
  const Eigen::Isometry3d X = ForwardKinematics(p, JointVector::Zero());
  EXPECT_TRUE(X.translation().isApprox(Eigen::Vector3d(0, 0, 1.2678), 1e-12));
  const Eigen::Matrix3d R_expected = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  EXPECT_TRUE(X.linear().isApprox(R_expected, 1e-12));
  EXPECT_NEAR(p.TotalMass(), 15.94, 1e-12);
}

TEST(Climbot, FoldedPoseHasKnownGeometry) {
  // t1 = t2 = t3 = 0 except t2 = π/2: the chain bends once by 90° in the
  // plane of G1's x and z; G2 lies 0.3407 + 0.2932 up and 0.2932 + 0.3407
  // along −x (the DH x axis of frame 2 turned by +90° about −y)
  const ClimbotParams p;
  JointVector q = JointVector::Zero();
  q[2] = M_PI / 2;
  const Eigen::Vector3d p_G1G2 = ForwardKinematics(p, q).translation();
  EXPECT_NEAR(p_G1G2.y(), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(p_G1G2.x()), 0.2932 + 0.3407, 1e-12);
  EXPECT_NEAR(p_G1G2.z(), 0.3407 + 0.2932, 1e-12);
}

TEST(Climbot, MjcfGraspSitesMatchDhForwardKinematics) {
  const ClimbotParams p;
  // an arbitrary base pose, so the comparison is not only at the identity
  Eigen::Isometry3d X_WG1 = Eigen::Isometry3d::Identity();
  X_WG1.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())
                       .toRotationMatrix();
  X_WG1.translation() = Eigen::Vector3d(0.3, -1.2, 1.7);
  auto m = Compile(RobotOnlyMjcf(p, X_WG1));
  ASSERT_TRUE(m);
  std::unique_ptr<mjData, DataDeleter> d(mj_makeData(m.get()));
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    JointVector q;
    for (int j = 0; j < 5; ++j) {
      const JointLimit& l = p.limits[j];
      const double u = static_cast<double>(rng() >> 11) / 9007199254740992.0;
      q[j] = l.lower + u * (l.upper - l.lower);
      const int jid =
          mj_name2id(m.get(), mjOBJ_JOINT, p.joint_names[j].c_str());
      ASSERT_GE(jid, 0);
      d->qpos[m->jnt_qposadr[jid]] = q[j];
    }
    mj_kinematics(m.get(), d.get());
    const Eigen::Isometry3d X_G1G2 =
        SitePose(m.get(), d.get(), "grasp1").inverse() *
        SitePose(m.get(), d.get(), "grasp2");
    const Eigen::Isometry3d X_dh = ForwardKinematics(p, q);
    // both are products of ≤ 8 rotations in double precision (~1e-15 each);
    // the bound is 1e-6 m and 1e-6 rad
    EXPECT_LT((X_G1G2.translation() - X_dh.translation()).norm(), 1e-6)
        << trial;
    const double angle =
        Eigen::AngleAxisd(X_G1G2.linear().transpose() * X_dh.linear()).angle();
    EXPECT_LT(angle, 1e-6) << trial;
  }
  // the free root puts G1's grasp centre where we asked
  mj_kinematics(m.get(), d.get());
  EXPECT_LT(
      (SitePose(m.get(), d.get(), "grasp1").translation() - X_WG1.translation())
          .norm(),
      1e-9);
}

TEST(Climbot, MjcfCarriesLimitsMassesAndActuators) {
  const ClimbotParams p;
  auto m = Compile(RobotOnlyMjcf(p, Eigen::Isometry3d::Identity()));
  ASSERT_TRUE(m);
  // joint limits: T limited to ±2.07 rad, I unlimited
  for (int j = 0; j < 5; ++j) {
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, p.joint_names[j].c_str());
    EXPECT_EQ(m->jnt_limited[id] != 0, p.limits[j].limited) << p.joint_names[j];
    if (p.limits[j].limited) {
      EXPECT_DOUBLE_EQ(m->jnt_range[2 * id], p.limits[j].lower);
      EXPECT_DOUBLE_EQ(m->jnt_range[2 * id + 1], p.limits[j].upper);
    }
    const int a = mj_name2id(m.get(), mjOBJ_ACTUATOR, p.joint_names[j].c_str());
    ASSERT_GE(a, 0);
    EXPECT_TRUE(m->actuator_forcelimited[a]);
  }
  // module masses sum to the robot's mass (the body 0 is the world)
  double mass = 0;
  for (int b = 1; b < m->nbody; ++b) mass += m->body_mass[b];
  EXPECT_NEAR(mass, p.TotalMass(), 1e-9);
  EXPECT_NEAR(m->body_mass[mj_name2id(m.get(), mjOBJ_BODY, "t2")],
              p.t_module_mass, 1e-12);
  EXPECT_NEAR(m->body_mass[mj_name2id(m.get(), mjOBJ_BODY, "i1")],
              p.i_module_mass, 1e-12);
  // two welds, one per gripper, and four finger actuators
  EXPECT_EQ(m->neq, 2);
  EXPECT_EQ(m->nu, 9);
  EXPECT_GE(mj_name2id(m.get(), mjOBJ_JOINT, "g2_finger_b"), 0);
}

}  // namespace
}  // namespace climb::models
