// stockline: burden-charging toolkit. One binary, one thin file per subcommand.
#include <CLI/CLI.hpp>
#include <iostream>

#include "common.hpp"

int main(int argc, char** argv) {
  using namespace stockline;
  app::set_command_line(argc, argv);
  CLI::App cli{
      "stockline: DEM calibration, chute charging, angle-law fits and the self-adaption stock-line growth "
      "model "
      "for blast-furnace burden charging (after Wu et al., Processes 2024).\n"
      "Exit codes: 0 ok, 2 bad input or usage, 3 the run failed physically, 1 internal error."};
  cli.require_subcommand(1);
  cli.set_version_flag("--version", std::string(core::version()) + " (" + core::git_revision() + ")");
  app::register_check_config(cli);
  app::register_simulate(cli);
  app::register_calibrate(cli);
  app::register_refit(cli);
  app::register_growth(cli);
  app::register_validate(cli);
  app::register_study(cli);
  app::register_plot(cli);
  app::register_demo(cli);
  app::register_bench(cli);
  app::register_export(cli);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {
    cli.exit(e);
    return static_cast<int>(core::ExitCode::kBadInput);
  }
  return app::exit_code();  // set by the subcommand's callback
}
