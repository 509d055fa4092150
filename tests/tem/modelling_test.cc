#include "tem/modelling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "line_truss.h"
#include "tem/evaluation.h"
#include "tem/synthetic.h"

namespace climb::tem {
namespace {

// A square frame of four members between box linkers plus one diagonal,
// in the plane y = 0, members ending on the linkers' surfaces.
models::Truss Frame() {
  models::Truss t;
  const double h = 0.05;  // linker half size
  const auto linker = [&](const std::string& id, Eigen::Vector3d p) {
    models::Linker l;
    l.id = id;
    l.position = p;
    l.size = Eigen::Vector3d::Constant(h);
    t.linkers.push_back(l);
    return l;
  };
  const models::Linker A = linker("A", {-0.8, 0, 0.4});
  const models::Linker B = linker("B", {0.8, 0, 0.4});
  const models::Linker C = linker("C", {-0.8, 0, 1.9});
  const models::Linker D = linker("D", {0.8, 0, 1.9});
  const auto member = [&](const std::string& id, const models::Linker& p,
                          const models::Linker& q, double r) {
    models::Member m;
    m.id = id;
    const Eigen::Vector3d u = (q.position - p.position).normalized();
    m.a = p.SurfacePoint(u);
    m.b = q.SurfacePoint(-u);
    m.radius = r;
    t.members.push_back(m);
  };
  member("bottom", A, B, 0.025);
  member("left", A, C, 0.030);
  member("right", B, D, 0.030);
  member("top", C, D, 0.025);
  member("diagonal", B, C, 0.035);
  return t;
}

// the cloud of a one-sided scan from −y with 2 mm noise, occlusion gaps cut
// into three members
PointCloud FrameCloud(const models::Truss& truss) {
  SyntheticOptions o;
  o.noise = 0.002;
  o.gaps = {{0, 0.55, 0.61},   // bottom: 6 cm
            {1, 0.70, 0.76},   // left: 6 cm
            {4, 1.00, 1.04}};  // diagonal: 4 cm
  return SampleTrussCloud(truss, o);
}

// Initial modelling then TEM on FrameCloud at a working leaf; returns both
// evaluations.
std::pair<Evaluation, Evaluation> InitialAndTem(const models::Truss& truth,
                                                const PointCloud& cloud,
                                                double leaf) {
  InitialOptions io;
  io.leaf = leaf;
  const InitialResult initial = ModelInitial(cloud, io);
  EXPECT_EQ(initial.planes.size(), 1u);  // the ground
  if (!initial.planes.empty()) {
    EXPECT_NEAR(std::abs(initial.planes[0].coefficients[2]), 1.0, 1e-3);
  }
  EXPECT_EQ(initial.members.size(), initial.member_points.size());
  const TemResult tem =
      CompleteMembers(initial.cloud, initial.members, initial.member_points,
                      TemOptions{}, initial.normals);
  const EvaluationOptions eo;
  return {Evaluate(truth, initial.members, &cloud, eo),
          Evaluate(truth, tem.members, &cloud, eo)};
}

TEST(Modelling, InitialModelIsIncompleteAndTemRestoresLengths) {
  const models::Truss truth = Frame();
  const PointCloud cloud = FrameCloud(truth);
  // at the cloud's own ~5 mm spacing: every length within 1%
  const auto [before, after] = InitialAndTem(truth, cloud, 0.005);
  // the occlusion gaps split three members into pieces: the initial model
  // is incomplete (its longest pieces are well short)
  EXPECT_GE(before.split, 3u);
  ASSERT_TRUE(before.means && after.means);
  EXPECT_GT(before.means->mean_relative_length_error, 0.1);
  EXPECT_EQ(after.recall, 1.0);
  EXPECT_EQ(after.precision, 1.0);
  EXPECT_EQ(after.split, 0u);
  EXPECT_EQ(after.merged, 0u);
  for (const MemberError& e : after.members) {
    SCOPED_TRACE(e.true_id);
    ASSERT_TRUE(e.errors);
    // lengths within 1% (the target); the ends come from points
    // with 2 mm noise on a surface sampled every ~5 mm
    EXPECT_LT(e.errors->relative_length_error, 0.01);
    // the axis from RANSAC on a half cylinder: within 1° and 1 cm
    EXPECT_LT(e.errors->axis_angle, 1.0 * M_PI / 180);
    EXPECT_LT(e.errors->midpoint_distance, 0.01);
    EXPECT_LT(e.errors->radius_error, 0.005);
  }
  EXPECT_LT(after.means->mean_relative_length_error,
            before.means->mean_relative_length_error / 5);

  // at the default 1 cm working leaf, voxels that straddle a member and the
  // linker it meets at 43° (the diagonal) put centroids on both surfaces:
  // up to ~2 cm more at each such end, so 2.5% there. Elsewhere 1.5%: the
  // smoothing's surface (InitialOptions::smoothing_radius, 2 cm) may bend
  // a member's end onto the linker face it meets by up to ~1 cm (measured:
  // 0.04-0.47% with GCC, and 1.10% for the 1.5 m bottom member in the
  // clang sanitizer build, whose rounding differs)
  const auto [before10, after10] =
      InitialAndTem(truth, cloud, InitialOptions{}.leaf);
  EXPECT_EQ(after10.recall, 1.0);
  EXPECT_EQ(after10.precision, 1.0);
  EXPECT_EQ(after10.split, 0u);
  for (const MemberError& e : after10.members) {
    SCOPED_TRACE(e.true_id);
    ASSERT_TRUE(e.errors);
    EXPECT_LT(e.errors->relative_length_error,
              e.true_id == "diagonal" ? 0.025 : 0.015);
  }
}

TEST(Modelling, IsDeterministic) {
  const models::Truss truth = Frame();
  const PointCloud cloud = FrameCloud(truth);
  const InitialResult a = ModelInitial(cloud, InitialOptions{});
  const InitialResult b = ModelInitial(cloud, InitialOptions{});
  ASSERT_EQ(a.members.size(), b.members.size());
  for (size_t i = 0; i < a.members.size(); ++i) {
    EXPECT_EQ(a.members[i].a, b.members[i].a);
    EXPECT_EQ(a.members[i].b, b.members[i].b);
  }
}

// Smoothing (InitialOptions::smoothing_radius) must not bend a thin pole's
// geometry: a 44 mm pole seen from one side through 5 mm of noise is found
// on its MLS surface with its radius and axis. (Why smoothing is on: RANSAC
// found no ladder rung in voxel-fused Kinect maps without it; isotropic
// synthetic noise does not reproduce that, so it is measured on scans.)
TEST(Modelling, SmoothingFindsAThinPoleInNoise) {
  models::Truss t;
  t.members.push_back(
      models::Member{"rung", {-0.45, 0, 1}, {0.45, 0, 1}, 0.022});
  SyntheticOptions o;
  o.ground = false;
  o.noise = 0.005;
  const PointCloud cloud = SampleTrussCloud(t, o);
  InitialOptions smooth;
  smooth.max_planes = 0;
  const InitialResult r = ModelInitial(cloud, smooth);
  ASSERT_EQ(r.members.size(), 1u);
  const models::Member& m = r.members[0];
  // RANSAC's radius within its inlier threshold's share of the shell (5 mm);
  // the axis within 10 mm (the grasp tolerance) and 2° of the pole's
  EXPECT_NEAR(m.radius, 0.022, 0.005);
  EXPECT_LT(models::DistanceToAxis(Eigen::Vector3d(0, 0, 1), m), 0.01);
  EXPECT_GT(std::abs(m.Direction().x()), std::cos(2 * M_PI / 180));
}

// TEM on testing::LineTruss(linker_x) scanned from one side with `gaps`
// cut out.
TemResult TemOnLine(const std::vector<double>& linker_x,
                    const std::vector<SyntheticOptions::Gap>& gaps) {
  const models::Truss t = testing::LineTruss(linker_x);
  SyntheticOptions o;
  o.ground = false;
  o.gaps = gaps;
  const PointCloud cloud = SampleTrussCloud(t, o);
  InitialOptions initial;
  initial.max_planes = 0;
  const InitialResult r = ModelInitial(cloud, initial);
  return CompleteMembers(r.cloud, r.members, r.member_points, TemOptions{},
                         r.normals);
}

TEST(TemBridging, AGapTheScanNeverSawIsBridged) {
  // 0.25 m of a 1.5 m member without a point (out of view)
  const TemResult r = TemOnLine({-0.8, 0.8}, {{0, 0.6, 0.85}});
  ASSERT_EQ(r.members.size(), 1u);
  // the ends where the surface ends: within a density bin (20 mm)
  EXPECT_NEAR(r.members[0].Length(), 1.5, 0.04);
}

TEST(TemBridging, ALinkerBetweenCollinearMembersIsNotBridged) {
  // the linker at x = 0 is seen: its faces leave points in the 0.1 m gap
  const TemResult r = TemOnLine({-1.0, 0.0, 1.0}, {});
  ASSERT_EQ(r.members.size(), 2u);
  for (const models::Member& m : r.members) EXPECT_NEAR(m.Length(), 0.9, 0.04);
}

TEST(Modelling, EmptyCloudGivesNoMembersWithAReason) {
  const InitialResult r = ModelInitial(PointCloud{}, InitialOptions{});
  EXPECT_TRUE(r.members.empty());
  EXPECT_EQ(r.stop_reason, "the cloud is empty");
  const TemResult t =
      CompleteMembers(r.cloud, r.members, r.member_points, TemOptions{});
  EXPECT_TRUE(t.members.empty());
}

TEST(Modelling, CloudWithoutCylindersGivesNoMembers) {
  // only a ground patch and a box: planes, no cylinder
  models::Truss t = Frame();
  t.members.clear();
  t.members.push_back(
      models::Member{"dummy", {0, 0, 0.5}, {0.01, 0, 0.5}, 0.001});
  SyntheticOptions o;
  o.view = Eigen::Vector3d::Zero();
  PointCloud cloud = SampleTrussCloud(t, o);
  const InitialResult r = ModelInitial(cloud, InitialOptions{});
  EXPECT_TRUE(r.members.empty());
  EXPECT_FALSE(r.stop_reason.empty());
}

// A band of ground 0.8 m wide and 5 m long on a 5 mm grid (1 mm noise),
// its length at `angle` to x, and the frame above it.
PointCloud GroundBand(double angle) {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  const Eigen::Vector2d along(std::cos(angle), std::sin(angle));
  const Eigen::Vector2d across(-along.y(), along.x());
  PointCloud cloud = SampleTrussCloud(Frame(), [] {
    SyntheticOptions o;
    o.ground = false;
    return o;
  }());
  for (double s = -2.5; s < 2.5; s += 0.005)
    for (double w = -0.4; w < 0.4; w += 0.005) {
      const Eigen::Vector2d p = s * along + w * across;
      cloud.points.emplace_back(p.x(), p.y(), noise(rng));
    }
  return cloud;
}

TEST(Modelling, TheGroundIsAPlaneWhicheverWayItsBandRuns) {
  // a band's convex hull is the band, whatever its direction: it fills
  // nearly all of it (the 5 cm cells along its border are partly outside,
  // 2 × 0.05 / 0.8 of it at most). A bounding rectangle drawn along the
  // plane's axes holds a diagonal band in a third of its area, and the
  // fill test (0.5) then kept the ground.
  for (const double angle : {0.0, 0.5, M_PI / 4}) {
    const InitialResult r = ModelInitial(GroundBand(angle), InitialOptions{});
    ASSERT_EQ(r.planes.size(), 1u) << "angle " << angle;
    EXPECT_NEAR(std::abs(r.planes[0].coefficients[2]), 1.0, 1e-3);
    EXPECT_GT(r.planes[0].fill, 0.85) << "angle " << angle;
    EXPECT_EQ(r.members.size(), 5u) << "angle " << angle;
  }
}

TEST(Modelling, ATrussFaceIsNotAPlane) {
  // the frame alone, seen from −y: the members' front strips are coplanar
  // within the plane threshold and hold most points, but fill a fifth of
  // the frame's hull (five strips ~6 cm wide across a 1.6 × 1.5 m face)
  SyntheticOptions o;
  o.ground = false;
  const InitialResult r =
      ModelInitial(SampleTrussCloud(Frame(), o), InitialOptions{});
  EXPECT_TRUE(r.planes.empty());
  EXPECT_EQ(r.members.size(), 5u);
}

// A 0.3 m pole (radius 2 cm) beside a 0.6 m crate whose faces hold 21600
// points, both on 1 cm grids: the pole's 340 working points are 1.6% of
// the cloud.
PointCloud PoleBesideACrate() {
  PointCloud cloud;
  const double step = 0.01;
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const double level = face % 2 ? 0.6 : 0.0;
    for (double a = 0; a < 0.6; a += step)
      for (double b = 0; b < 0.6; b += step) {
        Eigen::Vector3d p;
        p[axis] = level;
        p[(axis + 1) % 3] = a;
        p[(axis + 2) % 3] = b;
        cloud.points.push_back(
            (p + Eigen::Vector3d(0.3, 0, 0.3)).cast<float>());
      }
  }
  for (double z = 0.5; z < 0.8; z += step)
    for (double t = 0; t < 2 * M_PI; t += step / 0.02)
      cloud.points.emplace_back(0.02 * std::cos(t), 0.02 * std::sin(t), z);
  return cloud;
}

TEST(Modelling, AShortMemberAmongManyPointsIsFoundInItsCluster) {
  // The iterations are scaled down with the cloud: a pair sampled from all
  // the points lies on the pole with probability 0.016² = 2.6e-4, so 50 +
  // 100 iterations expect 0.04 such pairs and (with this seed) find none,
  // as 9000 missed scaffold_bay's transoms among 15k points. In its own
  // cluster (the crate is 0.3 m away) every pair lies on the pole.
  InitialOptions o;
  o.max_planes = 0;  // the crate's faces stay: clutter that is no cylinder
  o.cylinder_iterations = 50;
  o.cylinder_final_iterations = 100;
  const auto poles = [](const InitialResult& r) {
    return std::count_if(r.members.begin(), r.members.end(), [](auto& m) {
      return std::abs(m.Direction().z()) > 0.99 &&
             Eigen::Vector2d(m.a.x(), m.a.y()).norm() < 0.01;
    });
  };
  o.cylinder_cluster_tolerance = 0;
  EXPECT_EQ(poles(ModelInitial(PoleBesideACrate(), o)), 0);
  o.cylinder_cluster_tolerance = 0.02;
  const InitialResult with = ModelInitial(PoleBesideACrate(), o);
  ASSERT_EQ(poles(with), 1);
  // the pole's length within a grid step and a run bin at each end; its
  // radius within RANSAC's 1 cm threshold's reach on a noise-free surface
  for (const auto& m : with.members) {
    if (std::abs(m.Direction().z()) > 0.99) {
      EXPECT_NEAR(m.Length(), 0.3, 0.03);
      EXPECT_NEAR(m.radius, 0.02, 0.003);
    }
  }
}

TEST(Modelling, BadOptionsNameTheField) {
  InitialOptions o;
  o.radius_max = 0.01;  // below radius_min
  try {
    ModelInitial(PointCloud{}, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("initial.radius_max = 0.01"),
              std::string::npos)
        << e.what();
  }
  TemOptions t;
  t.lambda = 0.5;
  EXPECT_THROW(CompleteMembers(PointCloud{}, {}, {}, t), std::invalid_argument);
}

TEST(CropOrientedBox, SelectsThePointsOfARotatedBox) {
  // a grid of points; a box 0.2 × 0.1 × 0.6 rotated 30° about z and 20°
  // about x, away from the origin
  PointCloud cloud;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j)
      for (int k = -20; k <= 20; ++k)
        cloud.points.emplace_back(0.05f * i, 0.05f * j, 0.05f * k);
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.linear() = (Eigen::AngleAxisd(0.5236, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(0.3491, Eigen::Vector3d::UnitX()))
                      .matrix();
  X_WB.translation() = Eigen::Vector3d(0.2, -0.1, 0.3);
  const Eigen::Vector3d lo(-0.1, -0.05, -0.3), hi(0.1, 0.05, 0.3);
  const std::vector<int> inside = CropOrientedBox(cloud, X_WB, lo, hi);
  // the same test by hand in the box frame
  std::vector<int> expected;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p_B = X_WB.inverse() * cloud.points[i].cast<double>();
    if ((p_B.array() >= lo.array()).all() && (p_B.array() <= hi.array()).all())
      expected.push_back(static_cast<int>(i));
  }
  ASSERT_GT(expected.size(), 50u);
  EXPECT_EQ(inside, expected);
}

}  // namespace
}  // namespace climb::tem

