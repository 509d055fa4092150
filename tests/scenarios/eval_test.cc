#include "scenarios/eval.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "scenarios/run_record.h"
#include "scenarios/scenario.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// the message of the UsageError that `f` throws ("" when it throws none)
std::string UsageErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> Ids(const std::vector<RunSpec>& runs) {
  std::vector<std::string> ids;
  for (const RunSpec& r : runs) ids.push_back(r.id);
  return ids;
}

std::string ReadText(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteText(const fs::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

// ------------------------------------------------------------ parsing --

TEST(Eval, ParseSeedsReadsRangesNumbersAndLists) {
  EXPECT_EQ(ParseSeeds("1..3"), (std::vector<long long>{1, 2, 3}));
  EXPECT_EQ(ParseSeeds("5"), (std::vector<long long>{5}));
  EXPECT_EQ(ParseSeeds("1,3"), (std::vector<long long>{1, 3}));
  EXPECT_EQ(ParseSeeds("0..1,7"), (std::vector<long long>{0, 1, 7}));
  EXPECT_EQ(ParseSeeds("4..4"), (std::vector<long long>{4}));
  // the largest seed `climbsim run --seed` takes
  EXPECT_EQ(ParseSeeds("4294967295"), (std::vector<long long>{4294967295}));
}

TEST(Eval, ParseSeedsRejectsBadText) {
  EXPECT_TRUE(Contains(UsageErrorOf([] { ParseSeeds("3..1"); }),
                       "--seeds '3..1': the range 3..1 is empty"));
  EXPECT_TRUE(Contains(UsageErrorOf([] { ParseSeeds("x"); }),
                       "--seeds 'x': 'x' is not a seed"));
  for (const char* bad :
       {"", "-1", "1,", "1..", "..2", "1..2..3", " 1", "+2", "1.5",
        "4294967296", "99999999999999999999", "0..100000"}) {
    EXPECT_FALSE(UsageErrorOf([&] { ParseSeeds(bad); }).empty()) << bad;
  }
}

TEST(Eval, ParseModelsNamesTheValueAndTheAllowedOnes) {
  EXPECT_EQ(ParseModels("tem,truth"),
            (std::vector<std::string>{"tem", "truth"}));
  EXPECT_EQ(UsageErrorOf([] { ParseModels("truth,oracle"); }),
            "--models 'truth,oracle': 'oracle' is not a model source; "
            "allowed: truth, initial, tem, online");
  EXPECT_FALSE(UsageErrorOf([] { ParseModels(""); }).empty());
  EXPECT_FALSE(UsageErrorOf([] { ParseModels("truth,"); }).empty());
}

TEST(Eval, ExpandRunsOrdersScenarioSeedModel) {
  const std::vector<RunSpec> runs =
      ExpandRuns({"scenarios/random.yaml", "exp1"}, {3, 1}, {"tem", "truth"});
  EXPECT_EQ(Ids(runs),
            (std::vector<std::string>{"random__s3__tem", "random__s3__truth",
                                      "random__s1__tem", "random__s1__truth",
                                      "exp1__s3__tem", "exp1__s3__truth",
                                      "exp1__s1__tem", "exp1__s1__truth"}));
  EXPECT_EQ(runs[0].scenario, "scenarios/random.yaml");
  EXPECT_EQ(runs[0].model, "tem");
  EXPECT_EQ(runs[0].seed, 3);
  EXPECT_EQ(runs[7].scenario, "exp1");
}

TEST(Eval, ExpandRunsRejectsDuplicateIds) {
  // the same stem from two arguments
  EXPECT_TRUE(Contains(
      UsageErrorOf([] {
        ExpandRuns({"a/exp1.yaml", "exp1"}, {1}, {"truth"});
      }),
      "run id 'exp1__s1__truth' would appear twice (scenarios 'a/exp1.yaml' "
      "and 'exp1')"));
  EXPECT_FALSE(UsageErrorOf([] {
                 ExpandRuns({"exp1"}, {1, 1}, {"truth"});
               }).empty());
  EXPECT_FALSE(UsageErrorOf([] {
                 ExpandRuns({"exp1"}, {1}, {"tem", "tem"});
               }).empty());
  EXPECT_FALSE(
      UsageErrorOf([] { ExpandRuns({"exp1"}, {1}, {"oracle"}); }).empty());
}

// --------------------------------------------------------------- shards --

// the shards 0/n .. n-1/n of `runs` are disjoint and together the whole
// list, each in list order
void ExpectShardsPartition(const std::vector<RunSpec>& runs, int n) {
  std::multiset<std::string> seen;
  for (int i = 0; i < n; ++i) {
    const std::vector<RunSpec> shard = SelectShard(runs, {i, n});
    for (std::size_t j = 0; j < shard.size(); ++j) {
      // run k = i + j * n of the full list
      EXPECT_EQ(shard[j].id, runs[i + j * n].id) << i << "/" << n;
      seen.insert(shard[j].id);
    }
  }
  const std::vector<std::string> ids = Ids(runs);
  EXPECT_EQ(seen, std::multiset<std::string>(ids.begin(), ids.end()));
}

TEST(Eval, ShardsPartitionTheRunList) {
  const std::vector<RunSpec> runs =
      ExpandRuns({"exp1", "random"}, ParseSeeds("1..4"), {"truth", "tem"});
  ASSERT_EQ(runs.size(), 16u);
  ExpectShardsPartition(runs, 2);
  ExpectShardsPartition(runs, 3);
  ExpectShardsPartition(runs, 16);
  ExpectShardsPartition(runs, 20);  // more shards than runs: some are empty
  EXPECT_EQ(SelectShard(runs, {1, 3}).size(), 5u);
  EXPECT_EQ(SelectShard(runs, {0, 1}).size(), 16u);
}

TEST(Eval, ParseShardReadsTheOption) {
  const Shard s = ParseShard("1/3", {});
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.count, 3);
  for (const char* bad : {"3/3", "1", "a/b", "-1/2", "0/0", "1/2/3", "1/"}) {
    EXPECT_TRUE(Contains(UsageErrorOf([&] { ParseShard(bad, {}); }),
                         fmt::format("--shard '{}': expected i/n", bad)))
        << bad;
  }
}

TEST(Eval, ParseShardDefaultsToTheSlurmArray) {
  // no array: every run
  Shard s = ParseShard("", {});
  EXPECT_EQ(s.index, 0);
  EXPECT_EQ(s.count, 1);
  s = ParseShard(
      "", {{"SLURM_ARRAY_TASK_ID", "3"}, {"SLURM_ARRAY_TASK_COUNT", "4"}});
  EXPECT_EQ(s.index, 3);
  EXPECT_EQ(s.count, 4);
  // an array that starts at 1 (--array=1-4)
  s = ParseShard("", {{"SLURM_ARRAY_TASK_ID", "1"},
                      {"SLURM_ARRAY_TASK_MIN", "1"},
                      {"SLURM_ARRAY_TASK_COUNT", "4"}});
  EXPECT_EQ(s.index, 0);
  EXPECT_EQ(s.count, 4);
  // a stepped array (--array=0-4:2): ids 0, 2, 4 are shards 0, 1, 2 of 3,
  // so no run is lost
  for (int id : {0, 2, 4}) {
    s = ParseShard("", {{"SLURM_ARRAY_TASK_ID", std::to_string(id)},
                        {"SLURM_ARRAY_TASK_MIN", "0"},
                        {"SLURM_ARRAY_TASK_MAX", "4"},
                        {"SLURM_ARRAY_TASK_STEP", "2"},
                        {"SLURM_ARRAY_TASK_COUNT", "3"}});
    EXPECT_EQ(s.index, id / 2);
    EXPECT_EQ(s.count, 3);
  }
  // --shard wins
  s = ParseShard(
      "0/2", {{"SLURM_ARRAY_TASK_ID", "3"}, {"SLURM_ARRAY_TASK_COUNT", "4"}});
  EXPECT_EQ(s.index, 0);
  EXPECT_EQ(s.count, 2);
}

TEST(Eval, ParseShardNamesABadSlurmVariable) {
  EXPECT_TRUE(Contains(UsageErrorOf([] {
                         ParseShard("", {{"SLURM_ARRAY_TASK_ID", "x"},
                                         {"SLURM_ARRAY_TASK_COUNT", "4"}});
                       }),
                       "SLURM_ARRAY_TASK_ID='x'"));
  EXPECT_TRUE(Contains(UsageErrorOf([] {
                         ParseShard("", {{"SLURM_ARRAY_TASK_ID", "1"},
                                         {"SLURM_ARRAY_TASK_COUNT", "-4"}});
                       }),
                       "SLURM_ARRAY_TASK_COUNT='-4'"));
  // a stepped array without its STEP variable (--array=0-8:4 has ids 0, 4,
  // 8 and count 3): the shard of id 8 cannot be computed
  EXPECT_TRUE(Contains(UsageErrorOf([] {
                         ParseShard("", {{"SLURM_ARRAY_TASK_ID", "8"},
                                         {"SLURM_ARRAY_TASK_COUNT", "3"}});
                       }),
                       "the shards cannot be computed"));
  // a list of ids (--array=1,5,7): every task stops, not only some
  for (const char* id : {"1", "5", "7"}) {
    EXPECT_TRUE(Contains(UsageErrorOf([id] {
                           ParseShard("", {{"SLURM_ARRAY_TASK_ID", id},
                                           {"SLURM_ARRAY_TASK_MIN", "1"},
                                           {"SLURM_ARRAY_TASK_MAX", "7"},
                                           {"SLURM_ARRAY_TASK_COUNT", "3"}});
                         }),
                         "--array=0-2"))
        << id;
  }
  EXPECT_TRUE(Contains(UsageErrorOf([] {
                         ParseShard("", {{"SLURM_ARRAY_TASK_ID", "1"}});
                       }),
                       "SLURM_ARRAY_TASK_COUNT is not"));
}

// -------------------------------------------------------------- results --

// A fresh directory under the system's temp folder, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            fmt::format("climb_eval_test_{}_{}", test->name(), getpid());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

TEST(Eval, ValidResultRejectsTruncatedAndForeignFiles) {
  TempDir tmp;
  const fs::path file = tmp.path() / "r.json";
  RunRecord record;
  record.scenario = "exp1";
  record.model_source = "truth";
  record.outcome = "success";
  record.eval = EvalRecord{"exp1__s1__truth", 1.0, "logs/x.log", {}, {}, {}};
  const std::string good = RunRecordToJson(record);
  WriteText(file, good);
  EXPECT_TRUE(ValidResult(file, "exp1__s1__truth"));
  EXPECT_FALSE(ValidResult(file, "exp1__s2__truth"));
  // cut short, as by a crash in the middle of a non-atomic write
  WriteText(file, good.substr(0, good.size() / 2));
  EXPECT_FALSE(ValidResult(file, "exp1__s1__truth"));
  WriteText(file, "");
  EXPECT_FALSE(ValidResult(file, "exp1__s1__truth"));
  WriteText(file, R"({"run_id": "exp1__s1__truth"})");
  EXPECT_FALSE(ValidResult(file, "exp1__s1__truth"));
  // a run's own report.json, without eval's part
  record.eval.reset();
  WriteText(file, RunRecordToJson(record));
  EXPECT_FALSE(ValidResult(file, "exp1__s1__truth"));
  WriteText(file, R"([{"outcome": "success", "run_id": "exp1__s1__truth"}])");
  EXPECT_FALSE(ValidResult(file, "exp1__s1__truth"));
  EXPECT_FALSE(ValidResult(tmp.path() / "missing.json", "exp1__s1__truth"));
}

// --------------------------------------------------------------- engine --

// The start of every fake runner: reads the arguments of
// `climbsim run <scenario> --seed S --model M --out DIR [--time-limit T]`.
constexpr const char* kRunnerHead = R"(#!/bin/sh
scenario=$2
shift 2
while [ $# -gt 0 ]; do
  case $1 in
    --seed) seed=$2 ;;
    --model) model=$2 ;;
    --out) out=$2 ;;
    --time-limit) limit=$2 ;;
  esac
  shift 2
