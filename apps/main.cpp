// stockline: burden-charging toolkit. One binary, one thin file per subcommand.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "common.hpp"

namespace {
// Edit distance (insertions, deletions, substitutions) for "did you mean".
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0]++;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1] ? 1u : 0u)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The first argument names no subcommand: say so, with the nearest names, and return true.
bool unknown_subcommand(const CLI::App& cli, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return false;
  const std::string word = argv[1];
  std::vector<std::string> names;
  for (const CLI::App* sub : cli.get_subcommands([](const CLI::App*) { return true; }))
    names.push_back(sub->get_name());
  if (std::find(names.begin(), names.end(), word) != names.end()) return false;
  std::size_t best = word.size();
  for (const auto& n : names) best = std::min(best, edit_distance(word, n));
  std::string near;
  for (const auto& n : names)
    if ((edit_distance(word, n) == best && best <= std::max<std::size_t>(2, n.size() / 3)) ||
        (word.size() >= 3 && n.rfind(word, 0) == 0))
      near += (near.empty() ? "" : " or ") + n;
  std::cerr << "stockline: unknown subcommand '" << word << "'";
  if (!near.empty()) std::cerr << "; did you mean " << near << "?";
  std::cerr << "\nSubcommands:";
  for (const auto& n : names) std::cerr << " " << n;
  std::cerr << "\n(stockline --help says what each does)\n";
  return true;
}
}  // namespace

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
  app::register_design(cli);
  app::register_validate(cli);
  app::register_study(cli);
  app::register_plot(cli);
  app::register_demo(cli);
  app::register_bench(cli);
  app::register_export(cli);
  if (unknown_subcommand(cli, argc, argv)) return static_cast<int>(core::ExitCode::kBadInput);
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
