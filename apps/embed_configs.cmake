# Generates demo_configs.hpp: the demo's default configs (configs/demo/*.toml) as string literals, so that
# `stockline demo` runs from the binary alone.
file(GLOB files ${SRC}/configs/demo/*.toml)
list(SORT files)
set(out "#pragma once\n// Generated from configs/demo/*.toml by apps/embed_configs.cmake; do not edit.\n#include <array>\n#include <string_view>\nnamespace stockline::app {\nstruct EmbeddedConfig { std::string_view name; std::string_view text; };\ninline constexpr EmbeddedConfig kDemoConfigs[] = {\n")
foreach(f ${files})
  get_filename_component(name ${f} NAME)
  file(READ ${f} text)
  string(APPEND out "  {\"${name}\", R\"stockline_cfg(${text})stockline_cfg\"},\n")
endforeach()
string(APPEND out "  {\"\", \"\"}};\n}  // namespace stockline::app\n")
file(WRITE ${OUT}.tmp "${out}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
