#Cost per range update against the number of beacons, and resident memory(docs / beacons.md).
add_executable(civnav_beacons_bench beacons_bench.cpp)
    target_link_libraries(civnav_beacons_bench PRIVATE civnav::beacons benchmark::benchmark)
        add_executable(civnav_beacons_memory beacons_memory.cpp)
            target_link_libraries(civnav_beacons_memory PRIVATE civnav::beacons)
# The filter on CMU Plaza 1 without the program: libs/datasets' Plaza reader, libs/eval's scoring
# (docs/beacons.md). The program's figures: plaza_runs.sh.
add_executable(civnav_plaza_first_run plaza_first_run.cpp)
target_link_libraries(civnav_plaza_first_run PRIVATE civnav::beacons civnav::datasets civnav::eval)
add_executable(civnav_beacons_plot plot_cost.cpp)
target_link_libraries(civnav_beacons_plot PRIVATE civnav::plot)
# Tags of beacon-slam against the simulator's GT_TAG_POSES (docs/beacons.md, "Tags").
add_executable(civnav_score_tags score_tags.cpp)
target_link_libraries(civnav_score_tags PRIVATE civnav::beacons civnav::core civnav::lcmtypes LCM::lcm)
