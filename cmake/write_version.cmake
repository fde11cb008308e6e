# Writes the version header from the git revision at build time (cmake -P; core/CMakeLists.txt), so that
# the outputs name the commit that was built, not the one that was configured. configure_file leaves the
# header untouched when its text is the same, so nothing is recompiled between builds of one commit.
# In: SOURCE_DIR, IN, OUT, PROJECT_VERSION.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE STOCKLINE_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE _git_dirty OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT STOCKLINE_GIT_REVISION)
  set(STOCKLINE_GIT_REVISION "unknown")
elseif(_git_dirty)
  string(APPEND STOCKLINE_GIT_REVISION "-dirty")
endif()
configure_file(${IN} ${OUT} @ONLY)
