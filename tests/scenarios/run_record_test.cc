#include "scenarios/run_record.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace climb::scenarios {
namespace {

using nlohmann::json;

// The quality of a model of a misread cloud: no member visible, none
// modelled, so no metric has a value, and each says why.
ModelQuality EmptyModelQuality() {
  ModelQuality q;
  q.null_reasons["recall"] = "no true member is visible in the cloud";
  q.null_reasons["precision"] = "the model has no members";
  for (const auto& [name, metric] : QualityMetrics()) {
    if (name != "recall" && name != "precision")
      q.null_reasons[name] = "no true member was matched";
  }
  return q;
}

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
  r.plan = PlanRecord{true, "", 8, 9, 0.51, 12, 140, 400, 3, "plan.json", {}};
  // the looks for a member the model lacked, before the plan
  r.plan->searches.push_back(
      {1, {0.25, -1.5, 2.0, 0.125, 3.0}, 3, 49204, {"m7"}, "", 0.375});
  r.plan->searches.push_back(
      {2, {0, 0, 0, 0, 0}, 0, 0, {"m7"}, "g2_finger_a touched m3", 0.5});
  ExecutionRecord e;
  e.success = false;
  e.steps_executed = 3;
  e.simulated_seconds = 31.25;
  e.wall_seconds = 2.5;
  e.real_time_factor = 12.5;
  e.max_radial_offset = 0.013;
  // a step whose grasp told the model the member through its jaws
  e.steps.push_back({2, "m4", 0.013, 0.02, 0.45, 10.5, 0.01, 2, "kept",
                     std::nullopt, std::nullopt,
                     HeldRecord{"m4", false, {"m4", "m8"}, 1.5, 0.006, {}},
                     std::nullopt, std::nullopt});
  // a step the robot looked before: the look's record and the linkers it
  // changed; and the rest of the climb planned afresh before it
  e.steps.push_back({1, "m5", 0.001, 0.002, 0.3, 9.5, 0.01, 1, "re-planned",
                     LookStepRecord{"m5", 3, 43477, 41738, true, "", 0.0301,
                                    0.0001, 0.1, "re-planned: ..."},
                     RestPlanStepRecord{"step 2 could not run",
                                        true,
                                        "",
                                        {"m4@0.450", "m5@0.300", "m7@0.125"},
                                        2,
                                        7,
                                        123456,
                                        1.25},
                     std::nullopt, LinkerChangeRecord{{"n9"}, {"n2"}, {"n9"}},
                     SearchLookStepRecord{
                         1, {0, 0.5, 1, 0.5, 0}, 3, 9000, {"m12"}, "", 0.4}});
  r.execution = e;
  ModellingRecord m;
  m.quality.members = 7;
  m.quality.recall = 6.0 / 7.0;
  m.quality.precision = 1.0;
  m.quality.mean_relative_length_error = 0.021;
  m.quality.mean_length_error = 0.031;
  m.quality.mean_midpoint_distance = 0.012;
  m.quality.mean_axis_angle = 0.0087;
  m.quality.mean_radius_error = 0.001;
  m.quality.mean_axis_offset = 0.004;
  m.quality.max_axis_offset = 0.046;
  m.ground_height = -0.001;
  m.ground_from = "the lowest horizontal plane removed";
  m.held = HeldRecord{"m3", false, {"m3", "m9"}, 1.21, 0.034, {"n4"}};
  r.modelling = m;
  r.stages.scan = ScanStageRecord{"scan", 16, 15, 123456789012ull, {"w"}};
  MapStageRecord map;
  map.frames = 16;
  map.poses = "truth";
  map.fusion = "tsdf";
  map.ate_rmse = 0.028;
  map.rpe_per_metre = 0.015;
  map.tracking_lost = 2;
  map.loops_kept = 3;
  map.refinements_refused = 2;
  map.loops_tried = 4;
  map.seconds_tracking = 12.5;
  map.truss_surface_median = 0.0012;
  map.cloud = "cloud.pcd";
  r.stages.map = map;
  r.stages.model =
      ModelStageRecord{"model", EmptyModelQuality(), m.quality, {}};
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
  EXPECT_TRUE(back.modelling->quality.null_reasons.empty());
  ASSERT_TRUE(back.modelling->held);
  EXPECT_EQ(back.modelling->held->replaced,
            (std::vector<std::string>{"m3", "m9"}));
  EXPECT_EQ(back.modelling->held->offset_before, 0.034);
  // a record of a climbsim before the held member reads without it
  json old = json::parse(text);
  old["modelling"].erase("held");
  EXPECT_FALSE(ParseRunRecord(old.dump(), "old.json").modelling->held);
  // the looks before the plan; a record without them reads with none
  ASSERT_EQ(back.plan->searches.size(), 2u);
  EXPECT_EQ(back.plan->searches[0].q[4], 3.0);
  EXPECT_EQ(back.plan->searches[0].added, (std::vector<std::string>{"m7"}));
  EXPECT_EQ(back.plan->searches[1].note, "g2_finger_a touched m3");
  json plain = json::parse(text);
  plain["plan"].erase("searches");
  EXPECT_TRUE(ParseRunRecord(plain.dump(), "old.json").plan->searches.empty());
  // the look of a step, and none where there was none
  ASSERT_EQ(back.execution->steps.size(), 2u);
  EXPECT_FALSE(back.execution->steps[0].look);
  ASSERT_TRUE(back.execution->steps[1].look);
  EXPECT_EQ(back.execution->steps[1].look->offset_before, 0.0301);
  EXPECT_EQ(back.execution->steps[1].look->surface_points, 41738);
  // the rest plan before a step, and none where there was none
  EXPECT_FALSE(back.execution->steps[0].rest_plan);
  ASSERT_TRUE(back.execution->steps[1].rest_plan);
  EXPECT_EQ(back.execution->steps[1].rest_plan->grasps.back(), "m7@0.125");
  EXPECT_EQ(back.execution->steps[1].rest_plan->validity_checks, 123456);
  // what a step's grasp told the model, and none where it told nothing
  ASSERT_TRUE(back.execution->steps[0].held);
  EXPECT_EQ(back.execution->steps[0].held->replaced,
            (std::vector<std::string>{"m4", "m8"}));
  EXPECT_EQ(back.execution->steps[0].held->offset_before, 0.006);
  EXPECT_FALSE(back.execution->steps[1].held);
  // a look step's look toward the goal, and none elsewhere
  EXPECT_FALSE(back.execution->steps[0].search);
  ASSERT_TRUE(back.execution->steps[1].search);
  EXPECT_EQ(back.execution->steps[1].search->added,
            std::vector<std::string>{"m12"});
  // the linkers a look changed, and none where it changed none
  EXPECT_FALSE(back.execution->steps[0].linkers);
  ASSERT_TRUE(back.execution->steps[1].linkers);
  EXPECT_EQ(back.execution->steps[1].linkers->grown,
            std::vector<std::string>{"n2"});
  // the initial model's metrics are null in JSON, each with its reason
  ASSERT_TRUE(back.stages.model);
  const ModelQuality& initial = back.stages.model->initial;
  EXPECT_FALSE(initial.recall || initial.precision ||
               initial.mean_length_error || initial.max_axis_offset);
  EXPECT_EQ(initial.null_reasons, EmptyModelQuality().null_reasons);
  EXPECT_NE(text.find("\"recall\": null"), std::string::npos);
  EXPECT_NE(text.find("\"precision\": \"the model has no members\""),
            std::string::npos);
  ASSERT_TRUE(back.stages.map && back.stages.map->ate_rmse);
  EXPECT_EQ(*back.stages.map->ate_rmse, 0.028);
  EXPECT_FALSE(back.stages.map->ate_max);
  EXPECT_EQ(back.stages.map->fusion, "tsdf");
  EXPECT_EQ(back.stages.map->rpe_per_metre, 0.015);
  EXPECT_EQ(back.stages.map->tracking_lost, 2);
  EXPECT_EQ(back.stages.map->loops_kept, 3);
  EXPECT_EQ(back.stages.map->refinements_refused, 2);
  EXPECT_EQ(back.stages.map->loops_tried, 4);
  EXPECT_EQ(back.stages.map->seconds_tracking, 12.5);
  EXPECT_FALSE(back.stages.map->rpe_per_second);
  EXPECT_EQ(back.stages.map->truss_surface_median, 0.0012);
  EXPECT_FALSE(back.stages.map->surface_median);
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
  const std::string key = "\"schema_version\": 2";
  const size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  return text.replace(at, key.size(), "\"schema_version\": " + version);
}

