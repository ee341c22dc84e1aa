#include "civnav/convert/features.h"

#include <cmath>

namespace civnav::convert {

void ToProfilePoints(const range_profile_t& msg, std::vector<features::ProfilePoint>* points) {
  points->resize(msg.points.size());
  for (size_t i = 0; i < msg.points.size(); ++i) {
    const range_point_t& q = msg.points[i];
    features::ProfilePoint& p = (*points)[i];
    p.x_m = q.x_m;
    p.z_m = q.z_m;
    p.column = q.column;
    p.resolution_m = q.resolution_m;
    p.valid = q.quality > 0;
  }
}

corner_list_t ToCornerList(int64_t utime, const std::string& source,
                           const std::vector<features::ProfilePoint>& points,
                           const features::Features& f) {
  corner_list_t m;
  m.utime = utime;
  m.source = source;
  m.segments.reserve(f.segments.size());
  for (const features::Segment& s : f.segments) {
    line_segment_t q{};
    q.x0_m = s.start.x();
    q.z0_m = s.start.y();
    q.x1_m = s.end.x();
    q.z1_m = s.end.y();
    q.first_point = s.first;
    q.last_point = s.last;
    double sum = 0;
    int n = 0;
    for (int k = s.first; k <= s.last; ++k) {
      const features::ProfilePoint& p = points[static_cast<size_t>(k)];
      if (!p.valid) continue;
      const double d = s.line.Distance({p.x_m, p.z_m});
      sum += d * d;
      ++n;
    }
    q.rms_m = n > 0 ? std::sqrt(sum / n) : 0.0;
    m.segments.push_back(q);
  }
  m.corners.reserve(f.corners.size());
  for (const features::Corner& k : f.corners) {
    corner_t q{};
    q.x_m = k.position.x();
    q.z_m = k.position.y();
    q.theta1_rad = k.wild1 ? 0.0 : k.theta1_rad;
    q.theta2_rad = k.wild2 ? 0.0 : k.theta2_rad;
    q.flags = static_cast<int8_t>((k.wild1 ? corner_t::WILDCARD_1 : 0) |
                                  (k.wild2 ? corner_t::WILDCARD_2 : 0));
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) q.covariance[r][c] = k.covariance(r, c);
    q.segment1 = k.segment1;
    q.segment2 = k.segment2;
    m.corners.push_back(q);
  }
  m.n_segments = static_cast<int32_t>(m.segments.size());
  m.n_corners = static_cast<int32_t>(m.corners.size());
  return m;
}

}  // namespace civnav::convert
