#include "civnav/beacons/slam.h"

#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/bayes/CParticleFilterData.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/random/RandomGenerators.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>

#include "civnav/core/normal.h"

namespace civnav::beacons {

const char* ToString(BeaconState s) {
  switch (s) {
    case BeaconState::kGathering:
      return "gathering";
    case BeaconState::kAmbiguous:
      return "ambiguous";
    case BeaconState::kTracking:
      return "tracking";
    case BeaconState::kConverged:
      return "converged";
  }
  return "?";
}

namespace {

/// One particle: a path hypothesis, its map, its heading bias and range calibration. Copying it
/// copies handles only (the Store shares the rest).
struct ParticleState {
  Pose2 pose;
  PathRef path;
  MapRoot map;
  uint32_t token = 0;
  double heading_bias = 0.0;  ///< rad per metre travelled, added to the odometry's dtheta
  RangeCalibration cal;
};

/// The rigid transform T (a pose: rotation theta, then translation) minimising
/// sum w |T p - o|^2 from the sums g = (w, w p, w o, w p.o, w p x o); identity without data.
Pose2 FitGauge(const std::array<double, 7>& g) {
  const double sw = g[0];
  if (!(sw > 0.0)) return Pose2{};
  const double px = g[1] / sw, py = g[2] / sw, ox = g[3] / sw, oy = g[4] / sw;
  const double dot = g[5] - sw * (px * ox + py * oy);
  const double cross = g[6] - sw * (px * oy - py * ox);
  if (!(std::fabs(dot) + std::fabs(cross) > 0.0)) return Pose2{};
  const double th = std::atan2(cross, dot);
  const double c = std::cos(th), s = std::sin(th);
  Pose2 t{ox - (c * px - s * py), oy - (s * px + c * py), th};
  if (!(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.theta))) return Pose2{};
  return t;
}

/// T applied to pose p.
Pose2 Apply(const Pose2& t, const Pose2& p) {
  const double c = std::cos(t.theta), s = std::sin(t.theta);
  Pose2 r{t.x + c * p.x - s * p.y, t.y + s * p.x + c * p.y, p.theta + t.theta};
  r.theta = std::atan2(std::sin(r.theta), std::cos(r.theta));
  return r;
}

Pose2 Compose(const Pose2& a, double dx, double dy, double dtheta) {
  const double c = std::cos(a.theta), s = std::sin(a.theta);
  Pose2 r{a.x + c * dx - s * dy, a.y + s * dx + c * dy, a.theta + dtheta};
  // Back into [-pi, pi]: a step turns by less than pi (max_step_rad, plus noise), so one turn
  // of 2 pi does; the loops keep any other finite input wrapped too.
  while (r.theta > M_PI) r.theta -= 2.0 * M_PI;
  while (r.theta < -M_PI) r.theta += 2.0 * M_PI;
  return r;
}

/// Cholesky factor (row-major lower triangle) of a symmetric 3x3 `c` that may be semi-definite:
/// a pivot within `tol` of zero gives a zero column, provided what remains below it is zero too
/// (r^2 <= tol * c_ii). False when `c` is not positive semi-definite to that tolerance.
bool SemiDefiniteCholesky(const std::array<double, 9>& c, double tol, std::array<double, 9>* l) {
  std::array<double, 9>& L = *l;
  L.fill(0.0);
  for (size_t j = 0; j < 3; ++j) {
    double d = c[4 * j];
    for (size_t k = 0; k < j; ++k) d -= L[3 * j + k] * L[3 * j + k];
    if (d < -tol) return false;
    const bool zero_pivot = d <= tol;
    if (!zero_pivot) L[4 * j] = std::sqrt(d);
    for (size_t i = j + 1; i < 3; ++i) {
      double r = c[3 * i + j];
      for (size_t k = 0; k < j; ++k) r -= L[3 * i + k] * L[3 * j + k];
      if (zero_pivot) {
        if (r * r > tol * std::max(c[4 * i], 0.0)) return false;
      } else {
        L[3 * i + j] = r / L[4 * j];
      }
    }
  }
  return true;
}

/// The [motion] model's sigmas of one increment (x and y; heading).
void ModelSigmas(const MotionNoise& m, double dx, double dy, double dtheta, double* s_xy,
                 double* s_th) {
  const double ds = std::hypot(dx, dy);
  *s_xy = m.sigma_xy_m + m.sigma_xy_per_m * ds;
  *s_th = m.sigma_theta_rad + m.sigma_theta_per_rad * std::fabs(dtheta) + m.sigma_theta_per_m * ds;
}

/// What a step's ranges do in the particles, parallel to the observation's measurements.
struct RangeJob {
  uint32_t index = 0;
  bool init = false;  ///< seed the beacon from `result`; else update it
  /// With `init`: the mirror image (0 or 1) the odometry-frame samples decided. Particles holding
  /// it update their beacon; the others are re-seeded from `result` (-1: seed every particle).
  int keep = -1;
  TrilaterationResult result;
  Pose2 odom;  ///< odometry-frame pose the hypotheses are relative to
};

}  // namespace