TEST(RunRecord, AnotherSchemaVersionIsRefused) {
  for (const std::string version : {"0", "3", "\"2\""}) {
    try {
      ParseRunRecord(WithVersion(version), "runs/a.json");
      ADD_FAILURE() << "version " << version << " was read";
    } catch (const RunRecordError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("runs/a.json"), std::string::npos) << what;
      EXPECT_NE(what.find("schema_version " + version), std::string::npos)
          << what;
      EXPECT_NE(what.find("reads version 2"), std::string::npos) << what;
      EXPECT_NE(what.find("re-run it with this climbsim (eval --resume "
                          "reruns it)"),
                std::string::npos)
          << what;
    }
  }
  // version 1 wrote 1 or 0 for a metric with nothing to measure: refused,
  // with what changed and what to do
  try {
    ParseRunRecord(WithVersion("1"), "runs/v1.json");
    ADD_FAILURE() << "version 1 was read";
  } catch (const RunRecordError& e) {
    EXPECT_EQ(std::string(e.what()),
              "runs/v1.json: run record schema_version 1, this climbsim reads "
              "version 2 (version 1 wrote a modelling metric with nothing to "
              "measure as 1 or 0; version 2 writes null and the reason); "
              "re-run it with this climbsim (eval --resume reruns it)");
  }
  // records from before the version existed have none
  std::string old = RunRecordToJson(FullRecord());
  old.replace(old.find("\"schema_version\": 2,"), 20, "");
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

