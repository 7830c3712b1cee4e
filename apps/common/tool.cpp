#include "common/tool.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fast_float/fast_float.h>
#include <fmt/format.h>
#include <new>
#include <signal.h>

#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/runtime/error.hpp"

#ifndef LOOPSMITH_VERSION
#define LOOPSMITH_VERSION "unknown"
#endif

namespace loopsmith::app {

CLI::Validator positive_rate() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double v = 0.0;
        const char* end = text.data() + text.size();
        const auto r = fast_float::from_chars(text.data(), end, v);
        if (text.empty() || r.ec != std::errc() || r.ptr != end || !(v > 0.0 && std::isfinite(v)))
          return fmt::format("{} must be a positive number of Hz (leave the flag out for the continuous loop)", text);
        return {};
      },
      "HZ > 0");
}

CLI::Option* add_quantity(CLI::App& app, const std::string& names, double& target, io::Quantity q,
                          const std::string& help) {
  const std::string flag = names.substr(names.rfind(',') == std::string::npos ? 0 : names.rfind(',') + 1);
  CLI::Option* o = app.add_option_function<std::string>(
      names, [&target, q, flag](const std::string& text) { target = io::parse_quantity(text, q, flag); }, help);
  o->type_name(q == io::Quantity::kAngle          ? "ANGLE"
               : q == io::Quantity::kDuration     ? "TIME"
               : q == io::Quantity::kAngularRate  ? "RATE"
                                                  : "FREQ");
  if (target != 0.0) o->default_str(fmt::format("{:g}{}", target, io::base_unit(q)));
  return o;
}

void warn(const std::string& tool, const std::string& message) {
  // Written whole, control characters shown (a message may echo a CLI11 error's argument).
  const std::string out = tool + ": " + printable(message) + "\n";
  std::fwrite(out.data(), 1, out.size(), stderr);
}

void emit(const std::string& path, const std::string& text) {
  if (path.empty() || path == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
  } else {
    io::write_file_atomically(path, text);
  }
}

std::string translate(std::string message, const FieldFlags& flags) {
  for (const auto& [field, flag] : flags) {
    const std::string quoted = "`" + field + "`";
    for (std::size_t at = message.find(quoted); at != std::string::npos; at = message.find(quoted, at + flag.size()))
      message.replace(at, quoted.size(), flag);
  }
  return message;
}

double parse_number(const std::string& text, const std::string& flag, const std::string& what) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto r = fast_float::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end)
    throw UsageError(fmt::format("{} {}: {}", flag, text, what));
  return v;
}

namespace {

// A signal that would end the process removes its temporary output files first, then ends it
// as the signal would have (SA_RESETHAND restores the default; the signal, blocked while the
// handler runs, is delivered again when it returns).
extern "C" void remove_temps_and_die(int sig) {
  io::remove_temp_files();
  raise(sig);
}

void install_cleanup_handlers() {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGPIPE}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue;  // nohup's SIGHUP stays ignored
    struct sigaction sa {};
    sa.sa_handler = remove_temps_and_die;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(sig, &sa, nullptr);
  }
}

}  // namespace