struct BeaconSlam::Track {
  int32_t id = 0;
  bool seeded = false;  ///< in every particle's map
  int hypotheses = 0;   ///< 2 while the mirror images are undecided in the odometry frame
  std::array<BeaconHypothesis, 2> mirrors{};  ///< the two images at seeding (odometry frame)
  double seed_var = -1.0;  ///< odometry position variance at seeding; < 0: not trilaterated
  Pose2 seed_odom;         ///< dead-reckoned pose at seeding
  uint64_t ranges = 0;
  std::deque<RangeSample> samples;
};

class BeaconSlam::Particles
    : public mrpt::bayes::CParticleFilterData<ParticleState>,
      public mrpt::bayes::CParticleFilterDataImpl<
          BeaconSlam::Particles, mrpt::bayes::CParticleFilterData<ParticleState>::CParticleList> {
 public:
  using Base = mrpt::bayes::CParticleFilterDataImpl<
      BeaconSlam::Particles, mrpt::bayes::CParticleFilterData<ParticleState>::CParticleList>;

  Particles(const BeaconSlamSettings& s, Counters& counters)
      : settings(s),
        counters(counters),
        rng(s.seed),
        model(s.range),
        noise(s.range.sigma_m, s.noise.prior_ranges, s.noise.memory_ranges, s.noise.min_sigma_m,
              s.noise.max_sigma_m) {
    if (s.noise.estimate) model.sigma_m = noise.sigma_m();
  }

  const BeaconSlamSettings& settings;
  Counters& counters;
  Store store;
  std::mt19937_64 rng;
  std::vector<RangeJob> jobs;          ///< this step's ranges (the observation carries the same)
  std::vector<MapRoot> roots_;         ///< scratch of Update
  std::vector<const Beacon*> priors_;  ///< scratch of Update
  std::vector<double> w_;              ///< scratch of Update: normalised weights before it
  std::vector<double> noise_e_, noise_w_;  ///< scratch of Update: per range, E-step sums
  /// The range model in use: settings.range with sigma_m the current noise estimate.
  RangeModel model;
  RangeNoise noise;

  /// The new beacons' sigma floor at the current noise estimate.
  double SigmaFloor() const {
    const double f = settings.init_sigma_floor_m;
    return settings.noise.estimate ? f * model.sigma_m / settings.range.sigma_m : f;
  }
  /// Adds `count` absolute noise values `a` (m) to the noise estimate.
  void AddNoise(double a, int count) {
    if (!settings.noise.estimate) return;
    for (int k = 0; k < count; ++k) noise.Add(a);
    model.sigma_m = noise.sigma_m();
  }

  /// N(0, sigma^2) by the ziggurat (core/normal.h); 0, without a draw, for sigma <= 0.
  double Normal(double sigma) { return normal(rng, sigma); }
  const core::ZigguratNormal& normal = core::ZigguratNormal::Get();

  /// After MRPT has resampled: every particle gets a fresh owner token, since the survivors now
  /// share their nodes, and an equal weight. (MRPT 2.5.8's performResampling resets the weights
  /// only for an explicit output particle count; CParticleFilter::executeOn passes none, so the
  /// old weights would survive resampling and count twice. Measured: tests/beacons/slam_test.)
  void performSubstitution(const std::vector<size_t>& indx) override {
    Base::performSubstitution(indx);
    for (auto& p : m_particles) {
      p.d->token = store.NewToken();
      p.log_w = 0.0;
    }
    ++counters.resamplings;
  }

  std::vector<MapRoot> Maps() const {
    std::vector<MapRoot> r;
    for (const auto& p : m_particles) r.push_back(p.d->map);
    return r;
  }
  std::vector<PathRef> Paths() const {
    std::vector<PathRef> r;
    for (const auto& p : m_particles) r.push_back(p.d->path);
    return r;
  }
  size_t Best() const {
    size_t best = 0;
    for (size_t i = 1; i < m_particles.size(); ++i) {
      if (m_particles[i].log_w > m_particles[best].log_w) best = i;
    }
    return best;
  }

 protected:
  void prediction_and_update_pfStandardProposal(
      const mrpt::obs::CActionCollection* action, const mrpt::obs::CSensoryFrame* observation,
      const mrpt::bayes::CParticleFilter::TParticleFilterOptions&) override {
    if (action != nullptr) {
      const auto move = action->getActionByClass<mrpt::obs::CActionRobotMovement2D>();
      if (move) Predict(move->rawOdometryIncrementReading);
    }
    if (observation != nullptr) {
      const auto obs = observation->getObservationByClass<mrpt::obs::CObservationBeaconRanges>();
      if (obs && obs->sensedData.size() == jobs.size()) Update(*obs);
    }
  }

 private:
  void Predict(const mrpt::poses::CPose2D& inc) { Predict(inc.x(), inc.y(), inc.phi()); }

 public:
  /// The motion step of every particle: a sample of the odometry increment (robot frame) with
  /// the particle's heading bias, appended to its path. Weights do not change.
  /// With `lower` (the Cholesky factor of the increment's covariance, row-major, dx dy dtheta),
  /// the noise is lower * (three standard normals) instead of the [motion] model's.
  void Predict(double dx, double dy, double dtheta, const std::array<double, 9>* lower = nullptr) {
    const double ds = std::hypot(dx, dy);
    const double walk = settings.heading_bias.walk_sigma_rad_per_m * std::sqrt(ds);
    if (lower != nullptr) {
      const std::array<double, 9>& L = *lower;
      for (auto& part : m_particles) {
        ParticleState& p = *part.d;
        const double z0 = Normal(1.0);
        const double z1 = Normal(1.0);
        const double z2 = Normal(1.0);
        const double ex = L[0] * z0;
        const double ey = L[3] * z0 + L[4] * z1;
        const double eth = L[6] * z0 + L[7] * z1 + L[8] * z2;
        p.pose = Compose(p.pose, dx + ex, dy + ey, dtheta + eth + p.heading_bias * ds);
        p.heading_bias += Normal(walk);
        store.Append(p.path, p.pose);
      }
      return;
    }
    double s_xy = 0.0, s_th = 0.0;
    ModelSigmas(settings.motion, dx, dy, dtheta, &s_xy, &s_th);
    for (auto& part : m_particles) {
      ParticleState& p = *part.d;
      const double dth = dtheta + Normal(s_th) + p.heading_bias * ds;
      p.pose = Compose(p.pose, dx + Normal(s_xy), dy + Normal(s_xy), dth);
      p.heading_bias += Normal(walk);
      store.Append(p.path, p.pose);
    }
  }

  /// Seeds `job`'s beacon in particle `p` (index `particle`) from its odometry-frame hypotheses.
  void Seed(ParticleState& p, size_t particle, const RangeJob& job) {
    const int k =
        job.result.count == 2 ? static_cast<int>((particle + rng()) & 1u) : std::max(job.keep, 0);
    const BeaconHypothesis& h = job.result.hypotheses[job.result.count == 2 ? k : 0];
    // Odometry frame -> this particle's map frame: world_T_particle * odom_T_robot^-1.
    const double dth = p.pose.theta - job.odom.theta;
    const double c0 = std::cos(job.odom.theta), s0 = std::sin(job.odom.theta);
    double lx = c0 * (h.x - job.odom.x) + s0 * (h.y - job.odom.y);
    double ly = -s0 * (h.x - job.odom.x) + c0 * (h.y - job.odom.y);
    const double c = std::cos(p.pose.theta), s = std::sin(p.pose.theta);
    // A sampled calibration: the seed, trilaterated from the raw ranges, is moved along the ray
    // from the robot to the particle's calibrated range, and its sigma grows by half the move.
    double grow2 = 0.0;
    if (settings.calibration.enabled && settings.calibration.sampled && p.cal.scale > 0.0) {
      const double d = std::hypot(lx, ly);
      const double dc = (d - p.cal.bias_m) / p.cal.scale;
      if (d > 1e-6 && dc > 0.0) {
        lx *= dc / d;
        ly *= dc / d;
        grow2 = 0.25 * (dc - d) * (dc - d);
      }
    }
    Beacon b;
    b.x = p.pose.x + c * lx - s * ly;
    b.y = p.pose.y + s * lx + c * ly;
    const double cr = std::cos(dth), sr = std::sin(dth);
    // R S R^T
    const double a = cr * h.sxx - sr * h.sxy, bb = cr * h.sxy - sr * h.syy;
    const double d = sr * h.sxx + cr * h.sxy, e = sr * h.sxy + cr * h.syy;
    const double floor = SigmaFloor();
    const double floor2 = floor * floor + grow2;
    b.sxx = a * cr - bb * sr + floor2;
    b.sxy = a * sr + bb * cr;
    b.syy = d * sr + e * cr + floor2;
    b.hypothesis = static_cast<uint8_t>(k);
    store.Set(p.map, job.index, b, p.token);
  }

 private:
  void Update(const mrpt::obs::CObservationBeaconRanges& obs) {
    const CalibrationModel& cm = settings.calibration;
    double max_w = -std::numeric_limits<double>::infinity();
    // The common case, one range of a tracked beacon: fetch it from every particle at once.
    const bool batch = jobs.size() == 1 && !jobs[0].init;
    if (batch) {
      roots_.clear();
      for (const auto& part : m_particles) roots_.push_back(part.d->map);
      store.GetMany(roots_, jobs[0].index, priors_);
    }
    const bool estimate = settings.noise.estimate;
    // The sampled calibration's jitter (a kernel that keeps a static parameter from collapsing)
    // is set at the prior range noise; the calibration's posterior narrows with the noise, so the
    // jitter scales with the estimate.
    const double jitter = estimate ? model.sigma_m / settings.range.sigma_m : 1.0;
    if (estimate) {
      double hi = -std::numeric_limits<double>::infinity(), sum = 0.0;
      for (const auto& part : m_particles) hi = std::max(hi, part.log_w);
      w_.resize(m_particles.size());
      for (size_t i = 0; i < m_particles.size(); ++i) {
        w_[i] = std::isfinite(hi) ? std::exp(m_particles[i].log_w - hi) : 1.0;
        sum += w_[i];
      }
      for (double& w : w_) w /= sum;
      noise_e_.assign(jobs.size(), 0.0);
      noise_w_.assign(jobs.size(), 0.0);
    }
    for (size_t i = 0; i < m_particles.size(); ++i) {
      ParticleState& p = *m_particles[i].d;
      double log_w = 0.0;
      for (size_t j = 0; j < jobs.size(); ++j) {
        const RangeJob& job = jobs[j];
        const Beacon* prior = batch ? priors_[i] : nullptr;
        if (job.init) {
          prior = job.keep >= 0 ? store.Get(p.map, job.index) : nullptr;
          if (prior == nullptr || prior->hypothesis != job.keep) {
            Seed(p, i, job);
            continue;
          }
        } else if (!batch) {
          prior = store.Get(p.map, job.index);
        }
        if (prior == nullptr) continue;
        if (cm.enabled && cm.sampled) {  // jitter of the particle's own constant calibration
          p.cal.scale += Normal(cm.scale_walk_sigma * jitter);
          p.cal.bias_m += Normal(cm.bias_walk_sigma_m * jitter);
        } else if (cm.enabled) {  // process noise of the calibration between range updates
          p.cal.s_ss += cm.scale_walk_sigma * cm.scale_walk_sigma;
          p.cal.s_bb += cm.bias_walk_sigma_m * cm.bias_walk_sigma_m;
        }
        Beacon b = *prior;
        const RangeUpdate u =
            UpdateBeacon(b, p.pose, obs.sensedData[j].sensedDistance, model, p.cal);
        log_w += u.log_likelihood;
        if (estimate && std::isfinite(u.log_likelihood) && u.innovation_var > 0.0) {
          // The noise's share g of the innovation, weighted over the particles.
          const double g = model.sigma_m * model.sigma_m / u.innovation_var;
          noise_e_[j] += w_[i] * g * std::fabs(u.innovation_m);
          noise_w_[j] += w_[i] * g;
        }
        if (u.applied) {
          if (!settings.fixed_beacons) store.Set(p.map, job.index, b, p.token);
        } else {
          ++counters.outliers;
        }
      }
      m_particles[i].log_w += log_w;
      if (std::isfinite(m_particles[i].log_w)) max_w = std::max(max_w, m_particles[i].log_w);
    }
    if (estimate) {  // after all particles: the step's ranges all used the same sigma
      for (size_t j = 0; j < jobs.size(); ++j) {
        // Only ranges to beacons known better than the noise (mean share above 1/2) say much.
        if (noise_w_[j] > 0.5) noise.Add(noise_e_[j] / noise_w_[j]);
      }
      model.sigma_m = noise.sigma_m();
    }
    // Keep MRPT's normalisation finite: no NaN or -inf weight ever reaches it.
    if (!std::isfinite(max_w)) {
      for (auto& part : m_particles) part.log_w = 0.0;
      ++counters.weight_resets;
      return;
    }
    for (auto& part : m_particles) {
      if (!std::isfinite(part.log_w) || part.log_w < max_w - 700.0) part.log_w = max_w - 700.0;
    }
  }
};

