// vdb_nuoffset submit --server URL [--token-file F] PLATFORM.json [--wait] [-o DIR]: send a
// job to the offset service, follow it, download its results.
#include <unistd.h>

#include "commands.h"
#include "nuoffset/service/client.h"

namespace cli {

Runner addSubmit(CLI::App& app, const GlobalFlags& global) {
  auto o = std::make_shared<nuoffset::SubmitOptions>();
  CLI::App* sub = app.add_subcommand(
      "submit", "Send a job file and its meshes to a vdb_nuoffset server; wait and download");
  sub->add_option("jobfile", o->jobFile, "Job file (.json), as `job` takes it")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--server", o->server, "Server, e.g. http://buildprep:8080")->required();
  sub->add_option("--token-file", o->tokenFile, "File holding the bearer token")
      ->check(CLI::ExistingFile);
  sub->add_flag("--wait", o->wait, "Follow the job until it ends (exit 1 if it fails)");
  sub->add_option("-o,--output", o->outputDir, "Download the results into this folder (waits)");
  return [o, &global] {
    const bool tty = ::isatty(2);
    const nuoffset::SubmitOutcome out =
        nuoffset::submitJob(*o, [&](const std::string& state, double progress) {
          if (global.quiet) return;
          if (tty)
            std::fprintf(stderr, "\rsubmit: %-9s %5.1f%%", state.c_str(), 100 * progress);
          else if (state != "queued" && state != "running")
            std::fprintf(stderr, "submit: %s\n", state.c_str());
        });
    if (!global.quiet && tty && (o->wait || !o->outputDir.empty())) std::fputc('\n', stderr);
    std::printf("%s %s\n", out.id.c_str(), out.state.c_str());
    if (out.state == "failed") {
      std::fprintf(stderr, "vdb_nuoffset: job %s failed: %s\n", out.id.c_str(), out.error.c_str());
      return 1;
    }
    if (out.state == "cancelled") return 1;
    if (!global.quiet && out.filesDownloaded)
      std::fprintf(stderr, "submit: %zu files in %s\n", out.filesDownloaded, o->outputDir.c_str());
    return 0;
  };
}

}  // namespace cli
