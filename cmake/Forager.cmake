# Build helpers shared by every module: one warning set, one include root,
# one way to declare a test with its CTest labels.

# Warnings for our own code only; third-party headers come in as SYSTEM.
function(forager_warnings target)
    target_compile_options(${target} PRIVATE
        -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion)
endfunction()

# forager_add_library(<name> SOURCES ... [DEPS ...])
# One static library per module folder; include root is the repository root.
function(forager_add_library name)
    cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
    add_library(${name} STATIC ${ARG_SOURCES})
    target_include_directories(${name} PUBLIC "${PROJECT_SOURCE_DIR}")
    target_link_libraries(${name} PUBLIC ${ARG_DEPS})
    forager_warnings(${name})
endfunction()

# forager_add_gtest(<target> MODULE <module> KIND <unit|integration|bench>
#                   SOURCES ... [DEPS ...] [TIMEOUT s])
# Every test case becomes one CTest test labelled with its module and kind;
# GTEST_SKIP() shows as "skipped" in ctest with its reason in the output.
function(forager_add_gtest target)
    cmake_parse_arguments(ARG "" "MODULE;KIND;TIMEOUT" "SOURCES;DEPS" ${ARGN})
    if(NOT ARG_TIMEOUT)
        set(ARG_TIMEOUT 300)
    endif()
    add_executable(${target} ${ARG_SOURCES})
    target_link_libraries(${target} PRIVATE ${ARG_DEPS} forager_build_info GTest::gtest GTest::gmock GTest::gtest_main)
    target_compile_definitions(${target} PRIVATE
        FORAGER_DATA_DIR="${FORAGER_DATA_DIR}"
        FORAGER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        FORAGER_BINARY_DIR="${PROJECT_BINARY_DIR}")
    forager_warnings(${target})
    gtest_discover_tests(${target}
        DISCOVERY_TIMEOUT 60
        PROPERTIES
            TIMEOUT ${ARG_TIMEOUT}
            SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
            ENVIRONMENT "FORAGER_DATA_DIR=${FORAGER_DATA_DIR}")
    # Labels are a list, which gtest_discover_tests cannot pass through its
    # PROPERTIES (the ';' splits it into two properties). Set them from a file
    # CTest reads after the discovered tests, on the list discovery defines.
    # COST: tests allowed longer start first when `ctest -j` has no timings
    # of an earlier run (a fresh clone), so the long ones do not start last.
    set(labels_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
    file(WRITE "${labels_file}"
        "if(${target}_TESTS)\n"
        "  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${ARG_MODULE};${ARG_KIND}\"\n"
        "                      COST ${ARG_TIMEOUT})\n"
        "endif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_file}")
endfunction()

# forager_add_module(<target> [EXCLUDE regex...] [DEPS ...])
# One library from every .cpp below the current folder (recursively, new files
# picked up at build time). Sources named main.cpp and *_main.cpp, and folders
# that have their own CMakeLists.txt, are left out. With no sources yet the
# target is an INTERFACE library carrying the include root and dependencies.
function(forager_add_module name)
    cmake_parse_arguments(ARG "" "" "EXCLUDE;DEPS" ${ARGN})
    file(GLOB_RECURSE sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
    file(GLOB_RECURSE sublists "${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt")
    foreach(list_file ${sublists})
        get_filename_component(subdir "${list_file}" DIRECTORY)
        list(FILTER sources EXCLUDE REGEX "^${subdir}/")
    endforeach()
    list(FILTER sources EXCLUDE REGEX "/(main|[a-z0-9_]+_main)\\.cpp$")
    foreach(pattern ${ARG_EXCLUDE})
        list(FILTER sources EXCLUDE REGEX "${pattern}")
    endforeach()
    if(sources)
        forager_add_library(${name} SOURCES ${sources} DEPS ${ARG_DEPS})
    else()
        add_library(${name} INTERFACE)
        target_include_directories(${name} INTERFACE "${PROJECT_SOURCE_DIR}")
        target_link_libraries(${name} INTERFACE ${ARG_DEPS})
    endif()
endfunction()
