cmake_minimum_required(VERSION 3.25)
project(forager VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The real data the tests read in place (never copied into the tree).
set(FORAGER_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the shared real test data (pose graphs, captures, maps, images, CAN logs)")
get_filename_component(FORAGER_DATA_DIR "${FORAGER_DATA_DIR}" ABSOLUTE)
option(FORAGER_BUILD_TESTS "Build unit, integration and benchmark tests" ON)
option(FORAGER_FUZZ "Build libFuzzer targets (clang only)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_SOURCE_DIR}/cmake")
include(Forager)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)

if(FORAGER_BUILD_TESTS)
    enable_testing()
    find_package(GTest REQUIRED)
    include(GoogleTest)
endif()

# Module libraries, in dependency order (ARCHITECTURE.md):
# common <- hal <- drivers <- estimation, perception, planning <- control <- mission
add_subdirectory(common)
add_subdirectory(hal)
add_subdirectory(drivers)
add_subdirectory(estimation)
add_subdirectory(perception)
add_subdirectory(planning)
add_subdirectory(control)
add_subdirectory(mission)

if(FORAGER_BUILD_TESTS)
    add_subdirectory(tests)
endif()

# --- Install rules and Debian package (make package): cmake/Packaging.cmake ---
include(Packaging)
