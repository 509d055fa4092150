#include "scenarios/eval.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "models/files.h"
#include "scenarios/process.h"
#include "scenarios/run.h"
#include "scenarios/run_record.h"
#include "scenarios/scenario.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxSeeds = 100000;
// what `climbsim run --seed` and `--time-limit` accept
constexpr long long kMaxSeed = 4294967295;
constexpr double kMaxTimeLimit = 3600;
// after the first SIGINT/SIGTERM, children that are still running after
// this long get SIGKILL
constexpr double kTermGraceSeconds = 10;
// the longest log line quoted in a crash reason
constexpr std::size_t kMaxReasonLine = 300;
// what `climbsim run` exits with on bad input
constexpr int kExitBadInput = 2;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  // getline drops a trailing empty part ("1,"): keep it so it is reported
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

// A non-negative decimal integer that is all of `text` (no sign, no
// spaces); nullopt otherwise or on overflow.
template <typename Int>
std::optional<Int> NonNegative(const std::string& text) {
  if (text.empty() || text[0] < '0' || text[0] > '9') return std::nullopt;
  Int value{};
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

std::string Join(const std::vector<std::string>& parts) {
  std::string joined;
  for (const std::string& p : parts) joined += (joined.empty() ? "" : ", ") + p;
  return joined;
}

// ------------------------------------------------------------ seeds --

long long SeedOf(const std::string& part, const std::string& text) {
  const std::optional<long long> seed = NonNegative<long long>(part);
  if (!seed || *seed > kMaxSeed) {
    throw UsageError(fmt::format(
        "--seeds '{}': '{}' is not a seed; expected A..B, N or a comma list "
        "like 1,3,5 of integers in 0..{}",
        text, part, kMaxSeed));
  }
  return *seed;
}

std::string ScenarioStem(const std::string& scenario) {
  const std::string stem = fs::path(scenario).stem().string();
  if (stem.empty()) {
    throw UsageError(fmt::format(
        "scenario '{}': it has no file stem to name its runs after; give a "
        ".yaml file or a shipped scenario name",
        scenario));
  }
  return stem;
}

void CheckModel(const std::string& model, const std::string& text) {
  const std::vector<std::string>& sources = ModelSources();
  if (std::find(sources.begin(), sources.end(), model) == sources.end()) {
    throw UsageError(
        fmt::format("--models '{}': '{}' is not a model source; allowed: {}",
                    text, model, Join(ModelSources())));
  }
}

// ------------------------------------------------------------ shard --

Shard ShardOf(const std::string& text) {
  const std::vector<std::string> parts = Split(text, '/');
  std::optional<int> index, count;
  if (parts.size() == 2) {
    index = NonNegative<int>(parts[0]);
    count = NonNegative<int>(parts[1]);
  }
  if (!index || !count || *count < 1 || *index >= *count) {
    throw UsageError(fmt::format(
        "--shard '{}': expected i/n with integers 0 <= i < n, e.g. 0/4", text));
  }
  return {*index, *count};
}

// The value of a Slurm variable, which must be a non-negative int.
int SlurmValue(const std::map<std::string, std::string>& env,
               const std::string& name) {
  const std::string& text = env.at(name);
  const std::optional<int> value = NonNegative<int>(text);
  if (!value) {
    throw UsageError(fmt::format(
        "{}='{}': expected a non-negative integer; fix the job array or pass "
        "--shard i/n",
        name, text));
  }
  return *value;
}

// ---------------------------------------------------------- results --

// The run record in `file`; none, with *problem set, when there is no
// valid one (missing, truncated, of another schema, not a run record).
std::optional<RunRecord> TryReadRecord(const fs::path& file,
                                       std::string* problem) {
  try {
    return ReadRunRecord(file.string());
  } catch (const RunRecordError& e) {
    *problem = e.what();
    return std::nullopt;
  }
}

// The result for run_id in `file`; none, with *problem set, when there is
// no valid one.
std::optional<RunRecord> TryReadResult(const fs::path& file,
                                       const std::string& run_id,
                                       std::string* problem) {
  std::optional<RunRecord> result = TryReadRecord(file, problem);
  if (!result) return std::nullopt;
  if (!result->eval) {
    *problem = "it has no run_id (it is not an eval result)";
    return std::nullopt;
  }
  if (result->eval->run_id != run_id) {
    *problem = fmt::format("its run_id is \"{}\", expected \"{}\"",
                           result->eval->run_id, run_id);
    return std::nullopt;
  }
  return result;
}

// Why a result is not a success, for the progress line.
std::string ReasonOf(const RunRecord& result) {
  std::string reason = result.failure_reason;
  if (reason.empty() && result.failure) reason = result.failure->reason;
  return reason.empty() ? "no reason given" : reason;
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// This process's argv, from /proc/self/cmdline.
std::vector<std::string> CommandLine() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> argv;
  std::string arg;
  while (std::getline(in, arg, '\0')) argv.push_back(arg);
  return argv;
}

std::map<std::string, std::string> SlurmEnvironment() {
  std::map<std::string, std::string> env;
  for (const char* name :
       {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX", "SLURM_ARRAY_TASK_STEP"}) {
    if (const char* value = std::getenv(name)) env[name] = value;
  }
  return env;
}

// --------------------------------------------------------- the layout --

// Where eval keeps what, under DIR.
struct Layout {
  explicit Layout(const fs::path& dir)
      : out(dir), runs(dir / "runs"), logs(dir / "logs"), work(dir / "work") {}
  fs::path Result(const std::string& id) const { return runs / (id + ".json"); }
  fs::path Log(const std::string& id) const { return logs / (id + ".log"); }
  fs::path Work(const std::string& id) const { return work / id; }

  fs::path out, runs, logs, work;
};

// what models::WriteFileAtomically leaves when it is killed:
// "<name>.tmp-<pid>"
bool IsTempFile(const fs::path& p) {
  return p.filename().string().find(".tmp-") != std::string::npos;
}

bool IsResultFile(const fs::path& p) {
  return p.extension() == ".json" && p.filename().string()[0] != '.';
}

// the run id of a result file or of its temporary file
std::string RunIdOf(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.substr(0, name.find(".json"));
}

// Removes what an earlier, killed attempt of a run left in DIR/work: its
// --out and the staging siblings climbsim's StagedOutputDir writes
// (".<id>.partial-<pid>").
void RemoveStaleWork(const Layout& layout, const std::string& id) {
  fs::remove_all(layout.Work(id));
  const std::string partial = "." + id + ".partial-";
  for (const fs::directory_entry& e : fs::directory_iterator(layout.work)) {
    if (e.path().filename().string().rfind(partial, 0) == 0)
      fs::remove_all(e.path());
  }
}

// ---------------------------------------------------------- signals --

// While alive: SIGINT, SIGTERM and SIGCHLD are blocked and taken one at a
// time with sigtimedwait() (no handlers, no lost wake-ups), and SIGCHLD has
// its default action so that children can be waited for.
class BlockedSignals {
 public:
  BlockedSignals() {
    sigemptyset(&set_);
    for (int sig : {SIGINT, SIGTERM, SIGCHLD}) sigaddset(&set_, sig);
    pthread_sigmask(SIG_BLOCK, &set_, &old_mask_);
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(SIGCHLD, &dfl, &old_chld_);
    fd_ = signalfd(-1, &set_, SFD_NONBLOCK | SFD_CLOEXEC);
  }
  ~BlockedSignals() {
    if (fd_ >= 0) close(fd_);
    sigaction(SIGCHLD, &old_chld_, nullptr);
    pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
  }
  BlockedSignals(const BlockedSignals&) = delete;
  BlockedSignals& operator=(const BlockedSignals&) = delete;

  /// The signal that arrived within `seconds`, or 0.
  int Wait(double seconds) const {
    timespec timeout{};
    timeout.tv_sec = static_cast<time_t>(seconds);
    timeout.tv_nsec = static_cast<long>((seconds - timeout.tv_sec) * 1e9);
    const int sig = sigtimedwait(&set_, nullptr, &timeout);
    return sig > 0 ? sig : 0;
  }
  /// The mask to give children (the one before eval).
  const sigset_t& old_mask() const { return old_mask_; }
  /// Readable while one of the signals is pending (poll it with the runs'
  /// output; Wait takes the signal), or -1.
  int fd() const { return fd_; }

 private:
  int fd_{-1};
  sigset_t set_;
  sigset_t old_mask_;
  struct sigaction old_chld_ {};
};

// ------------------------------------------------------------ engine --

// Counts of the shard's results (the ones run now and the earlier ones).
struct Tally {
  void Add(const RunRecord& result, bool earlier) {
    if (result.outcome == "success") {
      ++success;
    } else if (result.outcome == "crash") {
      ++crash;
      if (result.eval && result.eval->exit_code == kExitBadInput) ++bad_input;
    } else {
      ++failure;
    }
    if (earlier) ++from_earlier;
  }
  int success{0}, failure{0}, crash{0}, bad_input{0}, from_earlier{0};
};

// What Evaluate works from, once the input is checked.
struct Plan {
  std::vector<RunSpec> all_runs;
  std::vector<RunSpec> runs;  // this shard's
  Shard shard;
  std::string shard_source;                  // --shard | slurm | all
  std::map<std::string, std::string> files;  // scenario argument -> file
};

void CheckArgs(const EvalOptions& args) {
  if (args.scenarios.empty())
    throw UsageError("eval: no scenario given; name one or more scenarios");
  if (args.out.empty())
    throw UsageError("--out is empty: give the output directory");
  if (args.jobs < 1 || args.jobs > kMaxEvalJobs) {
    throw UsageError(fmt::format("--jobs {}: expected an integer in 1..{}",
                                 args.jobs, kMaxEvalJobs));
  }
  if (!(args.time_limit >= 0 && args.time_limit <= kMaxTimeLimit)) {
    throw UsageError(fmt::format(
        "--time-limit {}: expected 0 (the run's default) or seconds <= {}",
        args.time_limit, kMaxTimeLimit));
  }
}

Plan MakePlan(
    const EvalOptions& args,
    const std::function<std::string(const std::string&)>& resolve_scenario) {
  CheckArgs(args);
  Plan plan;
  const std::vector<long long> seeds = ParseSeeds(args.seeds);
  const std::vector<std::string> models = ParseModels(args.models);
  // each scenario argument must name a file before anything runs
  for (const std::string& arg : args.scenarios) {
    if (plan.files.count(arg)) continue;
    const std::string file = resolve_scenario(arg);
    if (!fs::is_regular_file(file)) {
      throw UsageError(fmt::format(
          "scenario '{}': {} is not a file; give a .yaml file or a shipped "
          "scenario name",
          arg, file));
    }
    plan.files[arg] = file;
  }
  plan.all_runs = ExpandRuns(args.scenarios, seeds, models);
  const std::map<std::string, std::string> env = SlurmEnvironment();
  plan.shard = ParseShard(args.shard, env);
  plan.shard_source = !args.shard.empty()                ? "--shard"
                      : env.count("SLURM_ARRAY_TASK_ID") ? "slurm"
                                                         : "all";
  plan.runs = SelectShard(plan.all_runs, plan.shard);
  return plan;
}

class Engine {
 public:
  Engine(const EvalOptions& args, const fs::path& runner, Plan plan)
      : args_(args),
        runner_(runner),
        plan_(std::move(plan)),
        layout_(args.out),
        // shards share DIR: each one only looks at the files of its runs
        sharded_(plan_.shard.count > 1) {}

  ~Engine() {
    // only reached with children left when an exception unwinds
    for (const auto& [pid, child] : running_) kill(pid, SIGKILL);
    for (const auto& [pid, child] : running_) waitpid(pid, nullptr, 0);
  }
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  int Run() {
    start_ = Clock::now();
    PrepareOutput();
    const std::vector<RunSpec> todo = CollectTodo();
    WriteEvalRecord(todo.size());
    fmt::print(
        "eval: {} runs to do ({} in the shard {}/{}, {} with results), "
        "{} at a time; results in {}\n",
        todo.size(), plan_.runs.size(), plan_.shard.index, plan_.shard.count,
        plan_.runs.size() - todo.size(), args_.jobs, layout_.runs.string());
    Schedule(todo);
    PrintSummary();
    return ExitCode();
  }

 private:
  struct Child {
    RunSpec run;
    Clock::time_point start;
    std::unique_ptr<OutputLog> log;
  };

  // --- before the runs

  void PrepareOutput() {
    if (fs::exists(layout_.out) && !fs::is_directory(layout_.out)) {
      throw UsageError(fmt::format("--out {}: it exists and is not a directory",
                                   layout_.out.string()));
    }
    for (const fs::path& dir : {layout_.runs, layout_.logs, layout_.work})
      fs::create_directories(dir);
    if (!args_.resume) RefuseExistingResults();
    RemoveStaleTempFiles();
  }

  // Results are never overwritten silently: without --resume, DIR/runs
  // must not hold results (of this shard's runs, when sharded).
  void RefuseExistingResults() const {
    std::vector<std::string> found;
    if (sharded_) {
      for (const RunSpec& run : plan_.runs) {
        if (fs::exists(layout_.Result(run.id)))
          found.push_back(layout_.Result(run.id).filename().string());
      }
    } else {
      for (const fs::directory_entry& e :
           fs::directory_iterator(layout_.runs)) {
        if (IsResultFile(e.path()))
          found.push_back(e.path().filename().string());
      }
    }
    if (found.empty()) return;
    std::sort(found.begin(), found.end());
    throw UsageError(fmt::format(
        "--out {}: {} already holds {} result file(s) (e.g. {}); use --resume "
        "to finish that evaluation, or another --out",
        layout_.out.string(), layout_.runs.string(), found.size(), found[0]));
  }

  // what a killed attempt left half-written: the temporary files of the
  // results and of the record. A shard removes only its own runs' and its
  // own record's: the others may be being written by another shard now
  void RemoveStaleTempFiles() const {
    std::set<std::string> ours;
    for (const RunSpec& run : plan_.runs) ours.insert(run.id);
    std::vector<fs::path> stale;
    for (const fs::directory_entry& e : fs::directory_iterator(layout_.runs)) {
      if (IsTempFile(e.path()) && (!sharded_ || ours.count(RunIdOf(e.path()))))
        stale.push_back(e.path());
    }
    const std::string record_temp = RecordName() + ".tmp-";
    for (const fs::directory_entry& e : fs::directory_iterator(layout_.out)) {
      if (e.path().filename().string().rfind(record_temp, 0) == 0)
        stale.push_back(e.path());
    }
    for (const fs::path& p : stale) fs::remove(p);
  }

  // The shard's runs without a valid result, or whose runner crashed (a
  // crash is no result of the climb: it may have been the machine, e.g. a
  // full disk); the other results are counted.
  std::vector<RunSpec> CollectTodo() {
    std::vector<RunSpec> todo;
    for (const RunSpec& run : plan_.runs) {
      const fs::path file = layout_.Result(run.id);
      if (args_.resume && fs::exists(file)) {
        std::string problem;
        std::optional<RunRecord> result = TryReadResult(file, run.id, &problem);
        if (result && result->outcome != "crash") {
          tally_.Add(*result, /*earlier=*/true);
          continue;
        }
        if (result) {
          fmt::print("eval: {} crashed earlier ({}): rerunning it\n", run.id,
                     ReasonOf(*result));
        } else {
          fmt::print("eval: {} is not a valid result ({}): rerunning {}\n",
                     file.string(), problem, run.id);
        }
      }
      todo.push_back(run);
    }
    return todo;
  }

  void WriteEvalRecord(std::size_t todo) const {
    json args = {{"scenarios", args_.scenarios},
                 {"seeds", args_.seeds},
                 {"models", args_.models},
                 {"out", args_.out},
                 {"shard", args_.shard},
                 {"resume", args_.resume},
                 {"jobs", args_.jobs},
                 {"keep_work", args_.keep_work},
                 {"time_limit", args_.time_limit}};
    char host[256] = "";
    gethostname(host, sizeof host - 1);
    // in an array, the array's job id (SLURM_JOB_ID is the task's own)
    const char* array_job = std::getenv("SLURM_ARRAY_JOB_ID");
    const char* job = array_job ? array_job : std::getenv("SLURM_JOB_ID");
    const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
    const json record = {{"command", CommandLine()},
                         {"args", args},
                         {"runner", runner_.string()},
                         {"runs_total", plan_.all_runs.size()},
                         {"runs_in_shard", plan_.runs.size()},
                         {"runs_to_do", todo},
                         {"shard",
                          {{"index", plan_.shard.index},
                           {"count", plan_.shard.count},
                           {"source", plan_.shard_source}}},
                         {"jobs", args_.jobs},
                         {"start_time", UtcNow()},
                         {"host", host},
                         {"slurm_job_id", job ? json(job) : json()},
                         {"slurm_array_task_id", task ? json(task) : json()}};
    models::WriteFileAtomically(layout_.out / RecordName(),
                                record.dump(2) + "\n",
                                /*durable=*/true);
  }

  // the file the evaluation's (or this shard's) record goes to, in DIR
  std::string RecordName() const {
    return sharded_ ? fmt::format("eval.shard-{}-of-{}.json", plan_.shard.index,
                                  plan_.shard.count)
                    : "eval.json";
  }

  // --- the runs

  void Schedule(const std::vector<RunSpec>& todo) {
    BlockedSignals signals;
    todo_count_ = todo.size();
    std::size_t next = 0;
    while (true) {
      // start in list order while there is room
      while (interrupt_ == 0 && next < todo.size() &&
             running_.size() < static_cast<std::size_t>(args_.jobs)) {
        Start(todo[next++], signals);
      }
      // all done, or interrupted and the last child gone
      if (running_.empty()) break;
      // a child's exit, a signal, output, or a time-out to look again;
      // then take whatever signals are pending
      std::vector<OutputLog*> logs;
      for (auto& [pid, child] : running_) logs.push_back(child.log.get());
      WaitAndDrain(logs, signals.fd(), 1.0);
      for (int sig = signals.Wait(0); sig != 0; sig = signals.Wait(0))
        OnSignal(sig);
      ReapFinished();
      if (interrupt_ != 0 && !killed_ &&
          SecondsSince(interrupt_time_) > kTermGraceSeconds) {
        SignalChildren(SIGKILL);
      }
    }
  }

  void Start(const RunSpec& run, const BlockedSignals& signals) {
    RemoveStaleWork(layout_, run.id);
    ProcessSpec spec;
    spec.argv = {runner_.string(),
                 "run",
                 plan_.files.at(run.scenario),
                 "--seed",
                 std::to_string(run.seed),
                 "--model",
                 run.model,
                 "--out",
                 layout_.Work(run.id).string()};
    if (args_.time_limit > 0) {
      spec.argv.push_back("--time-limit");
      spec.argv.push_back(fmt::format("{}", args_.time_limit));
    }
    // eval writes the run's log and keeps its last line for the result,
    // which a full disk cannot take from it; the run dies with eval, even
    // when eval is SIGKILLed
    auto log = std::make_unique<OutputLog>(layout_.Log(run.id));
    spec.pipe_output = true;
    spec.die_with_parent = true;
    spec.signal_mask = &signals.old_mask();
    const Clock::time_point start = Clock::now();
    const Process child = StartProcess(spec);
    log->Attach(child.output);
    running_[child.pid] = Child{run, start, std::move(log)};
  }

  void ReapFinished() {
    for (auto it = running_.begin(); it != running_.end();) {
      int status = 0;
      const pid_t pid = waitpid(it->first, &status, WNOHANG);
      if (pid == 0 || (pid < 0 && errno == EINTR)) {
        ++it;
        continue;
      }
      Child child = std::move(it->second);
      it = running_.erase(it);
      // what it wrote before it ended (a process it started may keep the
      // pipe open: what is not there yet is not waited for)
      child.log->Drain();
      if (pid < 0) {
        throw std::runtime_error(fmt::format("waitpid for {}: {}", child.run.id,
                                             std::strerror(errno)));
      }
      Finish(child, status, SecondsSince(child.start));
    }
  }

  void OnSignal(int sig) {
    if (sig != SIGINT && sig != SIGTERM) return;
    if (interrupt_ == 0) {
      interrupt_ = sig;
      interrupt_time_ = Clock::now();
      fmt::print(stderr,
                 "eval: signal {}: stopping {} running run(s) (SIGTERM); no "
                 "results for them; a second signal kills them\n",
                 sig, running_.size());
      SignalChildren(SIGTERM);
    } else {
      SignalChildren(SIGKILL);
    }
  }

  void SignalChildren(int sig) {
    for (const auto& [pid, child] : running_) kill(pid, sig);
    if (sig == SIGKILL) killed_ = true;
  }

  // --- after a run

  void Finish(const Child& child, int status, double seconds) {
    const RunSpec& run = child.run;
    const fs::path report_file = layout_.Work(run.id) / "report.json";
    std::string problem = "no report";
    std::optional<RunRecord> report;
    const bool exited_ok = Succeeded(status);
    if (exited_ok) report = TryReadRecord(report_file, &problem);
    // a run that did not finish by itself after the signal gets no result
    if (interrupt_ != 0 && !report) {
      fmt::print("eval: {}: interrupted, no result\n", run.id);
      std::fflush(stdout);
      return;
    }
    RunRecord result =
        report ? std::move(*report)
               : CrashResult(run, status, exited_ok, problem, *child.log);
    EvalRecord& e = result.eval.emplace();
    e.run_id = run.id;
    e.wall_seconds = seconds;
    e.log = "logs/" + run.id + ".log";
    if (!report) {
      e.work = "work/" + run.id;
      e.exit_code = exited_ok           ? 0
                    : WIFEXITED(status) ? WEXITSTATUS(status)
                                        : std::optional<int>();
      if (WIFSIGNALED(status)) e.signal = WTERMSIG(status);
    }
    models::WriteFileAtomically(layout_.Result(run.id), RunRecordToJson(result),
                                /*durable=*/true);
    // keep the work of a crashed run for debugging; the log of a good run
    // says where its report went
    if (report && !args_.keep_work) {
      fs::remove_all(layout_.Work(run.id));
      std::ofstream(layout_.Log(run.id), std::ios::app)
          << "eval: the run's report.json is now runs/" << run.id
          << ".json (work/" << run.id << " was removed)\n";
    }
    tally_.Add(result, /*earlier=*/false);
    PrintFinished(run, result, seconds);
  }

  // the record of a run that left no valid report of its own
  RunRecord CrashResult(const RunSpec& run, int status, bool exited_ok,
                        const std::string& problem,
                        const OutputLog& log) const {
    const std::string report_name = "work/" + run.id + "/report.json";
    std::string reason;
    if (exited_ok) {
      reason = fs::exists(layout_.Work(run.id) / "report.json")
                   ? fmt::format(
                         "runner exited with code 0 but {} is not a "
                         "report: {}",
                         report_name, problem)
                   : fmt::format("runner exited with code 0 but wrote no {}",
                                 report_name);
    } else {
      reason = "runner " + DescribeWaitStatus(status);
      const std::string last = log.LastLine(kMaxReasonLine);
      if (!last.empty()) reason += ": " + last;
      if (log.write_error() != 0) {
        reason += fmt::format(" (logs/{}.log is incomplete: {})", run.id,
                              std::strerror(log.write_error()));
      }
    }
    RunRecord r;
    r.scenario = ScenarioStem(run.scenario);
    r.scenario_file = plan_.files.at(run.scenario);
    r.seed = static_cast<std::uint64_t>(run.seed);
    r.model_source = run.model;
    r.outcome = "crash";
    r.failure_reason = reason;
    r.failure = FailureRecord{"crash", std::nullopt, std::nullopt, reason};
    return r;
  }

  void PrintFinished(const RunSpec& run, const RunRecord& result,
                     double seconds) {
    ++done_;
    if (result.outcome == "success") {
      fmt::print("[{}/{}] {}: success ({:.1f} s)\n", done_, todo_count_, run.id,
                 seconds);
    } else {
      fmt::print("[{}/{}] {}: {}: {} ({:.1f} s)\n", done_, todo_count_, run.id,
                 result.outcome, ReasonOf(result), seconds);
    }
    std::fflush(stdout);
  }

  void PrintSummary() const {
    const int results = tally_.success + tally_.failure + tally_.crash;
    std::string line = fmt::format(
        "eval: {} results in {:.1f} s: {} success, {} failure, {} crash",
        results, SecondsSince(start_), tally_.success, tally_.failure,
        tally_.crash);
    if (tally_.from_earlier > 0)
      line += fmt::format(" ({} from earlier results)", tally_.from_earlier);
    if (tally_.bad_input > 0) {
      line += fmt::format(
          "; {} run(s) exited with code 2 (bad input, see "
          "their logs)",
          tally_.bad_input);
    }
    if (interrupt_ != 0) {
      line += fmt::format(
          "; interrupted by signal {}: {} run(s) without a result, finish "
          "with --resume",
          interrupt_, plan_.runs.size() - results);
    }
    fmt::print("{}\n", line);
    std::fflush(stdout);
  }

  int ExitCode() const {
    if (interrupt_ != 0) return 128 + interrupt_;
    if (tally_.bad_input > 0) return kExitBadInput;
    return tally_.crash > 0 ? 1 : 0;
  }

  const EvalOptions& args_;
  const fs::path runner_;
  const Plan plan_;
  const Layout layout_;
  const bool sharded_;
  std::map<pid_t, Child> running_;
  Tally tally_;
  Clock::time_point start_;
  std::size_t todo_count_{0};
  std::size_t done_{0};
  int interrupt_{0};
  Clock::time_point interrupt_time_;
  bool killed_{false};
};

}  // namespace

// ----------------------------------------------------------- public --

std::vector<long long> ParseSeeds(const std::string& text) {
  if (text.empty()) {
    throw UsageError(
        "--seeds is empty: expected A..B, N or a comma list like 1,3,5");
  }
  std::vector<long long> seeds;
  for (const std::string& item : Split(text, ',')) {
    const std::size_t dots = item.find("..");
    const long long first = SeedOf(item.substr(0, dots), text);
    const long long last =
        dots == std::string::npos ? first : SeedOf(item.substr(dots + 2), text);
    if (first > last) {
      throw UsageError(fmt::format(
          "--seeds '{}': the range {} is empty ({} > {}); write A..B with "
          "A <= B",
          text, item, first, last));
    }
    // compared as a difference so that a huge range cannot overflow
    if (static_cast<unsigned long long>(last - first) >=
        kMaxSeeds - seeds.size()) {
      throw UsageError(
          fmt::format("--seeds '{}': more than {} seeds; split the evaluation",
                      text, kMaxSeeds));
    }
    for (long long s = first; s <= last; ++s) seeds.push_back(s);
  }
  return seeds;
}

std::vector<std::string> ParseModels(const std::string& text) {
  if (text.empty()) {
    throw UsageError(
        fmt::format("--models is empty: expected a comma list of {}",
                    Join(ModelSources())));
  }
  const std::vector<std::string> models = Split(text, ',');
  for (const std::string& model : models) CheckModel(model, text);
  return models;
}

std::vector<RunSpec> ExpandRuns(const std::vector<std::string>& scenarios,
                                const std::vector<long long>& seeds,
                                const std::vector<std::string>& models) {
  for (const std::string& model : models) CheckModel(model, model);
  std::vector<RunSpec> runs;
  std::map<std::string, std::string> scenario_of_id;
  for (const std::string& scenario : scenarios) {
    const std::string stem = ScenarioStem(scenario);
    for (long long seed : seeds) {
      for (const std::string& model : models) {
        RunSpec run{fmt::format("{}__s{}__{}", stem, seed, model), scenario,
                    model, seed};
        const auto [it, added] = scenario_of_id.emplace(run.id, scenario);
        if (!added) {
          throw UsageError(fmt::format(
              "run id '{}' would appear twice (scenarios '{}' and '{}'): "
              "scenario arguments need distinct file stems, and seeds and "
              "models must not repeat",
              run.id, it->second, scenario));
        }
        runs.push_back(std::move(run));
      }
    }
  }
  return runs;
}

Shard ParseShard(const std::string& text,
                 const std::map<std::string, std::string>& env) {
  if (!text.empty()) return ShardOf(text);
  if (!env.count("SLURM_ARRAY_TASK_ID")) return {};
  if (!env.count("SLURM_ARRAY_TASK_COUNT")) {
    throw UsageError(fmt::format(
        "SLURM_ARRAY_TASK_ID='{}' is set but SLURM_ARRAY_TASK_COUNT is not; "
        "pass --shard i/n",
        env.at("SLURM_ARRAY_TASK_ID")));
  }
  // the task ids are min, min + step, ..., max (Slurm sets MAX and STEP;
  // without them the array is taken as contiguous)
  const int id = SlurmValue(env, "SLURM_ARRAY_TASK_ID");
  const int count = SlurmValue(env, "SLURM_ARRAY_TASK_COUNT");
  const auto value_or = [&](const char* name, int fallback) {
    return env.count(name) ? SlurmValue(env, name) : fallback;
  };
  const int min = value_or("SLURM_ARRAY_TASK_MIN", 0);
  const int step = std::max(1, value_or("SLURM_ARRAY_TASK_STEP", 1));
  const int max = value_or("SLURM_ARRAY_TASK_MAX", min + (count - 1) * step);
  if (count < 1 || max - min != (count - 1) * step || id < min || id > max ||
      (id - min) % step != 0) {
    // every task of such an array stops here, so that none runs a share
    // of a run list that the others do not complement
    throw UsageError(fmt::format(
        "SLURM_ARRAY_TASK_ID={} MIN={} MAX={} STEP={} COUNT={}: the task ids "
        "are not MIN, MIN+STEP, ..., MAX, so the shards cannot be computed "
        "(a list of task ids?); use a range such as --array=0-{} or "
        "--array=0-{}:{}, or pass --shard i/n",
        id, min, max, step, count, std::max(count - 1, 0),
        std::max(count - 1, 0) * step, step));
  }
  return {(id - min) / step, count};
}

std::vector<RunSpec> SelectShard(const std::vector<RunSpec>& runs,
                                 Shard shard) {
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    throw std::invalid_argument(
        fmt::format("SelectShard: shard {}/{} is not 0 <= i < n", shard.index,
                    shard.count));
  }
  std::vector<RunSpec> selected;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    if (k % static_cast<std::size_t>(shard.count) ==
        static_cast<std::size_t>(shard.index))
      selected.push_back(runs[k]);
  }
  return selected;
}

bool ValidResult(const fs::path& file, const std::string& run_id) {
  std::string problem;
  return TryReadResult(file, run_id, &problem).has_value();
}

int Evaluate(
    const EvalOptions& args, const fs::path& runner,
    const std::function<std::string(const std::string&)>& resolve_scenario) {
  Plan plan = MakePlan(args, resolve_scenario);
  if (!fs::exists(runner)) {
    throw std::runtime_error(
        fmt::format("Evaluate: the runner {} does not exist", runner.string()));
  }
  Engine engine(args, runner, std::move(plan));
  return engine.Run();
}

}  // namespace climb::scenarios
