#include "scenarios/run_record.h"

#include <gtest/gtest.h>

#include <string>

namespace climb::scenarios {
namespace {

// A record with every part filled, and values that JSON must carry exactly
// (doubles round-trip through nlohmann's shortest representation).
RunRecord FullRecord() {
  RunRecord r;
  r.scenario = "exp1";
  r.scenario_file = "scenarios/exp1.yaml";
  r.seed = 4294967295u;
  r.model_source = "tem";
  r.execution_mode = "closed loop";
  r.versions = {{"climbsim", "0.1.0"}, {"mujoco", "2.2.2"}, {"ompl", "1.5.2"}};
  r.outcome = "failure";
  r.failure_reason = "missed grasp at step 3 on member m4: 13 mm";
  r.failure =
      FailureRecord{"missed grasp", 3, std::string("m4"), r.failure_reason};
  r.plan = PlanRecord{true, "", 8, 9, 0.51, 12, 140, 400, 3, "plan.json"};
  ExecutionRecord e;
  e.success = false;
  e.steps_executed = 3;
  e.simulated_seconds = 31.25;
  e.wall_seconds = 2.5;
  e.real_time_factor = 12.5;
  e.max_radial_offset = 0.013;
  e.steps.push_back({2, "m4", 0.013, 0.02, 0.45, 10.5, 0.01, 2, "kept"});
  r.execution = e;
  ModellingRecord m;
  m.quality.members = 7;
  m.quality.recall = 6.0 / 7.0;
  m.quality.max_axis_offset = 0.046;
  m.ground_height = -0.001;
  m.ground_from = "the lowest horizontal plane removed";
  r.modelling = m;
  r.stages.scan = ScanStageRecord{"scan", 16, 15, 123456789012ull, {"w"}};
  MapStageRecord map;
  map.frames = 16;
  map.poses = "truth";
  map.ate_rmse = 0.028;
  map.cloud = "cloud.pcd";
  r.stages.map = map;
  r.stages.model = ModelStageRecord{"model", m.quality, m.quality, {}};
  r.video = VideoRecord{"climb.mp4", 100, 25, 4, "none"};
  r.timings.scene = 0.1;
  r.timings.plan = 0.51;
  r.timings.total = 9.75;
  r.eval = EvalRecord{"exp1__s1__tem", 10.5, "logs/exp1__s1__tem.log",
                      std::nullopt,    0,    std::nullopt};
  return r;
}

TEST(RunRecord, RoundTripsThroughJson) {
  const RunRecord r = FullRecord();
  const std::string text = RunRecordToJson(r);
  const RunRecord back = ParseRunRecord(text, "report.json");
  // equal records give equal bytes: the one definition reads what it wrote
  EXPECT_EQ(RunRecordToJson(back), text);
  EXPECT_EQ(back.seed, 4294967295u);
  ASSERT_TRUE(back.failure && back.failure->step && back.failure->member);
  EXPECT_EQ(*back.failure->step, 3);
  EXPECT_EQ(*back.failure->member, "m4");
  ASSERT_TRUE(back.modelling);
  EXPECT_EQ(back.modelling->quality.recall, 6.0 / 7.0);  // exact
  ASSERT_TRUE(back.stages.map && back.stages.map->ate_rmse);
  EXPECT_EQ(*back.stages.map->ate_rmse, 0.028);
  EXPECT_FALSE(back.stages.map->ate_max);
  EXPECT_EQ(back.stages.scan->bytes, 123456789012ull);
  EXPECT_FALSE(back.timings.scan);
  ASSERT_TRUE(back.eval);
  EXPECT_EQ(back.eval->exit_code, 0);
  EXPECT_FALSE(back.eval->signal);
}

TEST(RunRecord, ARecordWithoutOptionalPartsRoundTrips) {
  RunRecord r;
  r.scenario = "ladder";
  r.model_source = "truth";
  r.outcome = "success";
  const std::string text = RunRecordToJson(r);
  // absent parts are null (or left out of timings and stages)
  EXPECT_NE(text.find("\"execution\": null"), std::string::npos);
  EXPECT_NE(text.find("\"stages\": {}"), std::string::npos);
  EXPECT_EQ(text.find("run_id"), std::string::npos);
  const RunRecord back = ParseRunRecord(text, "x.json");
  EXPECT_EQ(RunRecordToJson(back), text);
  EXPECT_FALSE(back.plan || back.execution || back.modelling || back.eval);
}

std::string WithVersion(const std::string& version) {
  std::string text = RunRecordToJson(FullRecord());
  const std::string key = "\"schema_version\": 1";
  const size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  return text.replace(at, key.size(), "\"schema_version\": " + version);
}

TEST(RunRecord, AnotherSchemaVersionIsRefused) {
  for (const std::string version : {"0", "2", "\"1\""}) {
    try {
      ParseRunRecord(WithVersion(version), "runs/a.json");
      ADD_FAILURE() << "version " << version << " was read";
    } catch (const RunRecordError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("runs/a.json"), std::string::npos) << what;
      EXPECT_NE(what.find("schema_version " + version), std::string::npos)
          << what;
      EXPECT_NE(what.find("reads version 1"), std::string::npos) << what;
    }
  }
  // records from before the version existed have none
  std::string old = RunRecordToJson(FullRecord());
  old.replace(old.find("\"schema_version\": 1,"), 20, "");
  EXPECT_THROW(
      {
        try {
          ParseRunRecord(old, "old.json");
        } catch (const RunRecordError& e) {
          EXPECT_NE(std::string(e.what()).find("schema_version missing"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      RunRecordError);
}

TEST(RunRecord, ABadFieldIsNamedWithItsPath) {
  std::string text = RunRecordToJson(FullRecord());
  const std::string key = "\"found\": true";
  text.replace(text.find(key), key.size(), "\"found\": \"yes\"");
  try {
    ParseRunRecord(text, "r.json");
    FAIL() << "a string plan.found was read";
  } catch (const RunRecordError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("r.json"), std::string::npos) << what;
    EXPECT_NE(what.find("plan.found:"), std::string::npos) << what;
    EXPECT_NE(what.find("boolean"), std::string::npos) << what;
  }
}

TEST(RunRecord, TruncatedTextAndUnknownOutcomesAreRefused) {
  const std::string text = RunRecordToJson(FullRecord());
  EXPECT_THROW(ParseRunRecord(text.substr(0, text.size() / 2), "t.json"),
               RunRecordError);
  EXPECT_THROW(ParseRunRecord("[]", "t.json"), RunRecordError);
  std::string odd = text;
  const std::string key = "\"outcome\": \"failure\"";
  odd.replace(odd.find(key), key.size(), "\"outcome\": \"maybe\"");
  EXPECT_THROW(ParseRunRecord(odd, "t.json"), RunRecordError);
  EXPECT_THROW(ReadRunRecord("/nonexistent/report.json"), RunRecordError);
}

}  // namespace
}  // namespace climb::scenarios
