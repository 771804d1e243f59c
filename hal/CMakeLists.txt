# hal: the device interfaces and what every backend shares (schedule, time,
# logging). Backends are separate targets, chosen at link and start-up time,
# never by #if inside module code.
forager_add_module(forager_hal DEPS forager_common Threads::Threads)
add_subdirectory(linux)
add_subdirectory(sim)
add_subdirectory(mock)
