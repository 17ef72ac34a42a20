// dem: the command-line tool. `dem run|scene|validate` work locally (api/cli_run.h); the other
// subcommands talk to a running demd (server/client.h).
#include <cstdio>
#include <string>
#include <vector>

#include "server/client.h"

#if __has_include("api/cli_run.h")
#include "api/cli_run.h"
#define DEM_HAVE_CLI_RUN 1
#else
#define DEM_HAVE_CLI_RUN 0
#endif

namespace {
void usage() {
  std::fprintf(stderr,
               "usage:\n"
               "  dem run JOB.json --out DIR [--resume]   run a job here, without a daemon (--resume: continue\n"
               "                                 from DIR/checkpoint.bin, e.g. after Ctrl-C)\n"
               "  dem scene NAME                 print a scene's default job\n"
               "  dem validate JOB.json          check a job against the schema\n"
               "%s",
               server::client_usage().c_str());
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage();
    return 2;
  }
  std::string cmd = argv[1];
  if (cmd == "-h" || cmd == "--help" || cmd == "help") {
    usage();
    return 0;
  }
  if (cmd == "run" || cmd == "scene" || cmd == "validate") {
#if DEM_HAVE_CLI_RUN
    return api::cli_run(argc, argv);
#else
    std::fprintf(stderr, "dem %s: not available in this build (api/cli_run.h is missing)\n",
                 cmd.c_str());
    return 2;
#endif
  }
  if (server::is_client_command(cmd)) {
    return server::run_client_command(cmd, std::vector<std::string>(argv + 2, argv + argc));
  }
  std::fprintf(stderr, "dem: unknown command %s\n", cmd.c_str());
  usage();
  return 2;
}
