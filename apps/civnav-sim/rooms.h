// civnav-sim's rooms stream ([scenario] stream = rooms): see rooms.cpp.
#pragma once

#include <memory>

#include "civnav/runtime/program.h"

namespace civnav::simapp {

/// Reads the scenario ([scenario], [sensor], [rooms], [truth]) strictly.
std::unique_ptr<runtime::Node> MakeRoomsSimNode(const Config& c);

}  // namespace civnav::simapp