done
echo "fake run of $scenario seed $seed model $model into $out limit $limit"
)";

// A run record with placeholders that the fake runner fills in with sed:
// the one definition of the record, as `climbsim run` writes it.
std::string RecordTemplate() {
  RunRecord r;
  r.scenario = "@SCENARIO@";
  r.scenario_file = "@SCENARIO@";
  r.seed = 987654321;
  r.model_source = "@MODEL@";
  r.execution_mode = "closed loop";
  r.outcome = "@OUTCOME@";
  r.failure_reason = "no grasp";
  return RunRecordToJson(r);
}

// Writes a report after `sleep` seconds: success, or a failed climb for tem.
std::string ReportingRunner(double sleep) {
  std::string record = RecordTemplate();
  // a heredoc keeps the JSON's quotes as they are
  return fmt::format(R"(sleep {}
mkdir -p "$out"
outcome=success
[ "$model" = tem ] && outcome=failure
sed -e "s|@SCENARIO@|$scenario|g" -e "s|@MODEL@|$model|" \
    -e "s|@OUTCOME@|$outcome|" -e "s|987654321|$seed|" > "$out/report.json" <<'RECORD'
{}RECORD
)",
                     sleep, record);
}

fs::path WriteRunner(const fs::path& dir, const std::string& body) {
  static int count = 0;
  const fs::path file = dir / fmt::format("runner{}.sh", count++);
  WriteText(file, kRunnerHead + body);
  fs::permissions(file, fs::perms::owner_all, fs::perm_options::add);
  return file;
}

