// Conversions between range_profile_t / corner_list_t and the feature library's types.
#pragma once

#include <string>
#include <vector>

#include <civnav/corner_list_t.hpp>
#include <civnav/range_profile_t.hpp>

#include "civnav/features/extractor.h"

namespace civnav::convert {

/// The points of a (validated) profile message, in message order: column, x_m, z_m,
/// resolution_m; a point with quality <= 0 is invalid (no return, no stripe) and ignored by the
/// extractor.
void ToProfilePoints(const range_profile_t& msg, std::vector<features::ProfilePoint>* points);

/// The corner list of one profile: every segment (endpoints projected on its line,
/// first_point/last_point its profile indices, rms_m the RMS perpendicular distance of its
/// points to the line) and every corner (a wildcard angle 0 with its flag set, covariance order
/// x z theta1 theta2, segment indices -1 for a wildcard side). `points` are the profile's.
corner_list_t ToCornerList(int64_t utime, const std::string& source,
                           const std::vector<features::ProfilePoint>& points,
                           const features::Features& features);

}  // namespace civnav::convert
