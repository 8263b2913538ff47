# Run at build time (cmake -P): writes OUT with the source tree's git revision, and "+dirty"
# when it has uncommitted changes, so that every run directory records the code it ran.
# configure_file rewrites OUT only when the text changes: no needless rebuilds.
execute_process(COMMAND git -C ${SOURCE_DIR} rev-parse HEAD OUTPUT_VARIABLE rev
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE failed)
if(failed OR rev STREQUAL "")
  set(rev "unknown")
else()
  execute_process(COMMAND git -C ${SOURCE_DIR} status --porcelain --untracked-files=no
                  OUTPUT_VARIABLE changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT changes STREQUAL "")
    set(rev "${rev}+dirty")
  endif()
endif()
file(WRITE ${OUT}.in "#pragma once\n#define SLOWFEAT_GIT_REVISION \"@rev@\"\n")
configure_file(${OUT}.in ${OUT} @ONLY)
