# tests/
add_subdirectory(procfs)
add_subdirectory(integration)
add_subdirectory(bench)
add_subdirectory(soak)
add_subdirectory(fuzz)
