# common: dependency-free value types every layer shares (time). Header-only,
# below hal, so algorithms can use them without naming the HAL.
add_library(forager_common INTERFACE)
target_include_directories(forager_common INTERFACE "${PROJECT_SOURCE_DIR}")
