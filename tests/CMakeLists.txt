# Tests mirror the module folders: tests/<kind>/<module>/[<sub>/]*.cpp.
# Every folder holding .cpp files becomes one GoogleTest executable named
# after its path (tests/unit/hal/linux -> test_unit_hal_linux); each test case
# is one CTest test labelled with its module and kind. A folder may hold a
# tests.cmake to add options (extra sources, definitions) to its target, and a
# timeout_s file (seconds) for a longer timeout.
set(FORAGER_ALL_LIBS
    forager_mission forager_control forager_estimation forager_perception forager_planning
    forager_drivers forager_hal_linux forager_hal_sim forager_hal_mock forager_hal forager_common)

add_library(forager_test_support INTERFACE)
target_include_directories(forager_test_support INTERFACE "${PROJECT_SOURCE_DIR}")

foreach(kind unit integration bench)
    file(GLOB_RECURSE kind_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*.cpp")
    set(folders)
    foreach(src ${kind_sources})
        get_filename_component(folder "${src}" DIRECTORY)
        list(APPEND folders "${folder}")
    endforeach()
    list(REMOVE_DUPLICATES folders)
    foreach(folder ${folders})
        file(RELATIVE_PATH rel "${CMAKE_CURRENT_SOURCE_DIR}/${kind}" "${folder}")
        string(REPLACE "/" ";" parts "${rel}")
        list(GET parts 0 module)
        string(REPLACE "/" "_" flat "${rel}")
        set(target "test_${kind}_${flat}")
        file(GLOB folder_sources CONFIGURE_DEPENDS "${folder}/*.cpp")
        set(timeout 300)
        if(kind STREQUAL "bench")
            set(timeout 1800)
        endif()
        # A folder's timeout_s file (one number, seconds) overrides the default.
        if(EXISTS "${folder}/timeout_s")
            file(STRINGS "${folder}/timeout_s" timeout LIMIT_COUNT 1)
        endif()
        forager_add_gtest(${target} MODULE ${module} KIND ${kind} TIMEOUT ${timeout}
            SOURCES ${folder_sources}
            DEPS ${FORAGER_ALL_LIBS} forager_test_support)
        if(EXISTS "${folder}/tests.cmake")
            include("${folder}/tests.cmake")
        endif()
    endforeach()
endforeach()

add_subdirectory(fuzz)
