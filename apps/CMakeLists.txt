add_subdirectory(displacement-estimator)
add_subdirectory(civnav-sim)
add_subdirectory(civnav-eval)
add_subdirectory(civnav-import)