namespace climb::tem {
namespace {

// Points on the six faces of the cube of half size h at c, every `step`.
void AddCubeSurface(const Eigen::Vector3d& c, double h, double step,
                    PointCloud* cloud) {
  const int n = static_cast<int>(std::lround(2 * h / step));
  for (int axis = 0; axis < 3; ++axis) {
    for (const double side : {-h, h}) {
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d p;
          p[axis] = side;
          p[(axis + 1) % 3] = -h + i * step;
          p[(axis + 2) % 3] = -h + j * step;
          cloud->points.push_back((c + p).cast<float>());
        }
      }
    }
  }
}

TEST(ModelLinkers, SphereAboutTheLinkerSeenInTheCloud) {
  // a 0.1 m cube linker at (1, 1, 1), two members ending on its faces; a
  // second junction at (3, 1, 1) with no points; a lone end at (0, 1, 1)
  const Eigen::Vector3d c(1, 1, 1);
  std::vector<models::Member> members = {
      {"m0", {0, 1, 1}, {0.95, 1, 1}, 0.02},
      {"m1", {1, 1, 1.05}, {1, 1, 2}, 0.02},
      {"m2", {1.05, 1, 1}, {2.94, 1, 1}, 0.02},
      {"m3", {3, 1.07, 1}, {3, 2, 1}, 0.02}};
  PointCloud cloud;
  AddCubeSurface(c, 0.05, 0.005, &cloud);
  // member surface points near the node belong to the members
  for (int k = 0; k < 36; ++k) {
    const double phi = k * M_PI / 18;
    for (double x = 0.80; x <= 0.95; x += 0.01)
      cloud.points.emplace_back(x, 1 + 0.02 * std::cos(phi),
                                1 + 0.02 * std::sin(phi));
  }
  // a few stray points (flying pixels) 0.13 m out
  for (int k = 0; k < 10; ++k)
    cloud.points.emplace_back(1.0, 1.13, 1.0 + 0.001 * k);
  const std::vector<models::Linker> l = ModelLinkers(cloud, members);
  // the measured cube, the two-member node at (3, 1, 1) from the ends
  // alone, and nothing at m0.a, m1.b, m3.b
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0].id, "n0");
  EXPECT_EQ(l[1].id, "n1");
  // the centre: the cube's points are symmetric about c but for the discs
  // (35 mm radius, ~150 of ~3700 points) hidden under m1 on the +z face
  // and under m0 and m2 on the ±x faces, which move it by ~2–3 mm; 5 mm
  // is half the margin
  EXPECT_LT((l[0].position - c).norm(), 0.005);
  // it holds the cube's corners (√3 · 0.05 = 86.6 mm): the 95% quantile of
  // face points lies beyond 80 mm, plus the 10 mm margin; the strays (0.3%
  // of the points) do not push it to 130 mm
  EXPECT_GE(l[0].size.x(), std::sqrt(3.0) * 0.05);
  EXPECT_LE(l[0].size.x(), std::sqrt(3.0) * 0.05 + 0.01);
  EXPECT_NEAR(l[1].size.x(), 1.5 * std::hypot(0.03, 0.035), 1e-9);
  // two pieces of one member with a 15 cm gap (the robot's gripper hid it)
  // and stray points in the gap: the pieces' facing ends are no linker,
  // their far ends (with a cube seen at each) are
  const std::vector<models::Member> pieces = {
      {"p0", {0.05, 5, 1}, {0.6, 5, 1}, 0.02},
      {"p1", {0.75, 5, 1}, {1.35, 5.003, 1}, 0.02}};
  PointCloud gap;
  AddCubeSurface({0, 5, 1}, 0.05, 0.005, &gap);
  AddCubeSurface({1.4, 5, 1}, 0.05, 0.005, &gap);
  for (int k = 0; k < 40; ++k)
    gap.points.emplace_back(0.675, 5.0, 1.06 + 0.001 * k);
  const std::vector<models::Linker> ends = ModelLinkers(gap, pieces);
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_LT((ends[0].position - Eigen::Vector3d(0, 5, 1)).norm(), 0.005);
  EXPECT_LT((ends[1].position - Eigen::Vector3d(1.4, 5, 1)).norm(), 0.005);
  // bad options are named
  LinkerOptions bad;
  bad.quantile = 1.5;
  try {
    ModelLinkers(cloud, members, bad);
    ADD_FAILURE() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("quantile"), std::string::npos);
  }
}

