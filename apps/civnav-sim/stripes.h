// civnav-sim's structured-light image stream ([scenario] stream = stripes): see stripes.cpp.
#pragma once

#include <memory>

#include "civnav/runtime/program.h"

namespace civnav::simapp {

/// Reads the scenario ([scenario], [camera], [laser], [image], [reflections], [rooms]) strictly.
std::unique_ptr<runtime::Node> MakeStripesSimNode(const Config& c);

}  // namespace civnav::simapp
