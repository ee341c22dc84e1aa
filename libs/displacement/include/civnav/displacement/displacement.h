// The dual laser-vision displacement library: kinematics, single-frame solver, EKF and chains.
#pragma once

#include "civnav/displacement/chain.h"
#include "civnav/displacement/ekf.h"
#include "civnav/displacement/kinematics.h"
#include "civnav/displacement/solver.h"