TEST(UpdateLinkers, AddsAndGrowsButNeverShrinks) {
  // ModelLinkers's cube at (1, 1, 1) with m0, m1 and m2 ending on it, and
  // the pointless junction of m2 and m3 at (3, 1, 1); a look refitted m1
  const Eigen::Vector3d c(1, 1, 1);
  const std::vector<models::Member> members = {
      {"m0", {0, 1, 1}, {0.95, 1, 1}, 0.02},
      {"m1", {1, 1, 1.05}, {1, 1, 2}, 0.02},
      {"m2", {1.05, 1, 1}, {2.94, 1, 1}, 0.02},
      {"m3", {3, 1.07, 1}, {3, 2, 1}, 0.02}};
  PointCloud cube;
  AddCubeSurface(c, 0.05, 0.005, &cube);
  const LinkerOptions options;
  auto sphere = [](const std::string& id, const Eigen::Vector3d& at, double r) {
    models::Linker l;
    l.id = id;
    l.shape = models::LinkerShape::kSphere;
    l.position = at;
    l.size = Eigen::Vector3d::Constant(r);
    return l;
  };

  // none modelled there: the measured sphere is added, under a free id;
  // nothing at the unchanged junction, nor at m1's lone far end
  std::vector<models::Linker> linkers = {sphere("n0", {5, 5, 5}, 0.05)};
  LinkerUpdate u = UpdateLinkers(cube, members, {1}, options, &linkers);
  EXPECT_EQ(u.added, std::vector<std::string>{"n1"});
  EXPECT_TRUE(u.grown.empty());
  ASSERT_EQ(linkers.size(), 2u);
  EXPECT_LT((linkers[1].position - c).norm(), 0.005);  // as ModelLinkers's
  EXPECT_GE(linkers[1].size.x(), std::sqrt(3.0) * 0.05);
  const models::Linker measured = linkers[1];

  // a smaller modelled sphere inside it is grown to it, its id kept
  linkers = {sphere("n7", c, 0.05)};
  u = UpdateLinkers(cube, members, {1}, options, &linkers);
  EXPECT_EQ(u.grown, std::vector<std::string>{"n7"});
  ASSERT_EQ(linkers.size(), 1u);
  EXPECT_EQ(linkers[0].id, "n7");
  EXPECT_EQ(linkers[0].size, measured.size);

  // a larger one stays as it was
  linkers = {sphere("n2", c, 0.15)};
  u = UpdateLinkers(cube, members, {1}, options, &linkers);
  EXPECT_TRUE(u.added.empty() && u.grown.empty());
  EXPECT_EQ(linkers[0].size.x(), 0.15);

  // the cube seen from one side only (its +y face, as from a hand camera):
  // the sphere about those points lies off-centre and does not hold the
  // scan's sphere of the whole cube, which stays
  PointCloud one_side;
  for (const Eigen::Vector3f& p : cube.points)
    if (p.y() > 1.04f) one_side.points.push_back(p);
  linkers = {measured};
  u = UpdateLinkers(one_side, members, {1}, options, &linkers);
  EXPECT_TRUE(u.added.empty() && u.grown.empty());
  EXPECT_EQ(linkers[0].position, measured.position);
  EXPECT_EQ(linkers[0].size, measured.size);

  // a member index beyond the model is refused
  EXPECT_THROW(UpdateLinkers(cube, members, {4}, options, &linkers),
               std::invalid_argument);
}