struct BeaconSlam::Filter {
  mrpt::bayes::CParticleFilter pf;
};

BeaconSlam::BeaconSlam(const BeaconSlamSettings& settings) : settings_(settings) {
  std::string error;
  if (!settings_.IsValid(&error)) throw std::invalid_argument("BeaconSlam: " + error);
  settings_.init.dz_m = settings_.range.dz_m;
  settings_.init.sigma_m = settings_.range.sigma_m;
  particles_ = std::make_unique<Particles>(settings_, counters_);
  filter_ = std::make_unique<Filter>();
  mrpt::bayes::CParticleFilter& pf = filter_->pf;
  pf.setMinLoggingLevel(mrpt::system::LVL_ERROR);
  pf.m_options.PF_algorithm = mrpt::bayes::CParticleFilter::pfStandardProposal;
  pf.m_options.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
  pf.m_options.adaptiveSampleSize = false;
  pf.m_options.BETA = settings_.resample_beta;
  index_of_.assign(64, {0, 0});
  auto& ps = particles_->m_particles;
  ps.resize(static_cast<size_t>(settings_.particles));
  for (auto& part : ps) {
    part.d.reset(new ParticleState());
    part.log_w = 0.0;
    ParticleState& p = *part.d;
    p.token = particles_->store.NewToken();
    p.heading_bias = particles_->Normal(settings_.heading_bias.prior_sigma_rad_per_m);
    if (settings_.calibration.enabled && settings_.calibration.sampled) {
      p.cal.scale = 1.0 + particles_->Normal(settings_.calibration.scale_prior_sigma);
      p.cal.bias_m = particles_->Normal(settings_.calibration.bias_prior_sigma_m);
    } else if (settings_.calibration.enabled) {
      p.cal.s_ss =
          settings_.calibration.scale_prior_sigma * settings_.calibration.scale_prior_sigma;
      p.cal.s_bb =
          settings_.calibration.bias_prior_sigma_m * settings_.calibration.bias_prior_sigma_m;
    }
  }
  SetInitialPose(Pose2{}, 0);
}

