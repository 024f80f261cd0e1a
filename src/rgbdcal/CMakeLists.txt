# One library target per module; the order is the layer order of docs (DESIGN.md): a module links only
# modules above it.
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(sensor)
add_subdirectory(depth)
add_subdirectory(target)
add_subdirectory(calib)
add_subdirectory(eval)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(pipeline)
add_subdirectory(report)
