#include "civnav/beacons/rbpf_reference.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/maps/CBeacon.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/math/TPose3D.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3DPDF.h>
#include <mrpt/poses/CPosePDFGaussian.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/CMetricMapBuilderRBPF.h>

#include "civnav/datasets/rawlog.h"

namespace civnav::beacons {

namespace {

mrpt::Clock::time_point MrptTime(int64_t utime) {
  return mrpt::Clock::time_point(mrpt::Clock::duration(datasets::rawlog::UtimeToMrptTicks(utime)));
}

// The increment that takes `from` to `to` (in `from`'s frame).
Pose2 Between(const Pose2& from, const Pose2& to) {
  const double c = std::cos(from.theta), s = std::sin(from.theta);
  const double dx = to.x - from.x, dy = to.y - from.y;
  return Pose2{c * dx + s * dy, -s * dx + c * dy, to.theta - from.theta};
}

}  // namespace

struct RbpfReference::Impl {
  std::unique_ptr<mrpt::slam::CMetricMapBuilderRBPF> builder;
  bool pending = false;
  mrpt::obs::CActionCollection action;
  mrpt::obs::CSensoryFrame frame;
  size_t pending_step = 0;
  std::map<int32_t, uint64_t> ranged;  ///< every beacon ID given to MRPT, with its range count

  /// The next action: `increment` as a raw odometry reading with the writer's motion model.
  void Queue(const Pose2& inc, const std::array<double, 9>& covariance, int64_t utime,
             size_t step) {
    mrpt::obs::CActionRobotMovement2D move;
    mrpt::obs::CActionRobotMovement2D::TMotionModelOptions model;  // MRPT's defaults
    double std_xy = 0, std_phi = 0;
    if (datasets::rawlog::FitGaussianOdometryModel({inc.x, inc.y, inc.theta}, covariance, &std_xy,
                                                   &std_phi)) {
      model.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
      model.gaussianModel.a1 = model.gaussianModel.a2 = 0;
      model.gaussianModel.a3 = model.gaussianModel.a4 = 0;
      model.gaussianModel.minStdXY = std_xy;
      model.gaussianModel.minStdPHI = std_phi;
    }
    move.computeFromOdometry(mrpt::poses::CPose2D(inc.x, inc.y, inc.theta), model);
    move.timestamp = MrptTime(utime);
    action.clear();
    frame.clear();
    action.insert(move);
    pending = true;
    pending_step = step;
  }

