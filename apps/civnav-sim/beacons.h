// civnav-sim's beacons stream ([scenario] stream = beacons): see beacons.cpp.
#pragma once

#include <memory>

#include "civnav/runtime/program.h"

namespace civnav::simapp {

/// Reads the scenario ([scenario], [beacons], [robot], [odometry], [ranges], [walkers]) strictly.
std::unique_ptr<runtime::Node> MakeBeaconSimNode(const Config& c);

}  // namespace civnav::simapp
