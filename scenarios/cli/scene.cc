// climbsim scene: the MJCF of a scenario's true scene and its truss.json.

#include "sim/scene.h"

#include <fmt/format.h>

#include <chrono>
#include <memory>

#include "command.h"
#include "common.h"
#include "scenarios/output_dir.h"
#include "sim/world.h"

namespace climb::cli {
namespace {

struct SceneArgs {
  std::string scenario = kDefaultScenario;
  std::string out;
};

int RunScene(const SceneArgs& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const scenarios::Scenario sc = Load(args.scenario);
  const std::string xml = sim::BuildScene(sc.truss, sc.start);
  // prove the scene compiles before anything is written
  const sim::World world(xml, sc.source);
  scenarios::StagedOutputDir out(args.out);
  out.WriteFile("scene.xml", xml);
  out.WriteFile("truss.json", models::TrussToJson(sc.truss));
  out.Commit();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  fmt::print(
      "scene of '{}': {} members, {} linkers, robot held by gripper {} on {}\n",
      sc.name, sc.truss.members.size(), sc.truss.linkers.size(),
      sc.start.gripper, sc.start.member);
  fmt::print("wrote {}/scene.xml and {}/truss.json ({:.3f} s)\n",
             out.final_dir().string(), out.final_dir().string(), seconds);
  fmt::print("open it with: mujoco-simulate {}/scene.xml\n",
             out.final_dir().string());
  return 0;
}

}  // namespace

Command AddScene(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* scene = app.add_subcommand(
      "scene",
      "write the MJCF of the true scene (truss + Climbot at its start grasp) "
      "and the ground-truth truss.json; loads in mujoco-simulate / "
      "mujoco-compile");
  scene
      ->add_option("scenario", args->scenario,
                   "scenario file or shipped scenario name")
      ->capture_default_str();
  scene
      ->add_option("--out", args->out,
                   "output directory (scene.xml, truss.json)")
      ->required();
  return {scene, [args] { return RunScene(*args); }};
}

}  // namespace climb::cli