  size_t PathLength() const {
    const auto& ps = builder->mapPDF.m_particles;
    return ps.empty() || !ps[0].d ? 0 : ps[0].d->robotPath.size();
  }
};

RbpfSettings LoadRbpfSettings(const Config& c) {
  RbpfSettings s;
  s.mrpt_ini = c.GetString("rbpf", "mrpt_ini");
  s.seed = static_cast<uint64_t>(c.GetIntOr("particles", "seed", 1, 0, UINT32_MAX));
  s.max_range_m = c.GetDoubleOr("range", "max_range_m", s.max_range_m, Bounds::Positive());
  s.max_step_m = c.GetDoubleOr("motion", "max_step_m", s.max_step_m, Bounds::Positive());
  s.max_step_rad = c.GetDoubleOr("motion", "max_step_rad", s.max_step_rad, Bounds::Positive());
  s.converged_sigma_m =
      c.GetDoubleOr("map", "converged_sigma_m", s.converged_sigma_m, Bounds::Positive());
  return s;
}

RbpfReference::RbpfReference(const RbpfSettings& settings)
    : settings_(settings), impl_(std::make_unique<Impl>()) {
  std::ifstream in(settings_.mrpt_ini);
  if (!in) throw std::invalid_argument("cannot read MRPT ini '" + settings_.mrpt_ini + "'");
  std::stringstream text;
  text << in.rdbuf();
  try {
    // As MRPT's rbpf-slam program: the options of [MappingApplication] and its map sections.
    mrpt::config::CConfigFileMemory ini;
    ini.setContent(text.str());
    mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions options;
    options.loadFromConfigFile(ini, "MappingApplication");
    options.verbosity_level = mrpt::system::LVL_ERROR;  // the ini's DEBUG floods the output
    impl_->builder = std::make_unique<mrpt::slam::CMetricMapBuilderRBPF>(options);
    impl_->builder->setVerbosityLevel(mrpt::system::LVL_ERROR);
    impl_->builder->options.enableMapUpdating = true;
    impl_->builder->options.debugForceInsertion = false;
  } catch (const std::exception& e) {
    throw std::invalid_argument("MRPT refuses '" + settings_.mrpt_ini + "': " + e.what());
  }
  if (impl_->builder->mapPDF.particlesCount() == 0) {
    throw std::invalid_argument("MRPT ini '" + settings_.mrpt_ini + "' gives no particles");
  }
  mrpt::random::getRandomGenerator().randomize(static_cast<uint32_t>(settings_.seed));
  odom_.push_back(Pose2{});
  times_.push_back(0);
  pf_step_.assign(impl_->PathLength(), 0);
}

RbpfReference::~RbpfReference() = default;

void RbpfReference::SetInitialPose(const Pose2& p, int64_t utime,
                                   const std::array<double, 9>& covariance) {
  odom_.assign(1, p);
  times_.assign(1, utime);
  try {
    mrpt::poses::CPosePDFGaussian x0(mrpt::poses::CPose2D(p.x, p.y, p.theta));
    x0.cov.setZero();
    impl_->builder->initialize(mrpt::maps::CSimpleMap(), &x0);
    // Seeded after the builder is made, as rbpf-slam does (RANDOM_SEED).
    mrpt::random::getRandomGenerator().randomize(static_cast<uint32_t>(settings_.seed));
  } catch (const std::exception& e) {
    ++failed_;
    last_error_ = e.what();
  }
  pf_step_.assign(impl_->PathLength(), 0);
  // The start message (a zero increment) is MRPT's first action, as in a rawlog civnav-export
  // writes.
  std::array<double, 9> cov = covariance;
  for (double& v : cov) v = std::isfinite(v) ? v : 0.0;
  try {
    impl_->Queue({0.0, 0.0, 0.0}, cov, utime, 0);
  } catch (const std::exception& e) {
    ++failed_;
    last_error_ = e.what();
  }
}

bool RbpfReference::Odometry(int64_t utime, double dx, double dy, double dtheta,
                             const std::array<double, 9>& covariance) {
  if (!(std::isfinite(dx) && std::isfinite(dy) && std::isfinite(dtheta))) {
    ++counters_.nonfinite_odometry;
    return false;
  }
  bool finite_cov = true;
  for (double v : covariance) finite_cov = finite_cov && std::isfinite(v);
  if (!finite_cov) {
    ++counters_.nonfinite_odometry;
    return false;
  }
  if (std::hypot(dx, dy) > settings_.max_step_m || std::fabs(dtheta) > settings_.max_step_rad) {
    ++counters_.odometry_jump;
    return false;
  }
  ProcessPending();
  ++counters_.odometry;
  ++counters_.steps;
  odom_.push_back(ComposeIncrement(odom_.back(), dx, dy, dtheta));
  times_.push_back(utime);
  try {
    impl_->Queue({dx, dy, dtheta}, covariance, utime, odom_.size() - 1);
  } catch (const std::exception& e) {
    ++failed_;
    last_error_ = e.what();
  }
  return true;
}

int RbpfReference::Ranges(int64_t utime, const std::vector<RangeReading>& ranges, double sigma_m) {
  auto obs = mrpt::obs::CObservationBeaconRanges::Create();
  obs->timestamp = MrptTime(utime);
  obs->sensorLabel = "civnav";
  obs->stdError = static_cast<float>(std::isfinite(sigma_m) && sigma_m > 0 ? sigma_m : 0.0);
  obs->minSensorDistance = 0;
  double max_range = 0;
  int used = 0;
  for (const RangeReading& r : ranges) {
    if (!std::isfinite(r.range_m)) {
      ++counters_.nonfinite_range;
      continue;
    }
    if (r.range_m < 0.0 || r.range_m > settings_.max_range_m) {
      ++counters_.bad_range;
      continue;
    }
    mrpt::obs::CObservationBeaconRanges::TMeasurement m;
    m.beaconID = r.beacon_id;
    m.sensedDistance = static_cast<float>(r.range_m);
    m.sensorLocationOnRobot = mrpt::poses::CPoint3D(0, 0, 0);
    obs->sensedData.push_back(m);
    max_range = std::max(max_range, r.range_m);
    ++impl_->ranged[r.beacon_id];
    ++counters_.ranges;
    ++used;
  }
  if (used == 0) return 0;
  obs->maxSensorDistance = static_cast<float>(std::max(100.0, std::ceil(max_range)));
  if (!impl_->pending) {
    // Ranges before any action cannot happen after SetInitialPose; keep MRPT's rule (every pair
    // carries odometry) anyway with a zero increment.
    try {
      impl_->Queue({0.0, 0.0, 0.0}, {}, utime, odom_.size() - 1);
    } catch (const std::exception& e) {
      ++failed_;
      last_error_ = e.what();
    }
  }
  impl_->frame.insert(obs);
  return used;
}

void RbpfReference::ProcessPending() {
  if (!impl_->pending) return;
  impl_->pending = false;
  try {
    impl_->builder->processActionObservation(impl_->action, impl_->frame);
  } catch (const std::exception& e) {
    ++failed_;
    last_error_ = e.what();
  }
  const size_t n = impl_->PathLength();
  if (n < pf_step_.size()) pf_step_.resize(n);
  while (pf_step_.size() < n) pf_step_.push_back(impl_->pending_step);
}

void RbpfReference::Finish() { ProcessPending(); }

std::vector<std::pair<std::string, uint64_t>> RbpfReference::Extra() const {
  return {{"rbpf_failed_steps", failed_},
          {"rbpf_nonfinite_beacons", static_cast<uint64_t>(nonfinite_beacons_.size())},
          {"rbpf_path_poses", static_cast<uint64_t>(pf_step_.size())}};
}

size_t RbpfReference::ParticleCount() const { return impl_->builder->mapPDF.particlesCount(); }

std::vector<Pose2> RbpfReference::BestPath() const {
  std::deque<mrpt::math::TPose3D> mrpt_path;
  try {
    impl_->builder->getCurrentMostLikelyPath(mrpt_path);
  } catch (const std::exception&) {
    mrpt_path.clear();
  }
  // One pose per step: the last PF pose at or before the step, moved on by the odometry since.
  std::vector<Pose2> out;
  out.reserve(odom_.size());
  size_t j = 0;
  const size_t n = std::min(mrpt_path.size(), pf_step_.size());
  for (size_t k = 0; k < odom_.size(); ++k) {
    while (j + 1 < n && pf_step_[j + 1] <= k) ++j;
    Pose2 base = odom_.front();
    size_t base_step = 0;
    if (n > 0 && pf_step_[j] <= k) {
      const auto& q = mrpt_path[j];
      if (std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.yaw)) {
        base = Pose2{q.x, q.y, q.yaw};
        base_step = pf_step_[j];
      }
    }
    const Pose2 rel = Between(odom_[base_step], odom_[k]);
    out.push_back(ComposeIncrement(base, rel.x, rel.y, rel.theta));
  }
  return out;
}

