# libFuzzer targets (preset `fuzz`, clang). Each tests/fuzz/*_fuzz.cpp becomes
# a fuzzer; in regular builds the same files are linked against a small driver
# that replays the seed corpus, so every test run exercises every target.
# The targets exercise parsers only, so they link the drivers library (and the
# hal and common below it) and nothing above: the fuzz preset builds just the
# target forager_fuzzers, not every forager library under the sanitizers.
file(GLOB fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp")
add_custom_target(forager_fuzzers)
foreach(src ${fuzz_sources})
    get_filename_component(name "${src}" NAME_WE)
    if(FORAGER_FUZZ)
        add_executable(${name} ${src})
        target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
        target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    else()
        add_executable(${name} ${src} corpus_replay_main.cpp)
    endif()
    add_dependencies(forager_fuzzers ${name})
    target_link_libraries(${name} PRIVATE forager_drivers forager_hal forager_common)
    target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}")
    forager_warnings(${name})
    string(REGEX REPLACE "_fuzz$" "" corpus "${name}")
    set(corpus_dir "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus}")
    if(NOT FORAGER_FUZZ)
        add_test(NAME fuzz_corpus_${corpus} COMMAND ${name} "${corpus_dir}")
        set_tests_properties(fuzz_corpus_${corpus} PROPERTIES LABELS "drivers;unit" TIMEOUT 300)
    endif()
endforeach()
