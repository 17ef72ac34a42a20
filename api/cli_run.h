// cli_run.h: the local subcommands of the `dem` tool (no daemon needed):
//   dem run JOB.json --out DIR [--threads N] [--quiet]   run a job, progress bar on stderr,
//                                                        one JSON line on stdout at the end
//   dem scene NAME                                       print the complete default job
//   dem validate JOB.json                                check a job, list every problem
// argv[0] is the program, argv[1] the subcommand. Returns the process exit code:
// 0 success, 1 the run failed, 2 bad usage or an invalid job.
#pragma once

namespace api {
int cli_run(int argc, char** argv);
}