// An evaluation: two scenario files, a resolver that accepts existing files
// only, and the arguments of an evaluation into <tmp>/out.
struct Evaluation {
  Evaluation() {
    // the engine tests must not pick up a Slurm array they run in
    for (const char* name : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT",
                             "SLURM_ARRAY_TASK_MIN"})
      unsetenv(name);
    for (const char* name : {"a.yaml", "b.yaml"}) {
      WriteText(tmp.path() / name, "# a scenario\n");
      args.scenarios.push_back((tmp.path() / name).string());
    }
    args.seeds = "1..2";
    args.models = "truth,tem";
    args.out = (tmp.path() / "out").string();
    args.jobs = 2;
  }
  int Evaluate(const fs::path& runner) const {
    return scenarios::Evaluate(args, runner, Resolve);
  }
  static std::string Resolve(const std::string& arg) {
    if (!fs::exists(arg)) throw UsageError("scenario '" + arg + "' not found");
    return arg;
  }
  fs::path out() const { return args.out; }
  fs::path Result(const std::string& id) const {
    return out() / "runs" / (id + ".json");
  }
  std::vector<std::string> AllIds() const {
    return Ids(ExpandRuns(args.scenarios, ParseSeeds(args.seeds),
                          ParseModels(args.models)));
  }
  // the files in out/runs
  std::set<std::string> RunFiles() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(out() / "runs"))
      names.insert(e.path().filename().string());
    return names;
  }

  TempDir tmp;
  EvalOptions args;
};

