// Conversions between civnav's LCM messages and the displacement library's types.
#pragma once

#include <cstdint>
#include <string>

#include <civnav/chain_t.hpp>
#include <civnav/displacement_t.hpp>
#include <civnav/laser_spots_t.hpp>

#include "civnav/displacement/chain.h"
#include "civnav/displacement/kinematics.h"
#include "civnav/displacement/solver.h"

namespace civnav::convert {

/// Which screens' spots to put in a message.
enum class Screens { kBoth, kOnlyA, kOnlyB };

/// The spots (and distance reading) of a message; sigma 0 becomes `default_sigma_m`. The result is
/// checked by displacement::CheckObservation (the one spot validation, which the solver and the
/// EKF apply too): on failure this returns false with *error naming the problem and the spot.
bool ToObservation(const laser_spots_t& msg, const displacement::ModuleGeometry& geometry,
                   double default_sigma_m, displacement::Observation* obs, std::string* error);

laser_spots_t ToSpotsMessage(int64_t utime, const std::string& source, int module,
                             const displacement::Observation& obs, Screens screens);

/// A per-frame solve (or an EKF state) as a displacement_t; status from the solve.
displacement_t ToDisplacementMessage(int64_t utime, const std::string& source, int module,
                                     const displacement::Vector6& pose,
                                     const displacement::SolveSummary& summary);
displacement_t ToDisplacementMessage(int64_t utime, const std::string& source, int module,
                                     const displacement::Vector6& pose,
                                     const displacement::Matrix6& covariance);

int8_t ToStatusCode(displacement::SolveStatus status);

chain_t ToChainMessage(int64_t utime, const std::string& source,
                       const std::vector<displacement::StationPose>& stations);

displacement::Vector6 PoseOf(const displacement_t& msg);
displacement::Matrix6 CovarianceOf(const displacement_t& msg);

}  // namespace civnav::convert