BeaconSlam::~BeaconSlam() = default;

size_t BeaconSlam::ParticleCount() const { return particles_->m_particles.size(); }

void BeaconSlam::SetInitialPose(const Pose2& pose, int64_t utime) {
  if (!(std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.theta))) {
    throw std::invalid_argument("BeaconSlam::SetInitialPose: non-finite pose");
  }
  if (path_utime_.size() > 1) {
    throw std::logic_error("BeaconSlam::SetInitialPose: after odometry");
  }
  odom_ = pose;
  path_utime_.assign(1, utime);
  for (auto& part : particles_->m_particles) {
    part.d->pose = pose;
    part.d->path = PathRef{};
    particles_->store.Append(part.d->path, pose);
  }
}

namespace {
size_t HashSlot(int32_t id, size_t mask) {  // Fibonacci hashing
  return static_cast<size_t>(
             (static_cast<uint64_t>(static_cast<uint32_t>(id)) * 0x9E3779B97F4A7C15ull) >> 20) &
         mask;
}
}  // namespace

uint32_t BeaconSlam::IndexOf(int32_t id, bool create) {
  const size_t mask = index_of_.size() - 1;
  size_t slot = HashSlot(id, mask);
  for (; index_of_[slot].second != 0; slot = (slot + 1) & mask) {
    if (index_of_[slot].first == id) return index_of_[slot].second - 1;
  }
  if (!create) return UINT32_MAX;
  const auto index = static_cast<uint32_t>(tracks_.size());
  index_of_[slot] = {id, index + 1};
  tracks_.push_back(std::make_unique<Track>());
  tracks_.back()->id = id;
  if (2 * tracks_.size() > index_of_.size()) {  // keep the load at most 1/2
    std::vector<std::pair<int32_t, uint32_t>> old(2 * index_of_.size(), {0, 0});
    old.swap(index_of_);
    const size_t m = index_of_.size() - 1;
    for (const auto& e : old) {
      if (e.second == 0) continue;
      size_t k = HashSlot(e.first, m);
      while (index_of_[k].second != 0) k = (k + 1) & m;
      index_of_[k] = e;
    }
  }
  return index;
}

