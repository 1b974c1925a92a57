// vdb_nuoffset serve --data DIR [--bind ADDR] [--port N] [--token-file F] ...: the offset
// service (README, "The offset service").
#include "commands.h"
#include "nuoffset/service/server.h"

namespace cli {

namespace {

struct ServeFlags {
  nuoffset::ServeOptions options;
  double maxUploadMiB = 256;
};

}  // namespace

Runner addServe(CLI::App& app, const GlobalFlags& global) {
  auto f = std::make_shared<ServeFlags>();
  nuoffset::ServeOptions& o = f->options;
  CLI::App* sub = app.add_subcommand(
      "serve", "Run the offset service: a durable job queue over HTTP with a web page");
  o.dataDir = "nuoffset_data";
  sub->add_option("--data", o.dataDir,
                  "Data folder: job store, uploads, results (created; default ./nuoffset_data)");
  sub->add_option("--bind", o.bind, "Address to listen on (default 127.0.0.1)");
  sub->add_option("--port", o.port, "Port (default 8080; 0 = any free port)")
      ->check(CLI::Range(0, 65535));
  sub->add_option("--token-file", o.tokenFile,
                  "Bearer tokens, one per line; required to bind beyond loopback")
      ->check(CLI::ExistingFile);
  sub->add_option("--max-queue", o.maxQueue, "Queued jobs before new ones get 429 (default 1000)")
      ->check(kPositive);
  sub->add_option("--max-upload", f->maxUploadMiB, "Largest request in MiB (default 256)")
      ->check(kPositive);
  sub->add_option("--max-parts", o.maxParts, "Parts per job (default 100)")->check(kPositive);
  sub->add_option("--max-triangles", o.maxTriangles, "Triangles per mesh (default 20000000)")
      ->check(kPositive);
  sub->add_option("--max-running", o.maxRunning, "Jobs running at once at most (default 2)")
      ->check(kPositive);
  sub->add_option(
         "--drain-seconds", o.drainSeconds,
         "On SIGTERM, wait this long for running jobs before re-queueing them (default 60)")
      ->check(kNonNegative);
  sub->add_option("--keep-days", o.keepDays,
                  "Delete finished jobs and their files this many days after they end "
                  "(default 0: keep them)")
      ->check(kNonNegative);
  return [f, &global] {
    nuoffset::ServeOptions o = f->options;
    o.memoryBudget = global.memoryBudgetBytes();
    o.maxUploadBytes = size_t(f->maxUploadMiB * double(1 << 20));
    o.quiet = global.quiet;
    nuoffset::serve(o);
    return 0;
  };
}

}  // namespace cli
