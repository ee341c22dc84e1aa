// Timestamps: `utime` is int64 microseconds since the Unix epoch (UTC), as in every LCM message.
#pragma once

#include <cstdint>
#include <string>

namespace civnav {

/// "2026-12-13T20:57:05.123456Z": UTC, always six fractional digits; before 1970 too
/// (-1 is "1969-12-31T23:59:59.999999Z").
std::string UtimeToIso8601(int64_t utime);

/// The wall-clock time now, in microseconds since the epoch.
int64_t NowUtime();

}  // namespace civnav