uint32_t BeaconSlam::Seeded(int32_t id, const BeaconHypothesis& b, const char* who) {
  if (!(std::isfinite(b.x) && std::isfinite(b.y) && b.sxx > 0 && b.syy > 0 &&
        b.sxx * b.syy > b.sxy * b.sxy)) {
    throw std::invalid_argument(std::string(who) + ": invalid mean or covariance");
  }
  const uint32_t index = IndexOf(id, true);
  Track& t = *tracks_[index];
  t.seeded = true;
  t.hypotheses = 1;
  t.samples.clear();
  return index;
}

void BeaconSlam::AddKnownBeacon(int32_t id, const BeaconHypothesis& b) {
  const uint32_t index = Seeded(id, b, "BeaconSlam::AddKnownBeacon");
  Beacon beacon;
  beacon.x = b.x, beacon.y = b.y, beacon.sxx = b.sxx, beacon.sxy = b.sxy, beacon.syy = b.syy;
  // The same beacon for all: written with a token no particle owns, so particles that shared a
  // map before share it after (a node of that token holds only what every particle holds).
  if (shared_token_ == 0) shared_token_ = particles_->store.NewToken();
  MapRoot before{}, after{};
  bool first = true;
  for (auto& part : particles_->m_particles) {
    MapRoot& m = part.d->map;
    if (!first && m.node == before.node && m.depth == before.depth) {
      m = after;
      continue;
    }
    first = false;
    before = m;
    particles_->store.Set(m, index, beacon, shared_token_);
    known_beacons_ = true;
    after = m;
  }
}

void BeaconSlam::SeedBeacon(int32_t id, const BeaconHypothesis& b) {
  const uint32_t index = Seeded(id, b, "BeaconSlam::SeedBeacon");
  RangeJob job;
  job.index = index;
  job.init = true;
  job.result.count = 1;
  job.result.hypotheses[0] = b;
  job.odom = odom_;
  for (size_t i = 0; i < particles_->m_particles.size(); ++i) {
    particles_->Seed(*particles_->m_particles[i].d, i, job);
  }
  ++counters_.beacons_initialised;
}

ReportedCovariance CheckReportedCovariance(const std::array<double, 9>& c) {
  ReportedCovariance r;
  for (double v : c) r.given = r.given || v != 0.0;
  if (!r.given) return r;
  for (double v : c) {
    if (!std::isfinite(v)) return r;
  }
  const double scale = std::max({std::fabs(c[0]), std::fabs(c[4]), std::fabs(c[8])});
  const double tol = 1e-9 * scale;
  for (size_t i = 0; i < 3; ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (std::fabs(c[3 * i + j] - c[3 * j + i]) > tol) return r;
    }
  }
  r.valid = SemiDefiniteCholesky(c, tol, &r.lower);
  if (!r.valid) r.lower.fill(0.0);
  return r;
}