TEST(Eval, EngineWritesOneResultPerRun) {
  Evaluation setup;
  setup.args.time_limit = 2.5;
  const fs::path runner = WriteRunner(setup.tmp.path(), ReportingRunner(0.2));
  // 8 runs, 2 at a time; failed climbs are results
  EXPECT_EQ(setup.Evaluate(runner), 0);
  const std::vector<std::string> ids = setup.AllIds();
  ASSERT_EQ(ids.size(), 8u);
  EXPECT_EQ(setup.RunFiles().size(), 8u);
  for (const std::string& id : ids) {
    ASSERT_TRUE(ValidResult(setup.Result(id), id)) << id;
    const json r = json::parse(ReadText(setup.Result(id)));
    EXPECT_EQ(r["outcome"], Contains(id, "__tem") ? "failure" : "success");
    EXPECT_EQ(r["log"], "logs/" + id + ".log");
    EXPECT_GE(r["wall_seconds"].get<double>(), 0.2);
    // the work folder of a good run is removed
    EXPECT_FALSE(fs::exists(setup.out() / "work" / id));
  }
  // the runner saw the run's arguments
  const std::string log = ReadText(setup.out() / "logs" / "b__s2__tem.log");
  EXPECT_TRUE(Contains(
      log, fmt::format("fake run of {} seed 2 model tem into "
                       "{} limit 2.5",
                       setup.args.scenarios[1],
                       (setup.out() / "work" / "b__s2__tem").string())))
      << log;
  const json record = json::parse(ReadText(setup.out() / "eval.json"));
  EXPECT_EQ(record["runs_total"], 8);
  EXPECT_EQ(record["jobs"], 2);

  // results are never overwritten without --resume
  EXPECT_TRUE(
      Contains(UsageErrorOf([&] { setup.Evaluate(runner); }), "use --resume"));
  // with it, nothing is left to run (a crashing runner is never started)
  setup.args.resume = true;
  const fs::path crashing = WriteRunner(setup.tmp.path(), "exit 1\n");
  EXPECT_EQ(setup.Evaluate(crashing), 0);
  EXPECT_EQ(setup.RunFiles().size(), 8u);
}