// the message of the RunRecordError that parsing `text` throws
std::string ParseError(const std::string& text) {
  try {
    ParseRunRecord(text, "r.json");
  } catch (const RunRecordError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no RunRecordError";
  return "";
}

TEST(RunRecord, ANullMetricNeedsAReasonAndOnlyANullOne) {
  // a null without a reason: the record cannot say why, so it is refused
  RunRecord r = FullRecord();
  r.stages.model->initial.null_reasons.erase("recall");
  EXPECT_EQ(ParseError(RunRecordToJson(r)),
            "r.json: stages.model.initial.recall is null without a reason in "
            "stages.model.initial.null_reasons; a record says why a metric "
            "has no value (re-run it with this climbsim)");
  // a reason for a metric with a value contradicts it
  r = FullRecord();
  r.modelling->quality.null_reasons["precision"] = "the model has no members";
  EXPECT_EQ(ParseError(RunRecordToJson(r)),
            "r.json: modelling.null_reasons.precision: precision has a value "
            "(1), so it has no reason to be null");
  // a reason for something that is not a metric
  r = FullRecord();
  r.modelling->quality.null_reasons["members"] = "none";
  EXPECT_EQ(ParseError(RunRecordToJson(r)),
            "r.json: modelling.null_reasons.members: not a metric that can be "
            "null");
}

TEST(RunRecord, ABadFieldIsNamedWithItsPath) {
  std::string text = RunRecordToJson(FullRecord());
  const std::string key = "\"found\": true";
  text.replace(text.find(key, text.find("\"plan\": {")), key.size(),
               "\"found\": \"yes\"");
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

// The message of the RunRecordError that parsing FullRecord's JSON with
// `from` replaced by `to` throws ("" when it is read).
std::string ErrorWith(const std::string& from, const std::string& to) {
  std::string text = RunRecordToJson(FullRecord());
  const size_t at = text.find(from);
  if (at == std::string::npos) return "'" + from + "' is not in the record";
  text.replace(at, from.size(), to);
  try {
    ParseRunRecord(text, "runs/x.json");
  } catch (const RunRecordError& e) {
    return e.what();
  }
  return "";
}

// Found by fuzzing (tests/fuzz/corpus/run_record_fuzz/regress-*): nlohmann
// converts a float to an int field with a cast, undefined behaviour beyond
// int's range (UBSan stopped on "ompl_calls": 3.3e31), and wraps a negative
// seed or a too large count silently. Each is refused, naming the field.
TEST(RunRecord, AnIntegerFieldTakesOnlyAnIntegerOfItsType) {
  const struct {
    std::string from, to, message;
  } cases[] = {
      {"\"ompl_calls\": 12", "\"ompl_calls\": 33333333333333333333333333",
       "runs/x.json: not a valid run record: plan.ompl_calls: "
       "3.3333333333333335e+25 is "
       "not allowed; expected an integer in [-2147483648, 2147483647]"},
      {"\"steps\": 8", "\"steps\": 2.5", "plan.steps: 2.5 is not allowed"},
      {"\"steps\": 8", "\"steps\": 2147483648",
       "plan.steps: 2147483648 is not allowed"},
      {"\"touches\": 2", "\"touches\": -1e10",
       "execution.steps[0].touches: -10000000000.0 is not allowed"},
      {"\"step\": 3", "\"step\": 3.5", "failure.step: 3.5 is not allowed"},
      {"\"exit_code\": 0", "\"exit_code\": 1e300",
       "exit_code: 1e+300 is not allowed"},
      {"\"seed\": 4294967295", "\"seed\": -1",
       "seed: -1 is not allowed; expected an integer in [0, "
       "18446744073709551615]"},
      {"\"bytes\": 123456789012", "\"bytes\": 1.5",
       "stages.scan.bytes: 1.5 is not allowed"},
  };
  for (const auto& c : cases) {
    const std::string what = ErrorWith(c.from, c.to);
    EXPECT_NE(what.find(c.message), std::string::npos)
        << c.to << " gave: " << what;
  }
  // the largest values of the types are read
  EXPECT_EQ(ErrorWith("\"steps\": 8", "\"steps\": -2147483648"), "");
  EXPECT_EQ(ErrorWith("\"seed\": 4294967295", "\"seed\": 18446744073709551615"),
            "");
}

// Found by fuzzing: a number beyond double's range is nlohmann's
// out_of_range, not a parse_error, and escaped the reader as such.
TEST(RunRecord, ANumberBeyondDoublesRangeIsNotJson) {
  EXPECT_NE(ErrorWith("\"seconds\": 0.51", "\"seconds\": 1e400")
                .find("runs/x.json: not a run record: it is not JSON ("),
            std::string::npos);
}

}  // namespace
}  // namespace climb::scenarios