TEST(InferLinkers, OneNodePerJunctionReachingEveryEnd) {
  // three members ending 6–8 cm from a node at (1, 1, 1), plus a free end
  // at the far side of m2 and a separate pair meeting at (3, 1, 1)
  std::vector<models::Member> members = {
      {"m0", {0, 1, 1}, {0.94, 1, 1}, 0.02},
      {"m1", {1, 0, 1}, {1, 0.92, 1}, 0.02},
      {"m2", {1, 1, 1.07}, {1, 1, 2}, 0.02},
      {"m3", {1.06, 1, 1}, {2.94, 1, 1}, 0.02},
      {"m4", {3, 1.07, 1}, {3, 2, 1}, 0.02}};
  const std::vector<models::Linker> l =
      InferLinkers(members, 0.2, 0.03, 10 * M_PI / 180, 1.0);
  // m0.b, m1.b, m2.a, m3.a meet at (1,1,1); m3.b and m4.a at (3,1,1); the
  // other ends (m0.a, m1.a, m2.b, m4.b) are free and make no linker
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0].id, "n0");
  const Eigen::Vector3d c0 =
      (members[0].b + members[1].b + members[2].a + members[3].a) / 4;
  EXPECT_LT((l[0].position - c0).norm(), 1e-12);
  EXPECT_EQ(l[0].shape, models::LinkerShape::kSphere);
  // the sphere reaches the farthest end exactly
  double far = 0;
  for (const Eigen::Vector3d& e :
       {members[0].b, members[1].b, members[2].a, members[3].a})
    far = std::max(far, (e - c0).norm());
  EXPECT_NEAR(l[0].size.x(), far, 1e-12);
  // m3.b = (2.94, 1, 1) and m4.a = (3, 1.07, 1): centre (2.97, 1.035, 1),
  // radius √(0.03² + 0.035²) = 0.0461
  EXPECT_LT((l[1].position - Eigen::Vector3d(2.97, 1.035, 1)).norm(), 1e-9);
  EXPECT_NEAR(l[1].size.x(), std::hypot(0.03, 0.035), 1e-9);
  // inflated (the default 1.5) for the corners of a box linker
  EXPECT_NEAR(InferLinkers(members)[1].size.x(), 1.5 * std::hypot(0.03, 0.035),
              1e-9);
  // two pieces of one member, 5 cm apart end to end, are no junction
  const std::vector<models::Member> pieces = {
      {"p0", {0, 0, 1}, {0.6, 0, 1}, 0.02},
      {"p1", {0.65, 0.003, 1}, {1.4, 0.003, 1}, 0.02}};
  EXPECT_TRUE(InferLinkers(pieces).empty());
  // the model with its nodes is a physical truss
  models::Truss t;
  t.members = members;
  t.linkers = l;
  EXPECT_NO_THROW(models::ValidateTruss(t));
}

}  // namespace
}  // namespace climb::tem