Pose2 RbpfReference::BestPose() const {
  // The live pose: the best particle's last pose moved on by the odometry since.
  std::deque<mrpt::math::TPose3D> mrpt_path;
  try {
    impl_->builder->getCurrentMostLikelyPath(mrpt_path);
  } catch (const std::exception&) {
    mrpt_path.clear();
  }
  const size_t n = std::min(mrpt_path.size(), pf_step_.size());
  if (n == 0) return odom_.back();
  const auto& q = mrpt_path[n - 1];
  if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.yaw))) return odom_.back();
  const Pose2 rel = Between(odom_[pf_step_[n - 1]], odom_.back());
  return ComposeIncrement(Pose2{q.x, q.y, q.yaw}, rel.x, rel.y, rel.theta);
}

std::array<double, 9> RbpfReference::PoseCovariance() const {
  std::array<double, 9> c{};
  try {
    const auto pdf = impl_->builder->getCurrentPoseEstimation();
    const auto [cov, mean] = pdf->getCovarianceAndMean();
    (void)mean;
    const int k[3] = {0, 1, 3};  // x, y, yaw of MRPT's (x y z yaw pitch roll)
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) c[3 * i + j] = cov(k[i], k[j]);
    }
  } catch (const std::exception&) {
    c.fill(0.0);
  }
  for (double v : c) {
    if (!std::isfinite(v)) return std::array<double, 9>{};
  }
  return c;
}

std::vector<BeaconEstimate> RbpfReference::Map() const {
  std::map<int32_t, BeaconEstimate> by_id;
  for (const auto& [id, n] : impl_->ranged) {
    BeaconEstimate e;
    e.id = id;
    e.ranges = n;
    by_id[id] = e;
  }
  try {
    const mrpt::maps::CMultiMetricMap* mm = impl_->builder->getCurrentlyBuiltMetricMap();
    const auto bm = mm ? mm->mapByClass<mrpt::maps::CBeaconMap>() : nullptr;
    if (bm) {
      for (const mrpt::maps::CBeacon& b : *bm) {
        const auto [cov, mean] = b.getCovarianceAndMean();
        BeaconEstimate& e = by_id[static_cast<int32_t>(b.m_ID)];
        e.id = static_cast<int32_t>(b.m_ID);
        const double sxx = cov(0, 0), sxy = cov(0, 1), syy = cov(1, 1);
        if (!(std::isfinite(mean.x()) && std::isfinite(mean.y()) && std::isfinite(sxx) &&
              std::isfinite(sxy) && std::isfinite(syy))) {
          nonfinite_beacons_.insert(e.id);
          continue;
        }
        e.x = mean.x();
        e.y = mean.y();
        e.sxx = sxx;
        e.sxy = sxy;
        e.syy = syy;
        const double tr = 0.5 * (sxx + syy);
        const double largest =
            tr + std::sqrt(std::max(0.0, 0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy));
        const double lim = settings_.converged_sigma_m;
        if (b.m_typePDF != mrpt::maps::CBeacon::pdfGauss) {
          e.state = BeaconState::kAmbiguous;  // MRPT's ring of samples or sum of Gaussians
        } else {
          e.state = largest <= lim * lim ? BeaconState::kConverged : BeaconState::kTracking;
        }
      }
    }
  } catch (const std::exception&) {
    // The map as far as it was read.
  }
  std::vector<BeaconEstimate> out;
  out.reserve(by_id.size());
  for (const auto& [id, e] : by_id) out.push_back(e);
  return out;
}

}  // namespace civnav::beacons
