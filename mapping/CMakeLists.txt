# Three rooms, dependencies one way:
#   field/     map making: scalar fields, spline, contours, colormap, peaks, heatmap, export
#   adaptive/  adaptive sampling: Gaussian process, hyperparameter fit, acquisition, planner
#   scan/      the scan: config, planners, probe cycle, sessions, rig, compare
add_subdirectory(field)
add_subdirectory(adaptive)
add_subdirectory(scan)