TEST(Eval, EngineRecordsCrashes) {
  Evaluation setup;
  setup.args.seeds = "1";
  setup.args.models = "truth";
  const fs::path runner =
      WriteRunner(setup.tmp.path(), "echo 'boom: no scene' >&2\nexit 1\n");
  EXPECT_EQ(setup.Evaluate(runner), 1);
  for (const std::string id : {"a__s1__truth", "b__s1__truth"}) {
    ASSERT_TRUE(ValidResult(setup.Result(id), id));
    const json r = json::parse(ReadText(setup.Result(id)));
    const std::string reason = "runner exited with code 1: boom: no scene";
    EXPECT_EQ(r["outcome"], "crash");
    EXPECT_EQ(r["failure_reason"], reason);
    EXPECT_EQ(r["failure"], (json{{"kind", "crash"},
                                  {"step", nullptr},
                                  {"member", nullptr},
                                  {"reason", reason}}));
    EXPECT_EQ(r["scenario"], id.substr(0, 1));
    EXPECT_EQ(r["seed"], 1);
    EXPECT_EQ(r["model_source"], "truth");
    EXPECT_EQ(r["run_id"], id);
  }
  // a crash is no result: --resume runs it again (here, now successfully)
  setup.args.resume = true;
  EXPECT_EQ(setup.Evaluate(WriteRunner(setup.tmp.path(), ReportingRunner(0))),
            0);
  for (const std::string id : {"a__s1__truth", "b__s1__truth"}) {
    const json r = json::parse(ReadText(setup.Result(id)));
    EXPECT_NE(r["outcome"], "crash") << id;
    EXPECT_EQ(r["run_id"], id);
  }
}

TEST(Eval, ARunsLastWordsReachItsResultWhenItsLogCannotTakeThem) {
  // run a's log is /dev/full, which fails every write with ENOSPC as a full
  // disk does: its error still reaches its result, which says the log is
  // incomplete
  Evaluation setup;
  setup.args.seeds = "1";
  setup.args.models = "truth";
  fs::create_directories(setup.out() / "logs");
  fs::create_symlink("/dev/full", setup.out() / "logs" / "a__s1__truth.log");
  const fs::path runner =
      WriteRunner(setup.tmp.path(), "echo 'boom: no room' >&2\nexit 1\n");
  EXPECT_EQ(setup.Evaluate(runner), 1);
  const json a = json::parse(ReadText(setup.Result("a__s1__truth")));
  EXPECT_EQ(a["failure_reason"],
            "runner exited with code 1: boom: no room (logs/a__s1__truth.log "
            "is incomplete: No space left on device)");
  const json b = json::parse(ReadText(setup.Result("b__s1__truth")));
  EXPECT_EQ(b["failure_reason"], "runner exited with code 1: boom: no room");
  // b's log holds all it wrote (the fake runner's own line first)
  const std::string log = ReadText(setup.out() / "logs" / "b__s1__truth.log");
  EXPECT_TRUE(Contains(log, "fake run of ") && log.size() > 14 &&
              log.substr(log.size() - 14) == "boom: no room\n")
      << log;
}

TEST(Eval, EngineTellsBadInputSignalsAndMissingReports) {
  Evaluation setup;
  setup.args.seeds = "1";
  setup.args.models = "truth";
  // exit 2: bad input
  EXPECT_EQ(setup.Evaluate(WriteRunner(setup.tmp.path(), "exit 2\n")), 2);
  // a signal, and a run that exits 0 without a report
  setup.args.resume = true;
  fs::remove_all(setup.out() / "runs");
  const fs::path runner = WriteRunner(setup.tmp.path(), R"(
case $scenario in
  *a.yaml) kill -SEGV $$ ;;
  *) mkdir -p "$out" ;;
esac
)");
  EXPECT_EQ(setup.Evaluate(runner), 1);
  const json a = json::parse(ReadText(setup.Result("a__s1__truth")));
  EXPECT_TRUE(Contains(a["failure_reason"], "runner killed by signal 11"))
      << a["failure_reason"];
  const json b = json::parse(ReadText(setup.Result("b__s1__truth")));
  EXPECT_EQ(b["failure_reason"],
            "runner exited with code 0 but wrote no "
            "work/b__s1__truth/report.json");
  // the work folder of a crashed run is kept
  EXPECT_TRUE(fs::exists(setup.out() / "work" / "b__s1__truth"));
}

