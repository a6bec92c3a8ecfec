# agents/: learners (fuzzy systems, Q-learning), the agent node, teleop, formation.
add_subdirectory(fuzzy)
add_subdirectory(learning)
add_subdirectory(node)
add_subdirectory(teleop)
add_subdirectory(formation)
