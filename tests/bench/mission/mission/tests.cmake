# The benchmark runs the forager executable (its timeout: timeout_s).
add_dependencies(${target} forager)
target_compile_definitions(${target} PRIVATE FORAGER_EXECUTABLE="$<TARGET_FILE:forager>")
