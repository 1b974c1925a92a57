// The subcommands: each file registers one on the app and returns its runner.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

#include "cli_common.h"

namespace cli {

using Runner = std::function<int()>;

Runner addCompensate(CLI::App& app, const GlobalFlags& global);
Runner addMakeDemo(CLI::App& app, const GlobalFlags& global);
Runner addSimulate(CLI::App& app, const GlobalFlags& global);
Runner addEvaluate(CLI::App& app, const GlobalFlags& global);
Runner addSlice(CLI::App& app, const GlobalFlags& global);
Runner addMakeTable(CLI::App& app, const GlobalFlags& global);
Runner addJob(CLI::App& app, const GlobalFlags& global);
Runner addServe(CLI::App& app, const GlobalFlags& global);
Runner addSubmit(CLI::App& app, const GlobalFlags& global);

}  // namespace cli
