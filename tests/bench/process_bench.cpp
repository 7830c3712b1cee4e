// Whole processes, as a script runs them: fit-plant on the bundled two-minute 120 Hz chirp log
// (14,400 rows) and on the 155 s stepped-sine log, from exec to exit, writing the plant set to a
// scratch file (issue goal: under 40 ms). Also a tool's bare start (--help), which is what every
// call of a script pays before reading anything.
#include <benchmark/benchmark.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

extern char** environ;

namespace {

const std::string kBin = LOOPSMITH_BIN_DIR;
const std::string kLogs = std::string(LOOPSMITH_DATA_DIR) + "/titan2/logs/";

// Runs argv to its exit with stdout and stderr to /dev/null; false if it did not exit 0.
bool run(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return false;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::string scratch() {
  const char* t = std::getenv("TMPDIR");
  return std::string(t ? t : "/tmp") + "/loopsmith_process_bench_plants.toml";
}

void fit(benchmark::State& state, const std::string& log) {
  const std::vector<std::string> args{kBin + "/fit-plant", kLogs + log, "-o", scratch()};
  for (auto _ : state)
    if (!run(args)) {
      state.SkipWithError(("fit-plant failed on " + log).c_str());
      break;
    }
}

void BM_fit_plant_process_two_minute_chirp(benchmark::State& state) { fit(state, "posture1_chirp.csv"); }
BENCHMARK(BM_fit_plant_process_two_minute_chirp)->UseRealTime()->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_fit_plant_process_stepped_155s(benchmark::State& state) { fit(state, "posture1_stepped.csv"); }
BENCHMARK(BM_fit_plant_process_stepped_155s)->UseRealTime()->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_tool_start_help(benchmark::State& state) {
  const std::vector<std::string> args{kBin + "/fit-plant", "--help"};
  for (auto _ : state)
    if (!run(args)) {
      state.SkipWithError("fit-plant --help failed");
      break;
    }
}
BENCHMARK(BM_tool_start_help)->UseRealTime()->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
