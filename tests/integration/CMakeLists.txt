add_subdirectory(dds)
add_subdirectory(lockstep)
add_subdirectory(bridge)
add_subdirectory(perception)
