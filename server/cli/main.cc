// nonholo: one executable with subcommands, in the habit of git. `serve` is the executable
// nonholo-serve beside it, so that the other commands never load the HTTP stack.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "server/cli/commands.h"
#include "server/cli/terminal.h"
#include "server/jobs/executable.h"

namespace {

constexpr const char* kUsage =
    "usage: nonholo <command> [options]\n"
    "\n"
    "commands:\n"
    "  serve      start the dashboard and REST API (default http://127.0.0.1:8080/)\n"
    "  simulate   run a scenario file headless and print the Table I comparison\n"
    "  study      run a study file (many samples, every controller on each) headless\n"
    "  import     merge study databases (shards) into the server's database\n"
    "\n"
    "`nonholo <command> --help` describes a command's options.\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("nonholo %s\n", NONHOLO_VERSION);
    return 0;
  }
  if (std::strcmp(argv[1], "serve") == 0) {
    // The same process (pid, signals, standard streams) goes on as nonholo-serve, its argv
    // that of the command: ["nonholo-serve", options...].
    std::string serve = nonholo::SiblingExecutable("nonholo-serve");
    argv[1] = serve.data();
    execv(serve.c_str(), argv + 1);
    std::fprintf(stderr, "nonholo: cannot run %s: %s\n", serve.c_str(), std::strerror(errno));
    return 1;
  }
  if (std::strcmp(argv[1], "simulate") == 0) return nonholo::RunSimulateCommand(argc - 1, argv + 1);
  if (std::strcmp(argv[1], "study") == 0) return nonholo::RunStudyCommand(argc - 1, argv + 1);
  if (std::strcmp(argv[1], "import") == 0) return nonholo::RunImportCommand(argc - 1, argv + 1);
  std::fprintf(stderr, "nonholo: unknown command '%s'\n%s", argv[1], nonholo::SeeHelp("").c_str());
  return 2;
}
