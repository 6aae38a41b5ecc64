# The rooms of mapping, dependencies one way:
#   field/       map making: scalar fields, spline, contours, colormap, peaks, heatmap, export
#   adaptive/    adaptive sampling: Gaussian process, hyperparameter fit, acquisition, planner
#   rig/         the rig's configuration read once, its devices opened from it, the Rig, the rig
#                clock
#   scan/        the scan: config, probe, plan, maps, session
#   procedures/  calibration, registration, validation
#   compare/     the strategies run and scored on the simulator's phantom
add_subdirectory(field)
add_subdirectory(adaptive)
add_subdirectory(rig)
add_subdirectory(scan)
add_subdirectory(procedures)
add_subdirectory(compare)
