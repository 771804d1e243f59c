# mission: the static schedule, configuration, state machine, run folder and
# the `forager` executable. The only module that knows all the others.
# OpenCV imgcodecs: the run report's map picture (PNG).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
forager_add_module(forager_mission
    DEPS forager_control forager_estimation forager_perception forager_planning
         forager_drivers forager_hal forager_hal_linux forager_hal_sim forager_hal_mock
         yaml-cpp ${OpenCV_LIBS})
target_compile_definitions(forager_mission PUBLIC FORAGER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The commit id in one generated file of its own library, stamped at every
# build (at configure only, it went stale with every commit made since, and run
# reports and benchmarks named the wrong commit). The file is rewritten only
# when the id changes, and then only it recompiles (as a compile definition the
# id rebuilt every file of mission/ and every test).
set(build_info_args
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/build_info.cpp.in
    -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
    -DPROJECT_VERSION=${PROJECT_VERSION}
    -P ${PROJECT_SOURCE_DIR}/cmake/BuildInfo.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${build_info_args})
add_custom_target(forager_build_stamp
    COMMAND ${CMAKE_COMMAND} ${build_info_args}
    BYPRODUCTS "${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp"
    VERBATIM)
forager_add_library(forager_build_info SOURCES "${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp")
add_dependencies(forager_build_info forager_build_stamp)
target_link_libraries(forager_mission PUBLIC forager_build_info)
add_executable(forager main.cpp)
target_link_libraries(forager PRIVATE forager_mission)
forager_warnings(forager)
# The simulated world as a separate process, serving a `forager run --hal
# linux` on the same machine over real transports (hardware in the loop).
add_executable(forager-sim sim_main.cpp)
target_link_libraries(forager-sim PRIVATE forager_mission)
forager_warnings(forager-sim)
