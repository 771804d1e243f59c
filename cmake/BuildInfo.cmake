# Run at every build (cmake -P, from mission/CMakeLists.txt): writes the build
# information source with the source tree's commit id, "-dirty" when tracked
# files differ from it, "unknown" outside a git checkout. configure_file only
# rewrites the file when its text changes, so an unchanged id compiles nothing.
# Inputs: SOURCE_DIR, INPUT, OUTPUT, PROJECT_VERSION.
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY "${SOURCE_DIR}"
                OUTPUT_VARIABLE FORAGER_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE rev_parse_rc ERROR_QUIET)
if(NOT rev_parse_rc EQUAL 0 OR NOT FORAGER_GIT_COMMIT)
    set(FORAGER_GIT_COMMIT "unknown")
else()
    execute_process(COMMAND git diff --quiet HEAD --
                    WORKING_DIRECTORY "${SOURCE_DIR}"
                    RESULT_VARIABLE diff_rc ERROR_QUIET)
    if(diff_rc EQUAL 1)
        string(APPEND FORAGER_GIT_COMMIT "-dirty")
    endif()
endif()
configure_file("${INPUT}" "${OUTPUT}" @ONLY)
