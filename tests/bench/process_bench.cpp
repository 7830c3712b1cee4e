// Whole processes, as a script runs them: fit-plant on the bundled two-minute 120 Hz chirp log
// (14,400 rows) and on the 155 s stepped-sine log, from exec to exit, writing the plant set to a
// scratch file (issue goal: under 40 ms). Also a tool's bare start (--help), which is what every
// call of a script pays before reading anything; and nichols --confidence 0.95 --samples 1000000
// on Table 1's four plants under Eq. 1, each with a 1 % correlated covariance on its three
// coefficients (issue goal: under 5 s on two cores); and fit-plant --friction on a two-minute
// log (issue goal: under 2 s); fit-plant --hydraulic and df-limitcycle --hunt (no goal named).
#include <benchmark/benchmark.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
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

void fit(benchmark::State& state, const std::string& log, const std::vector<std::string>& flags = {}) {
  std::vector<std::string> args{kBin + "/fit-plant", kLogs + log, "-o", scratch()};
  args.insert(args.end(), flags.begin(), flags.end());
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

// fit-plant --friction on the sticky elbow's two-level stepped sine: 122 s at 120 Hz (14,692
// rows), plant 1 with d = 3 mrad, r = 4 (issue goal: under 2 s).
void BM_fit_plant_friction_process_two_minute(benchmark::State& state) {
  fit(state, "posture1_friction_levels.csv", {"--friction"});
}
BENCHMARK(BM_fit_plant_friction_process_two_minute)->UseRealTime()->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// fit-plant --hydraulic on the elbow as a hydraulic joint (Karnopp friction at 10 % and 15 % of
// its capacity, sweep sim --rig hydraulic's defaults): the 155 s stepped sine at 120 Hz.
void BM_fit_plant_hydraulic_process_155s(benchmark::State& state) { fit(state, "posture1_hydraulic.csv", {"--hydraulic"}); }
BENCHMARK(BM_fit_plant_hydraulic_process_155s)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

// df-limitcycle --hunt through a 12-bit resolver on the bundled hunting log (80 s at 120 Hz, plant
// 1 with d = 3 mrad, r = 4 under the elbow's gain file from Eq. 1, which design-comp writes
// first): the solve on the joint's loop, then the region's grid of 361 quantized loops.
void BM_df_limitcycle_hunt_resolver_process(benchmark::State& state) {
  const char* t = std::getenv("TMPDIR");
  const std::string gains = std::string(t ? t : "/tmp") + "/loopsmith_process_bench_gains.toml";
  const std::string titan = std::string(LOOPSMITH_DATA_DIR) + "/titan2/";
  if (!run({kBin + "/design-comp", titan + "elbow_plants.toml", "--from", titan + "eq1_compensator.toml", "--sample-rate",
            "120", "--joint", "elbow", "-o", gains})) {
    state.SkipWithError("design-comp failed");
    return;
  }
  const std::vector<std::string> args{kBin + "/df-limitcycle", titan + "elbow_plants.toml", "-c", gains, "--hunt",
                                      kLogs + "posture1_hunting.csv", "--resolver-bits", "12"};
  for (auto _ : state)
    if (!run(args)) {
      state.SkipWithError("df-limitcycle --hunt failed");
      break;
    }
}
BENCHMARK(BM_df_limitcycle_hunt_resolver_process)->UseRealTime()->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_tool_start_help(benchmark::State& state) {
  const std::vector<std::string> args{kBin + "/fit-plant", "--help"};
  for (auto _ : state)
    if (!run(args)) {
      state.SkipWithError("fit-plant --help failed");
      break;
    }
}
BENCHMARK(BM_tool_start_help)->UseRealTime()->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// Table 1's plants with covariances: standard deviations 1 % of each coefficient, correlations
// 0.5, -0.2, 0.3 (margins_bench's uncertain_table1, as a plant set file).
std::string uncertain_table1_file() {
  const double t1[4][4] = {{0.0005311, 0.0007501, 0.01935, 1.0}, {0.0006001, 0.0007029, 0.007587, 1.0},
                           {0.0004086, 0.0006057, 0.02369, 1.0}, {0.0005094, 0.0004542, 0.01264, 1.0}};
  const double rho[3][3] = {{1.0, 0.5, -0.2}, {0.5, 1.0, 0.3}, {-0.2, 0.3, 1.0}};
  const char* t = std::getenv("TMPDIR");
  const std::string path = std::string(t ? t : "/tmp") + "/loopsmith_process_bench_uncertain.toml";
  std::ofstream f(path);
  f.precision(17);
  for (int i = 0; i < 4; ++i) {
    const double* c = t1[i];
    const double sd[3] = {0.01 * c[0], 0.01 * c[1], 0.01 * c[2]};
    f << "[[plant]]\nname = \"plant " << i + 1 << "\"\nnum = [" << c[0] << "]\nden = [" << c[1] << ", " << c[2]
      << ", 1.0, 0.0]\n\n[plant.covariance]\nparameters = [\"num[0]\", \"den[0]\", \"den[1]\"]\nmatrix = [\n";
    for (int r = 0; r < 3; ++r)
      f << "  [" << rho[r][0] * sd[r] * sd[0] << ", " << rho[r][1] * sd[r] * sd[1] << ", " << rho[r][2] * sd[r] * sd[2]
        << "],\n";
    f << "]\n\n";
  }
  return path;
}

void BM_nichols_confidence_million_process(benchmark::State& state) {
  const std::vector<std::string> args{kBin + "/nichols", uncertain_table1_file(), "-c",
                                      std::string(LOOPSMITH_DATA_DIR) + "/titan2/eq1_compensator.toml", "--confidence",
                                      "0.95", "--samples", "1000000"};
  for (auto _ : state)
    if (!run(args)) {
      state.SkipWithError("nichols --confidence failed");
      break;
    }
}
BENCHMARK(BM_nichols_confidence_million_process)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
