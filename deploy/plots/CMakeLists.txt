# deploy/plots/: figures (gnuplot pngcairo) from the experiment CSVs.
brids_library(brids_plots SOURCES plots.cpp)
