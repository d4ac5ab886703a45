# cmake -P script, run on every build (target peic_revision): writes OUT from IN with
# @PEIC_VERSION@ and @PEIC_SOURCE_REVISION@ -- `git describe --always --dirty` of the source
# tree, or "unknown" outside a git checkout. configure_file leaves OUT untouched when nothing
# changed, so an unchanged revision rebuilds nothing.
set(PEIC_SOURCE_REVISION unknown)
if(EXISTS ${SOURCE_DIR}/.git)  # a directory in a clone, a file in a worktree
  find_program(GIT_EXECUTABLE git)
  if(GIT_EXECUTABLE)
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${SOURCE_DIR} describe --always --dirty --abbrev=12
      OUTPUT_VARIABLE _rev RESULT_VARIABLE _rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_rc EQUAL 0 AND _rev)
      set(PEIC_SOURCE_REVISION ${_rev})
    endif()
  endif()
endif()
configure_file(${IN} ${OUT} @ONLY)
