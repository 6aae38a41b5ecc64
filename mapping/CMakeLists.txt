# Three rooms, dependencies one way:
#   field/     map making: scalar fields, spline, contours, colormap, peaks, heatmap, export
#   adaptive/  adaptive sampling: Gaussian process, hyperparameter fit, acquisition, planner
#   rig/       the rig's configuration: devices, stage, load cells, robot, geometry, simulator
#   scan/      the scan: config, planners, probe cycle, sessions, rig, compare
add_subdirectory(field)
add_subdirectory(adaptive)
add_subdirectory(rig)
add_subdirectory(scan)
