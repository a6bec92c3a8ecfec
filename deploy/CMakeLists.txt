# deploy/: the composition root — runners, launcher, recorder/replay, shipped configs, FIS files.
add_subdirectory(plots)
add_subdirectory(experiment)
add_subdirectory(runner)
add_subdirectory(launcher)
add_subdirectory(recorder)
add_subdirectory(web)
