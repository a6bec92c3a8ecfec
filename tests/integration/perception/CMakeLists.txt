# Perception in the loop and the live viewer over real processes (brids_launch, the nodes),
# loopback-only, domain ids 170..179.
brids_test(brids_perception_loop_tests SOURCES perception_loop_test.cpp
  DEPS brids_lockstep_support brids_perception_viewer LABEL integration TIMEOUT 200
  # Every case runs the one shared scenario in domain 170 and one scratch directory.
  RESOURCE_LOCK brids_domain_170)
add_dependencies(brids_perception_loop_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_tracker brids_viewer)

# The tracker node on recorded footage (video file, image sequence) and bad inputs: real
# processes (brids_render, brids_calibrate, brids_tracker) and this test as a DDS subscriber.
# Domain ids 171 (video), 173 (bad inputs), 174 (bad frames in an image sequence), 175 (a
# tracker joining an episode under way), 25 (real-time timeout), one per case.
brids_test(brids_tracker_source_tests SOURCES tracker_source_test.cpp
  DEPS brids_lockstep_support brids_perception_tracker LABEL integration TIMEOUT 300)
add_dependencies(brids_tracker_source_tests brids_tracker brids_render brids_calibrate)