bool BeaconSlam::Odometry(int64_t utime, double dx, double dy, double dtheta,
                          const std::array<double, 9>& covariance) {
  if (!(std::isfinite(dx) && std::isfinite(dy) && std::isfinite(dtheta))) {
    ++counters_.nonfinite_odometry;
    return false;
  }
  if (std::hypot(dx, dy) > settings_.motion.max_step_m ||
      std::fabs(dtheta) > settings_.motion.max_step_rad) {
    ++counters_.odometry_jump;
    return false;
  }
  ++counters_.odometry;
  odom_ = Compose(odom_, dx, dy, dtheta);
  const MotionNoise& m = settings_.motion;
  double s_xy = 0.0, s_th = 0.0;
  ModelSigmas(m, dx, dy, dtheta, &s_xy, &s_th);
  // The increment's noise: the reported covariance (plus the floor) when it is given, valid and
  // to be used; else the model's sigmas. Per step, the variances of x + y and of the heading.
  double var_xy2 = 2.0 * s_xy * s_xy, var_th = s_th * s_th;
  std::array<double, 9> lower{};
  bool reported = false;
  if (m.use_reported_covariance) {
    const ReportedCovariance r = CheckReportedCovariance(covariance);
    if (r.given && !r.valid) ++counters_.odometry_covariance_invalid;
    if (r.valid) {
      std::array<double, 9> c = covariance;
      lower = r.lower;
      const double f2 = m.reported_floor_scale * m.reported_floor_scale;
      if (f2 > 0.0) {
        // The floor adds to the diagonal only: still positive semi-definite.
        c[0] += f2 * s_xy * s_xy;
        c[4] += f2 * s_xy * s_xy;
        c[8] += f2 * s_th * s_th;
        std::array<double, 9> floored{};
        if (SemiDefiniteCholesky(c, 1e-9 * std::max({c[0], c[4], c[8]}), &floored)) {
          lower = floored;
        }
      }
      reported = true;
      ++counters_.odometry_covariance_used;
      var_xy2 = c[0] + c[4];
      var_th = c[8];
    }
  }
  {
    // How well the odometry alone knows this pose from the start, by the motion noise: the
    // weight of a beacon seeded here in the fit of the map to its seeds (Gauge()).
    const double ds = std::hypot(dx, dy);
    const double bias = settings_.heading_bias.prior_sigma_rad_per_m * distance_m_;
    odo_var_theta_ += var_th;
    odo_var_xy_ += var_xy2 + (odo_var_theta_ + bias * bias) * ds * ds;
    distance_m_ += ds;
  }
  path_utime_.push_back(utime);
  // A step with an action and no observation, without MRPT's CParticleFilter::executeOn: the
  // weights do not change, so its normalisation is a no-op (the last observation step left the
  // largest log weight at 0) and its ESS is the last one, which either triggered resampling then
  // (leaving equal weights) or was above the threshold; executeOn would resample nothing here.
  // What it would cost is two passes of exp over the weights for its statistics.
  particles_->jobs.clear();
  particles_->Predict(dx, dy, dtheta, reported ? &lower : nullptr);
  ++counters_.steps;
  if (particles_->store.CollectDue()) {
    particles_->store.Collect(particles_->Maps(), particles_->Paths());
  }
  return true;
}

int BeaconSlam::Ranges(int64_t utime, const std::vector<RangeReading>& ranges) {
  std::vector<RangeJob> jobs;
  // New beacons are fitted with the current noise estimate (chi-square, RMS gate, covariance).
  TrilaterationOptions init = settings_.init;
  init.sigma_m = particles_->model.sigma_m;
  auto obs = std::make_shared<mrpt::obs::CObservationBeaconRanges>();
  int used = 0;
  for (const RangeReading& r : ranges) {
    if (!std::isfinite(r.range_m)) {
      ++counters_.nonfinite_range;
      continue;
    }
    if (r.range_m < 0.0 || r.range_m > settings_.range.max_range_m) {
      ++counters_.bad_range;
      continue;
    }
    const uint32_t index = IndexOf(r.beacon_id, settings_.new_beacons);
    if (index == UINT32_MAX) {
      ++counters_.unknown_beacon;
      continue;
    }
    ++counters_.ranges;
    ++used;
    Track& t = *tracks_[index];
    ++t.ranges;
    RangeJob job;
    job.index = index;
    if (t.seeded && t.hypotheses == 2) {
      // Undecided mirror images: the particles' weights alone cannot be trusted to pick them
      // (k such beacons need 2^k particles to hold every combination, and a beacon out of range
      // while the weights select on others is fixed at random by resampling). The odometry-frame
      // samples keep gathering; once they decide, particles on the other image are re-seeded.
      t.samples.push_back(RangeSample{odom_.x, odom_.y, r.range_m});
      while (static_cast<int>(t.samples.size()) > settings_.init_max_samples) {
        t.samples.pop_front();
      }
      // Overriding the particles' choice needs a stronger decision than initialising: 4x the gap
      // (with 15 % NLOS ranges the plain gap can pick the wrong image: HeavyTailsSurvive...).
      TrilaterationOptions strict = init;
      strict.decide_chi2 *= 4.0;
      const TrilaterationResult d =
          Trilaterate(std::vector<RangeSample>(t.samples.begin(), t.samples.end()), strict);
      if (d.status == TrilaterationStatus::kUnique) {
        const BeaconHypothesis& h = d.hypotheses[0];
        const double d0 = std::hypot(h.x - t.mirrors[0].x, h.y - t.mirrors[0].y);
        const double d1 = std::hypot(h.x - t.mirrors[1].x, h.y - t.mirrors[1].y);
        job.init = true;
        job.keep = d1 < d0 ? 1 : 0;
        job.result = d;
        job.odom = odom_;
        t.hypotheses = 1;
        t.samples.clear();
        ++counters_.mirrors_decided;
      }
    } else if (!t.seeded) {
      t.samples.push_back(RangeSample{odom_.x, odom_.y, r.range_m});
      while (static_cast<int>(t.samples.size()) > settings_.init_max_samples) {
        t.samples.pop_front();
      }
      job.result = Trilaterate(std::vector<RangeSample>(t.samples.begin(), t.samples.end()), init);
      if (job.result.status != TrilaterationStatus::kUnique &&
          job.result.status != TrilaterationStatus::kAmbiguous) {
        continue;  // still gathering
      }
      // The fit's residuals are ranges too: RMS sigma sqrt(chi2 / (n - 2)), n - 2 of them.
      const int dof = static_cast<int>(t.samples.size()) - job.result.dropped - 2;
      if (dof > 0) {
        // As absolute values: the median of |eps| is 0.6745 sigma.
        particles_->AddNoise(0.6745 * init.sigma_m * std::sqrt(job.result.hypotheses[0].chi2 / dof),
                             dof);
        init.sigma_m = particles_->model.sigma_m;
      }
      job.init = true;
      job.odom = odom_;
      t.seeded = true;
      t.hypotheses = job.result.count;
      t.mirrors = job.result.hypotheses;
      t.seed_var = odo_var_xy_;
      t.seed_odom = odom_;
      if (t.hypotheses != 2) t.samples.clear();
      ++counters_.beacons_initialised;
    }
    mrpt::obs::CObservationBeaconRanges::TMeasurement m;
    m.beaconID = r.beacon_id;
    m.sensedDistance = static_cast<float>(r.range_m);
    obs->sensedData.push_back(m);
    jobs.push_back(std::move(job));
  }
  if (jobs.empty()) return used;
  obs->timestamp = mrpt::Clock::fromDouble(static_cast<double>(utime) * 1e-6);
  mrpt::obs::CSensoryFrame frame;
  frame.insert(obs);
  particles_->jobs = std::move(jobs);
  Step(nullptr, &frame);
  particles_->jobs.clear();
  return used;
}

