#include "sim/scene.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "sim/world.h"

namespace climb::sim {
namespace {

models::Truss Frame() {
  models::Truss t;
  t.linkers.push_back(
      {"l0", {0, 0, 2.0}, models::LinkerShape::kBox, {0.05, 0.05, 0.05}});
  t.linkers.push_back(
      {"l1", {1.4, 0, 2.0}, models::LinkerShape::kSphere, {0.06, 0.06, 0.06}});
  t.members.push_back({"m0", {0, 0, 0.1}, {0, 0, 1.95}, 0.025});
  t.members.push_back({"m1", {1.4, 0, 0.1}, {1.4, 0, 1.94}, 0.03});
  t.members.push_back({"m2", {0.05, 0, 2.0}, {1.34, 0, 2.0}, 0.02});
  t.ground_height = -0.05;
  return t;
}

models::RobotPlacement Start() {
  models::RobotPlacement p;
  p.member = "m0";
  p.s = 0.8;
  p.angle = 0.0;
  return p;
}

TEST(BuildScene, MembersAndLinkersBecomeGeomsAtTheirPoses) {
  World w(BuildScene(Frame(), Start()));
  const mjModel* m = w.model();
  const int g = mj_name2id(m, mjOBJ_GEOM, "member:m2");
  ASSERT_GE(g, 0);
  // a cylinder from a to b: centre at the midpoint, half-length = L/2
  EXPECT_NEAR(w.data()->geom_xpos[3 * g], 0.5 * (0.05 + 1.34), 1e-9);
  EXPECT_NEAR(m->geom_size[3 * g], 0.02, 1e-12);
  EXPECT_NEAR(m->geom_size[3 * g + 1], 0.5 * 1.29, 1e-9);
  const int s = mj_name2id(m, mjOBJ_GEOM, "linker:l1");
  ASSERT_GE(s, 0);
  // sphere linkers are icosphere meshes (see BuildScene)
  EXPECT_EQ(m->geom_type[s], mjGEOM_MESH);
  const int ground = mj_name2id(m, mjOBJ_GEOM, "ground");
  EXPECT_NEAR(w.data()->geom_xpos[3 * ground + 2], -0.05, 1e-12);
  EXPECT_GE(mj_name2id(m, mjOBJ_CAMERA, "overview"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_CAMERA, "front"), 0);
  EXPECT_EQ(w.MemberIds(), (std::vector<std::string>{"m0", "m1", "m2"}));
}

TEST(BuildScene, GripperTwoPlacementPutsG2OnTheMember) {
  models::RobotPlacement p = Start();
  p.gripper = 2;
  p.member = "m2";
  p.s = 0.6;
  p.angle = 0.0;  // robot stands up above the horizontal member
  World w(BuildScene(Frame(), p));
  const Eigen::Isometry3d X_WG =
      models::GraspFrame(Frame().MemberById("m2"), 0.6, 0.0);
  EXPECT_LT((w.GraspPose(2).translation() - X_WG.translation()).norm(), 1e-9);
  EXPECT_TRUE(w.GraspPose(2).linear().isApprox(X_WG.linear(), 1e-9));
  EXPECT_EQ(w.HeldMember(2).value_or(""), "m2");
  EXPECT_TRUE(w.WeldActive(2));
  EXPECT_FALSE(w.WeldActive(1));
}

TEST(BuildScene, RejectsBadPlacement) {
  models::RobotPlacement p = Start();
  p.member = "m9";
  try {
    BuildScene(Frame(), p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "'m9' does not exist; the truss has: m0, m1, m2"),
              std::string::npos)
        << e.what();
  }
  p = Start();
  p.s = 5.0;
  EXPECT_THROW(BuildScene(Frame(), p), std::invalid_argument);
  p = Start();
  p.gripper = 3;
  EXPECT_THROW(BuildScene(Frame(), p), std::invalid_argument);
  SceneOptions o;
  o.timestep = -1;
  EXPECT_THROW(BuildScene(Frame(), Start(), o), std::invalid_argument);
}

TEST(BuildScene, ExportedSceneLoadsInMujocoCompile) {
  // MuJoCo's own command-line compiler (Debian libmujoco-samples) must load
  // the file on its own, from its folder
  if (std::system("command -v mujoco-compile > /dev/null") != 0) {
    GTEST_SKIP() << "mujoco-compile not installed (libmujoco-samples)";
  }
  const auto dir = std::filesystem::temp_directory_path() / "climb_scene_test";
  std::filesystem::create_directories(dir);
  const auto xml = dir / "scene.xml";
  std::ofstream(xml) << BuildScene(Frame(), Start());
  const auto mjb = dir / "scene.mjb";
  std::filesystem::remove(mjb);
  const std::string cmd = "mujoco-compile " + xml.string() + " " +
                          mjb.string() + " > " + (dir / "log.txt").string() +
                          " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(std::filesystem::exists(mjb));
  std::filesystem::remove_all(dir);
}

TEST(BuildScene, ExportedSceneHangsInPlainMujoco) {
  // without World (no contact filter, no re-anchoring), the file alone keeps
  // the robot hanging from its start weld: what a user sees in mujoco-simulate
  const std::string xml = BuildScene(Frame(), Start());
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  mj_makeEmptyFileVFS(vfs.get(), "s.xml", static_cast<int>(xml.size()));
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "s.xml")], xml.data(),
              xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML("s.xml", vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  ASSERT_NE(m, nullptr) << error;
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  const int site = mj_name2id(m, mjOBJ_SITE, "grasp1");
  const Eigen::Vector3d p0(d->site_xpos[3 * site], d->site_xpos[3 * site + 1],
                           d->site_xpos[3 * site + 2]);
  double drift = 0;
  while (d->time < 3.0) {
    mj_step(m, d);
    const Eigen::Vector3d p(d->site_xpos[3 * site], d->site_xpos[3 * site + 1],
                            d->site_xpos[3 * site + 2]);
    drift = std::max(drift, (p - p0).norm());
  }
  // same bound as the World test: the soft weld sags < 2 mm
  EXPECT_LT(drift, 2e-3);
  for (int i = 0; i < mjNWARNING; ++i) EXPECT_EQ(d->warning[i].number, 0) << i;
  mj_deleteData(d);
  mj_deleteModel(m);
}

}  // namespace
}  // namespace climb::sim
