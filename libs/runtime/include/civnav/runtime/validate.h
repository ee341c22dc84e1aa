// Validation of civnav messages, applied to every message a program receives and publishes.
//
// A message is valid when every floating-point field is finite, every length field matches its
// array, enumerations hold a known value and sizes are physically possible (an image's bytes match
// width x height x stride). Validate() returns an empty string for a valid message, otherwise the
// reason, whose first word is the rejection kind counted in the program summary ("nan", "size",
// "value"). Decoding problems ("undecodable") and timestamps that go backwards ("backwards") are
// detected by the runtime, not here.
#pragma once

#include <string>

#include <civnav/beacon_map_t.hpp>
#include <civnav/beacon_ranges_t.hpp>
#include <civnav/chain_t.hpp>
#include <civnav/corner_list_t.hpp>
#include <civnav/displacement_t.hpp>
#include <civnav/image_t.hpp>
#include <civnav/laser_spots_t.hpp>
#include <civnav/odometry_t.hpp>
#include <civnav/pose2d_t.hpp>
#include <civnav/range_profile_t.hpp>

namespace civnav::runtime {

std::string Validate(const image_t& m);
std::string Validate(const range_profile_t& m);
std::string Validate(const corner_list_t& m);
std::string Validate(const laser_spots_t& m);
std::string Validate(const displacement_t& m);
std::string Validate(const chain_t& m);
std::string Validate(const odometry_t& m);
std::string Validate(const beacon_ranges_t& m);
std::string Validate(const beacon_map_t& m);
std::string Validate(const pose2d_t& m);

/// The kind of a rejection reason: its first word ("nan: pose[2]" -> "nan").
std::string RejectionKind(const std::string& reason);

}  // namespace civnav::runtime
