#include "common/tool.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"

#ifndef LOOPSMITH_VERSION
#define LOOPSMITH_VERSION "unknown"
#endif

namespace loopsmith::app {

void check_sample_rate(double hz) {
  if (hz != 0.0 && !(hz > 0.0 && std::isfinite(hz)))
    throw UsageError(fmt::format("--sample-rate {} must be a positive number of Hz", hz));
}

void warn(const std::string& tool, const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", tool.c_str(), message.c_str());
}

void emit(const std::string& path, const std::string& text) {
  if (path.empty() || path == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
  } else {
    io::write_file_atomically(path, text);
  }
}

int run_tool(const std::string& name, const std::string& description, int argc, char** argv,
             const std::function<void(CLI::App&)>& setup, const std::function<int()>& run) {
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
    code = run();
  } catch (const InputError& e) {
    warn(name, e.what());
    return kBadInput;
  } catch (const UsageError& e) {
    warn(name, e.what());
    return kBadInput;
  } catch (const Error& e) {
    warn(name, e.what());
    return kBadInput;
  } catch (const std::exception& e) {
    warn(name, std::string("internal error: ") + e.what());
    return kNumerical;
  }
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    warn(name, "cannot write to standard output");
    return kBadInput;
  }
  return code;
}

}  // namespace loopsmith::app
