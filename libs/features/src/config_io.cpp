#include "civnav/features/config_io.h"
