// The version of the build (cmake/civnavVersion.cmake writes civnav_version.h at every build).
#include "civnav/runtime/program.h"
#include "civnav_version.h"

namespace civnav::runtime {

const char* Version() { return CIVNAV_VERSION; }

}  // namespace civnav::runtime
