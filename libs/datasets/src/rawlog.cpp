#include "civnav/datasets/rawlog.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CRawlog.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPosePDFGaussian.h>
#include <mrpt/serialization/CArchive.h>

namespace civnav::datasets::rawlog {

namespace {

using mrpt::obs::CObservation;

// MRPT's epoch (1601-01-01) to the Unix epoch, in 100 ns ticks.
constexpr int64_t kUnixEpochTicks = INT64_C(116444736000000000);

void Stamp(const mrpt::Clock::time_point& t, Record* r) {
  const int64_t ticks = t.time_since_epoch().count();
  r->has_stamp = ticks != 0;
  r->utime = r->has_stamp ? MrptTicksToUtime(ticks) : 0;
}

mrpt::Clock::time_point ToMrpt(int64_t utime) {
  return mrpt::Clock::time_point(mrpt::Clock::duration(UtimeToMrptTicks(utime)));
}

std::string ClassName(const mrpt::rtti::CObject& o) { return o.GetRuntimeClass()->className; }

// Appends the record of one observation, or counts it as ignored.
void AddObservation(const CObservation& o, int64_t entry, Contents* c) {
  Record r;
  r.entry = entry;
  Stamp(o.timestamp, &r);
  r.sensor_label = o.sensorLabel;
  if (const auto* b = dynamic_cast<const mrpt::obs::CObservationBeaconRanges*>(&o)) {
    r.kind = Kind::kBeaconRanges;
    r.sigma_m = b->stdError;
    r.min_range_m = b->minSensorDistance;
    r.max_range_m = b->maxSensorDistance;
    for (const auto& m : b->sensedData) {
      BeaconRange br;
      br.beacon_id = m.beaconID;
      br.range_m = m.sensedDistance;
      br.sensor_x_m = m.sensorLocationOnRobot.x();
      br.sensor_y_m = m.sensorLocationOnRobot.y();
      br.sensor_z_m = m.sensorLocationOnRobot.z();
      r.ranges.push_back(br);
    }
  } else if (const auto* s = dynamic_cast<const mrpt::obs::CObservation2DRangeScan*>(&o)) {
    r.kind = Kind::kScan;
    r.sigma_m = s->stdError;
    r.max_range_m = s->maxRange;
    const size_t n = s->getScanSize();
    r.beams.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      Beam b;
      b.index = static_cast<int32_t>(i);
      b.angle_rad = s->getScanAngle(i);
      b.range_m = s->getScanRange(i);
      b.valid = s->getScanRangeValidity(i);
      r.beams.push_back(b);
    }
  } else if (const auto* od = dynamic_cast<const mrpt::obs::CObservationOdometry*>(&o)) {
    r.kind = Kind::kOdometryPose;
    r.pose = {od->odometry.x(), od->odometry.y(), od->odometry.phi()};
  } else {
    ++c->ignored[ClassName(o)];
    return;
  }
  c->records.push_back(std::move(r));
}

}  // namespace

std::vector<TruthBeacon> ReadBeaconTruth(const std::string& path, std::vector<Issue>* issues) {
  std::vector<TruthBeacon> out;
  ForEachTextRow(path, issues, [&](const std::vector<std::string>& f) -> std::string {
    if (f.size() < 4)
      return "expected at least 4 fields (id x y z), got " + std::to_string(f.size());
    double v[3];
    const std::string why =
        ParseRealFields(std::vector<std::string>(f.begin() + 1, f.begin() + 4), 3, "x y z", v);
    if (!why.empty()) return why;
    TruthBeacon b;
    if (!ParseIntegral(f[0], &b.id)) return "beacon id '" + f[0] + "' is not an integer";
    for (const auto& other : out) {
      if (other.id == b.id) return "beacon " + std::to_string(b.id) + " given twice";
    }
    b.x_m = v[0];
    b.y_m = v[1];
    b.z_m = v[2];
    out.push_back(b);
    return "";
  });
  return out;
}

int64_t MrptTicksToUtime(int64_t ticks) {
  const int64_t t = ticks - kUnixEpochTicks;
  // Round to the nearest microsecond (ties away from zero).
  return t >= 0 ? (t + 5) / 10 : -((-t + 5) / 10);
}

int64_t UtimeToMrptTicks(int64_t utime) { return utime * 10 + kUnixEpochTicks; }

Contents Read(const std::string& path) {
  mrpt::io::CFileGZInputStream in;
  bool opened = false;
  try {
    opened = in.open(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot open rawlog '" + path + "': " + e.what());
  }
  if (!opened) throw std::runtime_error("cannot open rawlog '" + path + "'");
  auto ar = mrpt::serialization::archiveFrom(in);
  Contents c;
  size_t mrpt_entry = 0;
  while (true) {
    mrpt::obs::CActionCollection::Ptr actions;
    mrpt::obs::CSensoryFrame::Ptr frame;
    CObservation::Ptr observation;
    bool more = false;
    try {
      more = mrpt::obs::CRawlog::getActionObservationPairOrObservation(ar, actions, frame,
                                                                       observation, mrpt_entry);
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ": entry " + std::to_string(c.entries) +
                               " cannot be read: " + e.what());
    }
    if (!more) break;
    if (actions) {
      const int64_t entry = c.entries++;
      for (const auto& a : *actions) {
        const auto* m = dynamic_cast<const mrpt::obs::CActionRobotMovement2D*>(a.get());
        if (!m || !m->poseChange) {
          ++c.ignored[ClassName(*a)];
          continue;
        }
        Record r;
        r.kind = Kind::kOdometryIncrement;
        r.entry = entry;
        Stamp(m->timestamp, &r);
        mrpt::poses::CPose2D mean;
        mrpt::math::CMatrixDouble33 cov;
        m->poseChange->getCovarianceAndMean(cov, mean);
        r.pose = {mean.x(), mean.y(), mean.phi()};
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) r.covariance[3 * i + j] = cov(i, j);
        }
        c.records.push_back(std::move(r));
      }
    }
    if (frame) {
      const int64_t entry = c.entries++;
      for (const auto& o : *frame) AddObservation(*o, entry, &c);
    }
    if (observation) AddObservation(*observation, c.entries++, &c);
  }
  if (c.entries == 0 && in.getTotalBytesCount() > 0) {
    throw std::runtime_error(path + ": not an MRPT rawlog (no entry could be read)");
  }
  return c;
}

