# tests/
add_subdirectory(integration)
