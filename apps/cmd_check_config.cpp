// stockline check-config FILE: validate a config strictly and print it resolved, defaults filled in.
#include <iostream>

#include "common.hpp"
#include "kinds.hpp"

namespace stockline::app {

void register_check_config(CLI::App& app) {
  struct Opts {
    std::string file;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("check-config",
                         "Validate a config file strictly (unknown keys, types, ranges, units) and print "
                         "the resolved config with every default filled in.");
  sub->add_option("file", o->file, "TOML config file")->required();
  add_common(sub, o->common, "Write the resolved config to this file instead of stdout");
  sub->callback([o] {
    run(guarded([&] {
      apply_runtime(o->common);
      core::Config cfg = load_config(o->file, o->common);
      const std::string kind = validate_config(cfg);
      if (o->common.json) {
        nlohmann::json j;
        j["file"] = o->file;
        j["kind"] = kind;
        j["valid"] = true;
        for (const auto& e : cfg.resolved())
          j["resolved"][e.path] = {{"value", e.value}, {"default", e.from_default}};
        emit_json(o->common, j);
      } else if (!o->common.out.empty()) {
        core::write_text_file(o->common.out, cfg.resolved_toml());
        std::cerr << "wrote " << o->common.out << "\n";
      } else {
        std::cout << cfg.resolved_toml();
      }
      std::cerr << o->file << ": valid " << kind << " config\n";
      return 0;
    }));
  });
}

}  // namespace stockline::app