struct Writer::Impl {
  mrpt::io::CFileGZOutputStream out;
  std::unique_ptr<mrpt::serialization::CArchive> ar;
  bool have_action = false;
  mrpt::obs::CActionCollection action;
  mrpt::obs::CSensoryFrame frame;
  int64_t entries = 0;
  bool closed = false;

  void FlushPair() {
    if (!have_action) return;
    *ar << action << frame;
    entries += 2;
    action.clear();
    frame.clear();
    have_action = false;
  }
};

Writer::Writer(const std::string& path) : impl_(std::make_unique<Impl>()) {
  const bool gz = path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  bool opened = false;
  try {
    opened = impl_->out.open(path, gz ? 6 : 0);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write rawlog '" + path + "': " + e.what());
  }
  if (!opened) throw std::runtime_error("cannot write rawlog '" + path + "'");
  impl_->ar =
      std::make_unique<mrpt::serialization::CArchiveStreamBase<mrpt::io::CStream>>(impl_->out);
}

Writer::~Writer() {
  try {
    Close();
  } catch (...) {
    // Destructors do not throw; call Close() to see the error.
  }
}

bool FitGaussianOdometryModel(const Pose2& increment, const std::array<double, 9>& covariance,
                              double* min_std_xy, double* min_std_phi) {
  bool has_covariance = false;
  for (double v : covariance) has_covariance |= v != 0;
  if (!has_covariance) return false;
  // MRPT's Gaussian model with a1..a4 = 0 gives C = J diag(s_xy^2, s_xy^2, s_phi^2) J^T, with
  // J = [H, j; 0 1], H the rotation by dphi/2 and j = d(x, y)/d(phi) (as computeFromOdometry);
  // s_phi^2 = C_phiphi, and s_xy^2 from the trace of the x-y block less s_phi^2 |j|^2.
  const double half = 0.5 * increment.theta_rad;
  const double c = std::cos(half), s = std::sin(half);
  const double jx = -s * increment.x_m - c * increment.y_m;
  const double jy = c * increment.x_m - s * increment.y_m;
  const double var_phi = std::max(0.0, covariance[8]);
  const double var_xy =
      std::max(0.0, 0.5 * (covariance[0] + covariance[4] - var_phi * (jx * jx + jy * jy)));
  *min_std_xy = std::sqrt(var_xy);
  *min_std_phi = std::sqrt(var_phi);
  return true;
}

void Writer::AddOdometry(int64_t utime, const Pose2& increment,
                         const std::array<double, 9>& covariance) {
  if (impl_->closed) throw std::logic_error("rawlog::Writer: AddOdometry after Close");
  impl_->FlushPair();
  mrpt::obs::CActionRobotMovement2D m;
  const mrpt::poses::CPose2D mean(increment.x_m, increment.y_m, increment.theta_rad);
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions model;  // MRPT's defaults
  double std_xy = 0, std_phi = 0;
  if (FitGaussianOdometryModel(increment, covariance, &std_xy, &std_phi)) {
    model.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
    model.gaussianModel.a1 = model.gaussianModel.a2 = 0;
    model.gaussianModel.a3 = model.gaussianModel.a4 = 0;
    model.gaussianModel.minStdXY = std_xy;
    model.gaussianModel.minStdPHI = std_phi;
  }
  // Always emOdometry: rbpf-slam treats other estimation methods differently (measured: MRPT's
  // RO-SLAM demo stored as emScan2DMatching gave 20x the beacon error).
  m.computeFromOdometry(mean, model);
  m.timestamp = ToMrpt(utime);
  impl_->action.insert(m);
  impl_->have_action = true;
}

void Writer::AddBeaconRanges(int64_t utime, const std::vector<BeaconRange>& ranges, double sigma_m,
                             const std::string& sensor_label) {
  if (impl_->closed) throw std::logic_error("rawlog::Writer: AddBeaconRanges after Close");
  if (!impl_->have_action) AddOdometry(utime, {}, {});
  auto o = mrpt::obs::CObservationBeaconRanges::Create();
  o->timestamp = ToMrpt(utime);
  o->sensorLabel = sensor_label;
  o->stdError = static_cast<float>(sigma_m);
  o->minSensorDistance = 0;
  double max_range = 0;
  for (const auto& r : ranges) {
    mrpt::obs::CObservationBeaconRanges::TMeasurement m;
    m.beaconID = r.beacon_id;
    m.sensedDistance = static_cast<float>(r.range_m);
    m.sensorLocationOnRobot = mrpt::poses::CPoint3D(r.sensor_x_m, r.sensor_y_m, r.sensor_z_m);
    o->sensedData.push_back(m);
    max_range = std::max(max_range, r.range_m);
  }
  o->maxSensorDistance = static_cast<float>(std::max(100.0, std::ceil(max_range)));
  impl_->frame.insert(o);
}

void Writer::Close() {
  if (impl_->closed) return;
  impl_->FlushPair();
  impl_->closed = true;
  impl_->ar.reset();
  impl_->out.close();
}

int64_t Writer::entries_written() const { return impl_->entries; }

}  // namespace civnav::datasets::rawlog
