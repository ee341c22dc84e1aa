# One library per concern; algorithm libraries know nothing of LCM.
add_subdirectory(core)          # strict configuration, errors, logging, CSV
add_subdirectory(plot)          # PNG plots drawn with OpenCV
add_subdirectory(displacement)  # dual laser-vision kinematics, solvers, EKF, chains
add_subdirectory(screen)        # screen cameras: spot detection, homography
add_subdirectory(structured_light)  # line-laser stripe: camera, laser plane, detection, profiles
add_subdirectory(features)      # range-profile features: breakpoints, TLS lines, corners
add_subdirectory(beacons)       # range-only FastSLAM: shared maps and paths, trilateration, filter
add_subdirectory(datasets)      # readers of recorded datasets and file formats
add_subdirectory(sim)           # simulators with ground truth
add_subdirectory(eval)          # scoring estimates against ground truth (NEES, bands)
add_subdirectory(convert)       # LCM messages <-> library types
add_subdirectory(runtime)       # the LCM program loop every program shares
