// End to end through the files: render exp1 with noise off, write the
// dataset, read it back, and back-project with the intrinsics and poses the
// files hold. Proves depth scale, intrinsics, row order and pose conventions
// together.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "scenarios/scenario.h"
#include "sensors/dataset.h"
#include "sensors/scan.h"
#include "sim/scene.h"

namespace climb::sensors {
namespace {

namespace fs = std::filesystem;

// distance from p to the nearest truss surface (member cylinder, linker box
// face, ground)
double SurfaceDistance(const models::Truss& t, const Eigen::Vector3d& p) {
  double best = std::abs(p.z() - t.ground_height);
  for (const auto& m : t.members) {
    const Eigen::Vector3d u = m.Direction();
    const double s = (p - m.a).dot(u);
    if (s < 0 || s > m.Length()) continue;
    best = std::min(best, std::abs((p - m.a - s * u).norm() - m.radius));
  }
  for (const auto& l : t.linkers) {
    const Eigen::Vector3d d = (p - l.position).cwiseAbs() - l.size;
    if (d.maxCoeff() < 0.01) best = std::min(best, std::abs(d.maxCoeff()));
  }
  return best;
}

TEST(Exp1Dataset, BackProjectedPointsLieOnTheTrueSurfaces) {
  const scenarios::Scenario sc = scenarios::LoadScenario(
      std::string(CLIMB_SOURCE_DIR) + "/scenarios/exp1.yaml");
  sim::SceneOptions scene;
  scene.include_robot = false;  // the robot is not in truss.json
  sim::World world(sim::BuildScene(sc.truss, sc.start, scene));
  Renderer renderer(world);
  ScanOptions o;
  o.sensor = sc.sensor;
  o.sensor.noise.enabled = false;
  o.sensor.trajectory.frames = 3;
  const fs::path dir = fs::temp_directory_path() / "climb_exp1_dataset_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  DatasetWriter writer(dir, Intrinsics(o.sensor.camera));
  Scan(world, renderer, sc.truss, o,
       [&](const ScanFrame& f) { writer.Add(f.timestamp, f.X_WO, f.depth); });
  writer.Finish(sc.truss, "{}\n");

  const Dataset ds = ReadDataset(dir);
  ASSERT_EQ(ds.frames.size(), 3u);
  ASSERT_TRUE(ds.truth.has_value());
  for (size_t i = 0; i < ds.frames.size(); ++i) {
    const models::DepthImage depth = ds.LoadDepth(i);
    ASSERT_TRUE(ds.frames[i].X_WO.has_value());
    const Eigen::Isometry3d& X_WO = *ds.frames[i].X_WO;
    std::vector<double> d;
    for (int v = 0; v < depth.height; ++v) {
      for (int u = 0; u < depth.width; ++u) {
        const float z = depth.at(u, v);
        if (z > 0)
          d.push_back(SurfaceDistance(*ds.truth, X_WO * (z * ds.K.Ray(u, v))));
      }
    }
    ASSERT_GT(d.size(), 10000u);
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    // the bound; PNG quantisation is 0.1 mm and facets 0.2 mm, so a
    // sign, row or half-pixel error is what would break it
    EXPECT_LT(d[d.size() / 2], 2e-3) << "frame " << i;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace climb::sensors