TEST(Eval, EngineRejectsBadInputBeforeRunning) {
  Evaluation setup;
  const fs::path runner = WriteRunner(setup.tmp.path(), ReportingRunner(0));
  EvalOptions& args = setup.args;
  args.scenarios.push_back("no_such.yaml");
  EXPECT_EQ(UsageErrorOf([&] { setup.Evaluate(runner); }),
            "scenario 'no_such.yaml' not found");
  args.scenarios.pop_back();
  args.jobs = 0;
  EXPECT_EQ(UsageErrorOf([&] { setup.Evaluate(runner); }),
            "--jobs 0: expected an integer in 1..64");
  args.jobs = 1;
  args.time_limit = 3601;
  EXPECT_TRUE(Contains(UsageErrorOf([&] { setup.Evaluate(runner); }),
                       "--time-limit 3601: expected 0"));
  args.time_limit = 0;
  args.models = "truth,best";
  EXPECT_TRUE(Contains(UsageErrorOf([&] { setup.Evaluate(runner); }),
                       "'best' is not a model source"));
  EXPECT_FALSE(fs::exists(setup.out()));
}

// Runs Evaluate in a child process (its exit code is Evaluate's); returns
// the child's pid.
pid_t EvaluateInChild(const Evaluation& setup, const fs::path& runner) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    int code = 100;
    try {
      code = setup.Evaluate(runner);
    } catch (...) {
    }
    std::fflush(stdout);
    _exit(code);
  }
  return pid;
}

// Waits up to 10 s for `ready`.
bool WaitFor(const std::function<bool()>& ready) {
  for (int i = 0; i < 1000; ++i) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

std::set<std::string> Reports(const fs::path& work) {
  std::set<std::string> found;
  if (!fs::exists(work)) return found;
  for (const auto& e : fs::directory_iterator(work)) {
    if (fs::exists(e.path() / "report.json"))
      found.insert(e.path().filename().string());
  }
  return found;
}

TEST(Eval, ResumeFinishesAnEvalThatWasKilled) {
  Evaluation setup;
  const std::vector<std::string> ids = setup.AllIds();
  const fs::path slow = WriteRunner(setup.tmp.path(), ReportingRunner(0.4));
  const pid_t eval = EvaluateInChild(setup, slow);
  ASSERT_GT(eval, 0);
  // kill eval as soon as it has its first result (8 runs of 0.4 s, 2 at a
  // time, take 1.6 s)
  ASSERT_TRUE(WaitFor([&] { return fs::exists(setup.Result(ids[0])); }));
  kill(eval, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(eval, &status, 0), eval);
  ASSERT_TRUE(WIFSIGNALED(status));
  // the runs died with it: no runner writes a report afterwards
  const std::set<std::string> reports = Reports(setup.out() / "work");
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  EXPECT_EQ(Reports(setup.out() / "work"), reports);
  EXPECT_LT(setup.RunFiles().size(), ids.size());

  // what a kill can leave: a corrupt result, a result's temporary file and
  // the record's (killed while writing eval.json: CI's cli.faults found one)
  WriteText(setup.Result(ids[0]), R"({"outcome": "succ)");
  WriteText(setup.out() / "runs" / (ids[1] + ".json.tmp-12345"), "{");
  WriteText(setup.out() / "eval.json.tmp-12345", "{");
  setup.args.resume = true;
  EXPECT_EQ(setup.Evaluate(WriteRunner(setup.tmp.path(), ReportingRunner(0))),
            0);
  std::set<std::string> expected;
  for (const std::string& id : ids) {
    EXPECT_TRUE(ValidResult(setup.Result(id), id)) << id;
    expected.insert(id + ".json");
  }
  // exactly one file per run, nothing temporary
  EXPECT_EQ(setup.RunFiles(), expected);
  EXPECT_FALSE(fs::exists(setup.out() / "eval.json.tmp-12345"));
  EXPECT_TRUE(fs::exists(setup.out() / "eval.json"));
}

TEST(Eval, SigtermStopsTheRunsWithoutResults) {
  Evaluation setup;
  const fs::path slow = WriteRunner(setup.tmp.path(), ReportingRunner(5));
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t eval = EvaluateInChild(setup, slow);
  ASSERT_GT(eval, 0);
  // once the second run has started (its log exists), eval has its signals
  ASSERT_TRUE(WaitFor(
      [&] { return fs::exists(setup.out() / "logs" / "a__s1__tem.log"); }));
  kill(eval, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(eval, &status, 0), eval);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
  // it did not wait for the 5 s runs, and wrote no result for them
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                .count(),
            4.0);
  EXPECT_TRUE(setup.RunFiles().empty());
}

}  // namespace
}  // namespace climb::scenarios
