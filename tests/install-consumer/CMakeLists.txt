# An outside project that uses an installed civnav: scripts/test configures, builds and runs it
# against `cmake --install build --prefix build/install`.
cmake_minimum_required(VERSION 3.16)
project(civnav_install_consumer CXX)
find_package(civnav 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE civnav::displacement civnav::lcmtypes)