namespace climb::tem {
namespace {

// One 1.6 m pole seen all round, and an initial member that is a 0.5 m piece
// of it, tilted by 1° and 6 mm off its axis, as a short RANSAC fit is.
struct TiltedPiece {
  models::Truss truth;
  PointCloud cloud;
  std::vector<models::Member> initial;
  std::vector<std::vector<int>> points;
  explicit TiltedPiece(const Eigen::Vector3d& view) {
    truth.members.push_back({"m0", {0, 0, 1}, {1.6, 0, 1}, 0.025});
    SyntheticOptions so;
    so.ground = false;
    so.view = view;
    so.noise = 0.002;
    cloud = SampleTrussCloud(truth, so);
    const double tilt = 1.0 * M_PI / 180;
    const Eigen::Vector3d c(0.5, 0, 1.006);
    const Eigen::Vector3d u(std::cos(tilt), 0, std::sin(tilt));
    initial.push_back({"i0", c - 0.25 * u, c + 0.25 * u, 0.025});
    points.emplace_back();
    for (size_t j = 0; j < cloud.size(); ++j) {
      const Eigen::Vector3d p = cloud.points[j].cast<double>();
      if (p.x() > 0.25 && p.x() < 0.75) points[0].push_back(int(j));
    }
  }
};

TEST(TemRefit, StraightensAShortTiltedPieceOverTheWholeMember) {
  const TiltedPiece all_round(Eigen::Vector3d::Zero());
  TemOptions o;
  const TemResult refit =
      CompleteMembers(all_round.cloud, all_round.initial, all_round.points, o);
  o.refit_iterations = 0;
  const TemResult kept =
      CompleteMembers(all_round.cloud, all_round.initial, all_round.points, o);
  ASSERT_EQ(refit.members.size(), 1u);
  ASSERT_EQ(kept.members.size(), 1u);
  EXPECT_EQ(refit.refitted, 1);
  const Evaluation with = Evaluate(all_round.truth, refit.members, nullptr, {});
  const Evaluation without =
      Evaluate(all_round.truth, kept.members, nullptr, {});
  ASSERT_TRUE(with.members[0].errors && without.members[0].errors);
  // without the refit the completed member keeps the piece's 1° tilt, and
  // its axis passes 6 mm + 0.3 m·tan 1° ≈ 11 mm from the true midpoint
  EXPECT_GT(without.members[0].errors->axis_angle, 0.9 * M_PI / 180);
  EXPECT_GT(without.members[0].errors->axis_offset, 0.008);
  // the refit over ~1.6 m of surface with 2 mm noise: the axis within 0.1°
  // and 1.5 mm, the radius within 1 mm
  EXPECT_LT(with.members[0].errors->axis_angle, 0.1 * M_PI / 180);
  EXPECT_LT(with.members[0].errors->axis_offset, 0.0015);
  EXPECT_LT(with.members[0].errors->radius_error, 0.001);
  // seen from one side only, the direction is still refitted
  const TiltedPiece one_side(Eigen::Vector3d(0, -1, 0));
  o.refit_iterations = 2;
  const TemResult half =
      CompleteMembers(one_side.cloud, one_side.initial, one_side.points, o);
  ASSERT_EQ(half.members.size(), 1u);
  const Evaluation seen = Evaluate(one_side.truth, half.members, nullptr, {});
  ASSERT_TRUE(seen.members[0].errors);
  EXPECT_LT(seen.members[0].errors->axis_angle, 0.2 * M_PI / 180);
}

}  // namespace
}  // namespace climb::tem