void BeaconSlam::Step(const void* action, const void* observation) {
  mrpt::bayes::CParticleFilter::TParticleFilterStats stats;
  // MRPT draws the systematic offset from its global generator: seed it from ours, so a run
  // depends on the settings' seed only (steps without an observation never resample).
  if (observation != nullptr) {
    mrpt::random::getRandomGenerator().randomize(static_cast<uint32_t>(particles_->rng()));
  }
  filter_->pf.executeOn(*particles_, static_cast<const mrpt::obs::CActionCollection*>(action),
                        static_cast<const mrpt::obs::CSensoryFrame*>(observation), &stats);
  last_ess_ = stats.ESS_beforeResample;
  ++weights_epoch_;
  ++counters_.steps;
  if (particles_->store.CollectDue()) {
    particles_->store.Collect(particles_->Maps(), particles_->Paths());
  }
}

const BeaconSlam::WeightCache& BeaconSlam::CachedWeights() const {
  WeightCache& c = weight_cache_;
  if (c.epoch != weights_epoch_) {
    std::vector<double> log_w;
    log_w.reserve(particles_->m_particles.size());
    for (const auto& p : particles_->m_particles) log_w.push_back(p.log_w);
    mrpt::bayes::CParticleFilterCapable::log2linearWeights(log_w, c.w);
    c.best = particles_->Best();
    c.epoch = weights_epoch_;
  }
  return c;
}

std::vector<double> BeaconSlam::Weights() const { return CachedWeights().w; }

std::vector<BeaconEstimate> BeaconSlam::Map() const {
  const auto& ps = particles_->m_particles;
  const WeightCache& cache = CachedWeights();
  const size_t best = cache.best;
  const std::vector<double>& w = cache.w;
  const Pose2 gauge = Gauge();
  std::vector<BeaconEstimate> out;
  for (size_t index = 0; index < tracks_.size(); ++index) {
    const Track& t = *tracks_[index];
    BeaconEstimate e;
    e.id = t.id;
    e.ranges = t.ranges;
    const Beacon* b = particles_->store.Get(ps[best].d->map, static_cast<uint32_t>(index));
    if (b != nullptr) {
      // In the odometry-anchored frame: T b, T S T^T.
      const Pose2 m = Apply(gauge, Pose2{b->x, b->y, 0.0});
      const double c = std::cos(gauge.theta), s = std::sin(gauge.theta);
      const double a = c * b->sxx - s * b->sxy, bb = c * b->sxy - s * b->syy;
      const double d = s * b->sxx + c * b->sxy, f = s * b->sxy + c * b->syy;
      e.x = m.x, e.y = m.y;
      e.sxx = a * c - bb * s, e.sxy = a * s + bb * c, e.syy = d * s + f * c;
      if (t.hypotheses == 2) {
        for (size_t i = 0; i < ps.size(); ++i) {
          const Beacon* o = particles_->store.Get(ps[i].d->map, static_cast<uint32_t>(index));
          if (o != nullptr && o->hypothesis != b->hypothesis) e.minority_share += w[i];
        }
      }
      const double tr = e.sxx + e.syy, det = e.sxx * e.syy - e.sxy * e.sxy;
      const double sigma_max = std::sqrt(0.5 * tr + std::sqrt(std::max(0.25 * tr * tr - det, 0.0)));
      if (e.minority_share >= settings_.ambiguous_share) {
        e.state = BeaconState::kAmbiguous;
      } else if (sigma_max <= settings_.converged_sigma_m) {
        e.state = BeaconState::kConverged;
      } else {
        e.state = BeaconState::kTracking;
      }
    }
    out.push_back(e);
  }
  std::sort(out.begin(), out.end(),
            [](const BeaconEstimate& a, const BeaconEstimate& b) { return a.id < b.id; });
  return out;
}

