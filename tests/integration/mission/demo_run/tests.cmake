# The test runs the forager executable.
add_dependencies(${target} forager)
target_compile_definitions(${target} PRIVATE FORAGER_EXECUTABLE="$<TARGET_FILE:forager>")
