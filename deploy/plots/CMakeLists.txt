# deploy/plots/: figures (gnuplot pngcairo) from the experiment CSVs and from recordings (MCAP).
brids_library(brids_plots SOURCES plots.cpp)
brids_library(brids_log_figures SOURCES log_figures.cpp
  DEPS brids_plots brids_session brids_experiment brids_learning)
brids_executable(brids_plot SOURCES plot_main.cpp DEPS brids_log_figures CLI11::CLI11)
