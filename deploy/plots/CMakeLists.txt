# deploy/plots/: figures (gnuplot pngcairo) from the experiment CSVs.
brids_library(brids_plots SOURCES plots.cpp)
brids_executable(brids_plot SOURCES plot_main.cpp DEPS brids_plots)
