# simulator/: kinematics (the one place for e-puck motion maths), world, insect models, step.
add_subdirectory(kinematics)
add_subdirectory(world)
add_subdirectory(node)
