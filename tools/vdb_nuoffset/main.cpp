// vdb_nuoffset: location-dependent laser-beam compensation for SLA.
// main alone maps the library's exceptions to exit codes:
//   0 success, 1 I/O failure, defective output (not written) or internal error, 2 bad input or
//   usage, 3 refused for resources, 130 / 143 interrupted (SIGINT / SIGTERM).
#include <unistd.h>
#include <csignal>
#include <cstdio>

#include "commands.h"
#include "job_ranks.h"
#include "nuoffset/atomic_file.h"
#include "nuoffset/errors.h"

namespace {
extern "C" void onSignal(int sig) {
  nuoffset::removePendingTemporaries();
  static const char msg[] = "\nvdb_nuoffset: interrupted; no partial output left\n";
  (void)!::write(2, msg, sizeof msg - 1);
  ::_exit(128 + sig);
}
/// Print the error and return its code; under mpirun, stop every rank with it (the other
/// ranks' temporaries are removed by their SIGTERM handler).
int fail(int code, const char* kind, const std::string& what) {
  const cli::Ranks& ranks = cli::Ranks::world();
  if (ranks.distributed()) {
    std::fprintf(stderr, "vdb_nuoffset (rank %d of %d): %s%s\n", ranks.rank(), ranks.size(), kind,
                 what.c_str());
    ranks.abort(code);
  }
  std::fprintf(stderr, "vdb_nuoffset: %s%s\n", kind, what.c_str());
  return code;
}

int run(int argc, char** argv);
}  // namespace

int main(int argc, char** argv) {
  cli::Ranks::init(argc, argv);
  const int code = run(argc, argv);
  cli::Ranks::finalize();
  return code;
}

namespace {
int run(int argc, char** argv) {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  CLI::App app{"vdb_nuoffset: location-dependent laser-beam compensation for SLA"};
  app.set_version_flag("--version", "vdb_nuoffset " NUOFFSET_VERSION);
  app.require_subcommand(1);
  cli::GlobalFlags global;
  app.add_flag("-q,--quiet", global.quiet, "No progress on stderr")->configurable(false);
  app.add_option("--threads", global.threads, "Worker threads (default: all cores)")
      ->check(cli::kNonNegative);
  app.add_option(
         "--memory-budget", global.memoryBudgetGiB,
         "Refuse jobs estimated to need more than this many GiB (default: 90% of free memory)")
      ->check(cli::kPositive);
  app.add_flag("--progress-json", global.progressJson,
               "Progress as JSON lines on stderr (for the service's worker processes)")
      ->configurable(false);
  app.fallthrough();
  std::vector<std::pair<CLI::App*, cli::Runner>> commands;
  for (auto add :
       {cli::addCompensate, cli::addSimulate, cli::addEvaluate, cli::addSlice, cli::addMakeDemo,
        cli::addMakeTable, cli::addJob, cli::addServe, cli::addSubmit}) {
    cli::Runner run = add(app, global);
    commands.emplace_back(app.get_subcommands({}).back(), std::move(run));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : (cli::Ranks::world().distributed() ? fail(2, "", "bad usage") : 2);
  }
  try {
    for (auto& [sub, run] : commands) {
      if (!sub->parsed()) continue;
      if (cli::Ranks::world().distributed() && sub->get_name() != "job")
        throw nuoffset::BadInput("under mpirun only `job` runs across ranks (`" + sub->get_name() +
                                 "` would have every rank write the same files)");
      return run();
    }
    return 2;
  } catch (const nuoffset::BadInput& e) {
    return fail(2, "error: ", e.what());
  } catch (const nuoffset::ResourceLimit& e) {
    return fail(3, "refused: ", e.what());
  } catch (const nuoffset::Cancelled& e) {
    return fail(130, "", e.what());
  } catch (const nuoffset::DefectiveOutput& e) {
    return fail(1, "error: ", e.what());
  } catch (const nuoffset::IoError& e) {
    return fail(1, "I/O error: ", e.what());
  } catch (const std::bad_alloc&) {
    return fail(3, "refused: ", "out of memory");
  } catch (const std::exception& e) {
    return fail(1, "internal error: ", e.what());
  }
}
}  // namespace
