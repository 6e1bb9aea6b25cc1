// The penumbra command line. Exit codes (README.md, "Errors and exit codes"):
//   0 success; 1 internal error; 2 bad command line or option value; 3 unreadable or malformed
//   input; 4 nothing to bake; 5 an output could not be written; 6 `batch`: a scene failed (the
//   others were baked; OUTPUT/summary.json says which and why); 130 interrupted (Ctrl-C).
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "plugin/bake_command.h"
#include "plugin/batch_command.h"
#include "plugin/bench_command.h"
#include "plugin/progress_display.h"
#include "plugin/study_command.h"
#include "solver/errors.h"

namespace {

int report(const std::string& message, int code) {
  std::fprintf(stderr, "penumbra: error: %s\n", message.c_str());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Penumbra: a hierarchical radiosity light baker (tighter error bounds, penumbra-weighted refinement)"};
  app.set_version_flag("--version", std::string("penumbra ") + PENUMBRA_VERSION);
  app.require_subcommand(1);
  penumbra::BakeOptions bake;
  penumbra::setup_bake(app, bake);
  penumbra::StudyOptions study;
  penumbra::setup_study(app, study);
  penumbra::BatchCommandOptions batch;
  penumbra::setup_batch(app, batch);
  penumbra::BenchRaysOptions bench_rays;
  penumbra::setup_bench_rays(app, bench_rays);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return report(e.what(), 2);
  }
  penumbra::install_interrupt_handler();
  const std::string progress = app.got_subcommand("bake")    ? bake.progress
                               : app.got_subcommand("study") ? study.progress
                               : app.got_subcommand("batch") ? batch.progress
                                                             : "";  // bench-rays reports errors as plain lines
  const bool json = progress == "json";
  const auto fail = [&](const std::string& message, int code) {
    if (json) std::fprintf(stderr, "{\"event\":\"error\",\"exit_code\":%d,\"message\":%s}\n", code,
                           nlohmann::json(message).dump().c_str());
    return json ? code : report(message, code);
  };
  try {
    if (app.got_subcommand("bake")) return penumbra::run_bake(bake);
    if (app.got_subcommand("study")) return penumbra::run_study(study);
    if (app.got_subcommand("bench-rays")) return penumbra::run_bench_rays(bench_rays);
    return penumbra::run_batch_command(batch);
  } catch (const penumbra::OptionError& e) {
    return fail(e.what(), 2);
  } catch (const penumbra::NothingToBake& e) {
    return fail(e.what(), 4);
  } catch (const penumbra::InputError& e) {
    return fail(e.what(), 3);
  } catch (const penumbra::OutputError& e) {
    return fail(e.what(), 5);
  } catch (const penumbra::MemoryBudgetError& e) {
    return fail(e.what(), 7);
  } catch (const penumbra::Interrupted& e) {
    return fail(e.what(), 130);
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what(), 1);
  }
}