Pose2 BeaconSlam::Gauge() const {
  gauge_ = Pose2{};
  if (!settings_.anchor_to_odometry || known_beacons_) return gauge_;
  const ParticleState& best = *particles_->m_particles[CachedWeights().best].d;
  const MapRoot& map = best.map;
  const double r2 = particles_->model.sigma_m * particles_->model.sigma_m;
  std::array<double, 7> g{};
  int n = 0;
  for (size_t index = 0; index < tracks_.size(); ++index) {
    const Track& t = *tracks_[index];
    if (t.seed_var < 0.0) continue;
    const Beacon* b = particles_->store.Get(map, static_cast<uint32_t>(index));
    if (b == nullptr) continue;
    const BeaconHypothesis& h = t.mirrors[b->hypothesis < 2 ? b->hypothesis : 0];
    const double w = 1.0 / (0.5 * (h.sxx + h.syy) + t.seed_var + r2);
    // The seed was fitted to the raw ranges: moved along the ray from the robot to the range the
    // particle's calibration gives, as Seed() does.
    double ox = h.x, oy = h.y;
    const double rx = h.x - t.seed_odom.x, ry = h.y - t.seed_odom.y, d = std::hypot(rx, ry);
    if (settings_.calibration.enabled && best.cal.scale > 0.0 && d > 1e-6) {
      const double dc = (d - best.cal.bias_m) / best.cal.scale;
      if (dc > 0.0) ox = t.seed_odom.x + rx * dc / d, oy = t.seed_odom.y + ry * dc / d;
    }
    const double x = b->x, y = b->y;
    g[0] += w, g[1] += w * x, g[2] += w * y, g[3] += w * ox, g[4] += w * oy;
    g[5] += w * (x * ox + y * oy), g[6] += w * (x * oy - y * ox);
    ++n;
  }
  if (n >= 2) gauge_ = FitGauge(g);
  return gauge_;
}

std::vector<Pose2> BeaconSlam::BestPath() const {
  std::vector<Pose2> path =
      particles_->store.Poses(particles_->m_particles[CachedWeights().best].d->path);
  const Pose2 gauge = Gauge();
  for (Pose2& p : path) p = Apply(gauge, p);
  return path;
}

Pose2 BeaconSlam::BestPose() const {
  return Apply(gauge_, particles_->m_particles[CachedWeights().best].d->pose);
}

std::array<double, 9> BeaconSlam::PoseCovariance() const {
  const Pose2 best = particles_->m_particles[CachedWeights().best].d->pose;
  const std::vector<double>& w = CachedWeights().w;
  std::array<double, 9> c{};
  for (size_t i = 0; i < w.size(); ++i) {
    const Pose2& p = particles_->m_particles[i].d->pose;
    const double d[3] = {p.x - best.x, p.y - best.y,
                         std::remainder(p.theta - best.theta, 2.0 * M_PI)};
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) c[3 * r + k] += w[i] * d[r] * d[k];
    }
  }
  // In the frame of BestPose(): rotate the x-y rows and columns by the gauge.
  const double th = gauge_.theta, cs = std::cos(th), sn = std::sin(th);
  const double rot[9] = {cs, -sn, 0.0, sn, cs, 0.0, 0.0, 0.0, 1.0};
  std::array<double, 9> t{}, out{};
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < 3; ++j) t[3 * r + k] += rot[3 * r + j] * c[3 * j + k];
    }
  }
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < 3; ++j) out[3 * r + k] += t[3 * r + j] * rot[3 * k + j];
    }
  }
  return out;
}

RangeCalibration BeaconSlam::MeanCalibration() const {
  const std::vector<double>& w = CachedWeights().w;
  RangeCalibration c{0.0, 0.0};
  for (size_t i = 0; i < w.size(); ++i) {
    c.scale += w[i] * particles_->m_particles[i].d->cal.scale;
    c.bias_m += w[i] * particles_->m_particles[i].d->cal.bias_m;
  }
  return c;
}

double BeaconSlam::RangeSigma() const { return particles_->model.sigma_m; }

double BeaconSlam::MeanHeadingBias() const {
  const std::vector<double>& w = CachedWeights().w;
  double b = 0.0;
  for (size_t i = 0; i < w.size(); ++i) b += w[i] * particles_->m_particles[i].d->heading_bias;
  return b;
}

Store::Counts BeaconSlam::SharedNodes() const {
  return particles_->store.Reachable(particles_->Maps(), particles_->Paths());
}

Store::Counts BeaconSlam::AllocatedNodes() const { return particles_->store.Allocated(); }

}  // namespace civnav::beacons