namespace {

// The flags that name an output file, in every tool (long names).
bool is_output_flag(const CLI::Option& o) {
  for (const std::string& l : o.get_lnames())
    if (l == "output" || l == "svg" || l == "csv" || l == "qft-svg" || l == "log" || l == "gains") return true;
  return false;
}

// Before any work: an output that is one of the inputs, or two outputs that are one file, are
// refused (the output would replace what is being read, or one output the other). Compared by
// the file itself (std::filesystem::equivalent: a symlink or another spelling is the same file)
// and, for outputs not yet created, by their normalized path. Standard output ("-") and devices
// such as /dev/null are not files that can be clobbered, and may be named twice.
void check_output_paths(const CLI::App& app) {
  namespace fs = std::filesystem;
  struct Named {
    std::string flag, path;
  };
  std::vector<Named> outputs, inputs;
  std::vector<const CLI::App*> apps{&app};
  for (const CLI::App* sub : app.get_subcommands()) apps.push_back(sub);
  for (const CLI::App* a : apps)
    for (const CLI::Option* o : a->get_options()) {
      if (o->count() == 0) continue;
      for (const std::string& v : o->results()) {
        (is_output_flag(*o) ? outputs : inputs).push_back({o->get_name(), v});
        // A file named inside a value (--trajectory csv:FILE, or JOINT=csv:FILE) is an input too.
        const auto csv = v.find("csv:");
        if (!is_output_flag(*o) && csv != std::string::npos && (csv == 0 || v[csv - 1] == '='))
          inputs.push_back({o->get_name(), v.substr(csv + 4)});
      }
    }
  std::error_code ec;
  auto key = [&](const std::string& p) { return fs::weakly_canonical(fs::absolute(p, ec), ec).string(); };
  auto clobberable = [&](const std::string& p) { return !p.empty() && p != "-" && !io::is_special_file(p); };
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const Named& out = outputs[i];
    if (!clobberable(out.path)) continue;
    for (std::size_t j = i + 1; j < outputs.size(); ++j)
      if (clobberable(outputs[j].path) && key(out.path) == key(outputs[j].path))
        throw UsageError(fmt::format("{} and {} both name {}: two outputs cannot share one file", out.flag,
                                     outputs[j].flag, out.path));
    if (!fs::is_regular_file(out.path, ec)) continue;
    for (const Named& in : inputs)
      if (fs::is_regular_file(in.path, ec) && fs::equivalent(in.path, out.path, ec))
        throw UsageError(fmt::format("{} {} is also this run's input ({} {}): it is not overwritten", out.flag, out.path,
                                     in.flag, in.path));
  }
}

}  // namespace

int run_tool(const std::string& name, const std::string& description, int argc, char** argv,
             const std::function<void(CLI::App&)>& setup, const std::function<int()>& run, const FieldFlags& flags) {
  install_cleanup_handlers();
  CLI::App app(description, name);
  app.set_version_flag("--version", std::string(name) + " (loopsmith) " + LOOPSMITH_VERSION);
  int code = kOk;
  try {
    setup(app);
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
      std::fputs(app.help().c_str(), stdout);
      return std::fflush(stdout) == 0 ? kOk : kBadInput;
    } catch (const CLI::CallForAllHelp&) {
      std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
      return std::fflush(stdout) == 0 ? kOk : kBadInput;
    } catch (const CLI::CallForVersion& e) {
      std::fputs((std::string(e.what()) + "\n").c_str(), stdout);
      return std::fflush(stdout) == 0 ? kOk : kBadInput;
    } catch (const CLI::ParseError& e) {
      warn(name, e.what());
      warn(name, "try '" + name + " --help'");
      return kBadInput;
    }
    check_output_paths(app);
    code = run();
  } catch (const NumericalError& e) {
    warn(name, translate(e.what(), flags));
    return kNumerical;
  } catch (const Error& e) {  // InputError, UsageError: bad input or usage
    warn(name, translate(e.what(), flags));
    return kBadInput;
  } catch (const runtime::SetupError& e) {  // the runtime's: a part that cannot be set up as asked
    warn(name, translate(e.what(), flags));
    return kBadInput;
  } catch (const std::bad_alloc&) {
    warn(name, "out of memory: the input asks for more than this machine has");
    return kBadInput;
  } catch (const std::exception& e) {
    // Not one of ours: a bug in loopsmith or in a library under it, not a numerical outcome.
    warn(name, std::string("internal error (a bug; please report it with the command line): ") + e.what());
    return kInternal;
  }
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    warn(name, "cannot write to standard output");
    return kBadInput;
  }
  return code;
}

}  // namespace loopsmith::app
