// Truck validations (truck_validation.h).
#include "berm_sim/study/truck_validation.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace berm_sim {
namespace {

constexpr double kG = 9.81;

TruckScene makeScene(const std::string& config_file, const std::string& state, double h, int threads) {
  TruckSceneOptions so;
  so.config_file = config_file;
  so.truck.load_state = state;
  so.world = truckWorldSettings();
  so.world.h = h;
  so.world.threads = threads;
  return makeTruckScene(so);
}

double maxBodySpeed(const World& w, const Truck& t) {
  double v = 0.0;
  for (std::uint32_t b : t.bodies()) {
    if (!w.body(b).shaft) v = std::max(v, w.body(b).v.norm());
  }
  return v;
}

}  // namespace

double fitLine(const std::vector<double>& x, const std::vector<double>& y, double* intercept, double* r2) {
  const std::size_t n = x.size();
  if (n < 2 || y.size() != n) throw std::invalid_argument("fitLine: need two or more (x, y) pairs");
  double sx = 0, sy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sx += x[i];
    sy += y[i];
  }
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  const double b = sxy / sxx, a = my - b * mx;
  if (intercept) *intercept = a;
  if (r2) {
    double ss_res = 0;
    for (std::size_t i = 0; i < n; ++i) ss_res += (y[i] - a - b * x[i]) * (y[i] - a - b * x[i]);
    *r2 = syy > 0 ? 1.0 - ss_res / syy : 1.0;
  }
  return b;
}

std::vector<AxleLoads> runTruckStatic(const TruckStaticOptions& o, const std::vector<std::string>& states) {
  std::vector<AxleLoads> out;
  for (const std::string& state : states) {
    TruckScene sc = makeScene(o.config_file, state, o.h, o.threads);
    World& w = *sc.world;
    const int settle = static_cast<int>(std::lround(o.settle_s / o.h));
    const int avg = std::max(1, static_cast<int>(std::lround(o.average_s / o.h)));
    for (int i = 0; i < settle; ++i) w.step();
    double front = 0, rear = 0;
    for (int i = 0; i < avg; ++i) {
      w.step();
      front += tyreGroundForce(w, sc.truck.frontTyres());
      rear += tyreGroundForce(w, sc.truck.rearTyres());
    }
    AxleLoads a;
    a.state = state;
    a.front_kN = front / avg / 1e3;
    a.rear_kN = rear / avg / 1e3;
    a.total_kN = a.front_kN + a.rear_kN;
    a.front_pct = 100.0 * a.front_kN / a.total_kN;
    a.weight_kN = sc.truck.totalMass() * kG / 1e3;
    // model.md Table 5.
    if (state == "empty") {
      a.table_front_kN = 1188;
      a.table_rear_kN = 1461;
    } else if (state == "loaded") {
      a.table_front_kN = 2123;
      a.table_rear_kN = 4056;
    }
    a.max_speed_m_s = maxBodySpeed(w, sc.truck);
    out.push_back(a);
  }
  return out;
}

namespace {

/// Settles the truck at rest, releases it at `v_release` and runs the
/// transient; returns the scene ready for the fit window.
TruckScene releasedTruck(const CoastDownOptions& o, double v_release) {
  TruckScene sc = makeScene(o.config_file, o.state, o.h, o.threads);
  World& w = *sc.world;
  const int settle = static_cast<int>(std::lround(o.settle_s / o.h));
  for (int i = 0; i < settle; ++i) w.step();
  // Released at the speed with the wheels rolling, the tyres first take up
  // their rolling deflection (a fore-aft oscillation of the chassis on the
  // tyres' radial compliance, about 0.4 s period); the fit window starts
  // once it has died out.
  sc.truck.setSpeed(w, v_release);
  const int transient = static_cast<int>(std::lround(o.transient_s / o.h));
  for (int i = 0; i < transient; ++i) w.step();
  return sc;
}

}  // namespace

CoastDownResult runCoastDown(const CoastDownOptions& o) {
  // The release transient costs some speed: a first run measures it, so that
  // the fit window of the second run starts at the requested speed.
  const double v_target = o.speed_kmh / 3.6;
  double v_release = v_target;
  if (o.transient_s > 0.0) {
    TruckScene probe = releasedTruck(o, v_target);
    const double v_after = probe.truck.forwardSpeed(*probe.world);
    if (v_after > 0.5 * v_target) v_release = v_target * v_target / v_after;
  }
  TruckScene sc = releasedTruck(o, v_release);
  World& w = *sc.world;
  const Truck& t = sc.truck;

  CoastDownResult r;
  r.state = o.state;
  r.release_speed_m_s = v_release;
  r.initial_speed_m_s = t.forwardSpeed(w);
  const Body& c0 = w.body(t.chassis());
  const Vec3 x0 = c0.pose.pos;
  const Vec3 heading0 = c0.pose.rot * Vec3::UnitX();
  const int steps = static_cast<int>(std::lround(o.duration_s / o.h));
  const int every = std::max(1, static_cast<int>(std::lround(0.1 / o.h)));
  for (int i = 0; i <= steps; ++i) {
    if (i % every == 0) {
      r.t.push_back(i * o.h);
      r.v.push_back(t.forwardSpeed(w));
      const Vec3 heading = w.body(t.chassis()).pose.rot * Vec3::UnitX();
      const double turn = std::atan2(heading0.cross(heading).z(), heading0.dot(heading)) * 180.0 / M_PI;
      r.max_heading_change_deg = std::max(r.max_heading_change_deg, std::abs(turn));
    }
    if (i < steps) w.step();
  }
  r.duration_s = o.duration_s;
  r.final_speed_m_s = r.v.back();
  double a0 = 0;
  const double slope = fitLine(r.t, r.v, &a0, &r.r2);
  r.deceleration_m_s2 = -slope;
  r.rolling_resistance_pct = 100.0 * r.deceleration_m_s2 / kG;
  r.distance_m = (w.body(t.chassis()).pose.pos - x0).dot(heading0);
  return r;
}

}  // namespace berm_sim

// ------------------------------------------------------------------------
// Drop test and straight-line run (truck_validation.h).

namespace berm_sim {
namespace {

/// Zero crossings of y(t) for t >= t0, with hysteresis: a crossing counts
/// once the signal has gone beyond the threshold on the other side; its time
/// is that of the last sign change before (linear interpolation). `peaks`
/// gets the largest |y| of each half cycle between counted crossings
/// (peaks[k] lies between times[k] and times[k + 1]).
void zeroCrossings(const std::vector<double>& t, const std::vector<double>& y, double t0, double threshold,
                   std::vector<double>& times, std::vector<double>& peaks) {
  times.clear();
  peaks.clear();
  int side = 0;
  double last_change = -1.0, peak = 0.0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i - 1] < t0) continue;
    if ((y[i - 1] < 0.0) != (y[i] < 0.0)) {
      const double s = y[i - 1] / (y[i - 1] - y[i]);
      last_change = t[i - 1] + s * (t[i] - t[i - 1]);
    }
    const int now = y[i] > threshold ? 1 : (y[i] < -threshold ? -1 : 0);
    if (now != 0 && now != side) {
      if (side != 0 && last_change >= t0) {
        if (!times.empty()) peaks.push_back(peak);
        times.push_back(last_change);
      }
      side = now;
      peak = 0.0;
    }
    peak = std::max(peak, std::abs(y[i]));
  }
}

/// Frequency [Hz] from crossing times (half periods, least squares); 0 with
/// fewer than three crossings.
double crossingFrequency(const std::vector<double>& times) {
  if (times.size() < 3) return 0.0;
  std::vector<double> k(times.size());
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<double>(i);
  const double half_period = fitLine(k, times, nullptr, nullptr);
  return half_period > 0.0 ? 0.5 / half_period : 0.0;
}

/// Frequency of y(t) after t0 by zero crossings, with the threshold a
/// fraction of the largest |y| after t0.
double signalFrequency(const std::vector<double>& t, const std::vector<double>& y, double t0, double fraction,
                       int* crossings = nullptr, std::vector<double>* peaks = nullptr) {
  double ymax = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0) ymax = std::max(ymax, std::abs(y[i]));
  std::vector<double> times, pk;
  zeroCrossings(t, y, t0, fraction * ymax, times, pk);
  if (crossings) *crossings = static_cast<int>(times.size());
  if (peaks) *peaks = pk;
  return crossingFrequency(times);
}

Vec3 bodiesCom(const World& w, const std::vector<std::uint32_t>& bodies, double* mass) {
  double m = 0.0;
  Vec3 c = Vec3::Zero();
  for (std::uint32_t b : bodies) {
    m += w.body(b).mass;
    c += w.body(b).mass * w.body(b).pose.pos;
  }
  if (mass) *mass = m;
  return c / m;
}

/// Pitch of the chassis: right-hand rotation about the world y axis of its
/// x axis (nose down > 0).
double chassisPitch(const World& w, const Truck& t) {
  const Vec3 x = w.body(t.chassis()).pose.rot * Vec3::UnitX();
  return std::atan2(-x.z(), x.x());
}

/// Vertical velocity of the centre of mass of `bodies`.
double bodiesComVz(const World& w, const std::vector<std::uint32_t>& bodies) {
  double m = 0.0, p = 0.0;
  for (std::uint32_t b : bodies) {
    m += w.body(b).mass;
    p += w.body(b).mass * w.body(b).v.z();
  }
  return p / m;
}

/// The truck's sprung mass (chassis and dump body) and its tyres by name.
const std::vector<std::string> kBounceTyres = {"front_left",      "front_right",      "rear_left_outer",
                                               "rear_left_inner", "rear_right_inner", "rear_right_outer"};

/// Settles the truck; the rest height of the sprung centre of mass and the
/// chassis pitch are averaged over the last 0.5 s.
void settleAtRest(World& w, const Truck& tr, const std::vector<std::uint32_t>& sprung, const BounceOptions& o,
                  double& z_rest, double& pitch_rest) {
  const int settle = static_cast<int>(std::lround(o.settle_s / o.h));
  const int avg = std::min(settle, std::max(1, static_cast<int>(std::lround(0.5 / o.h))));
  z_rest = 0.0;
  pitch_rest = 0.0;
  for (int i = 0; i < settle; ++i) {
    w.step();
    if (i >= settle - avg) {
      z_rest += bodiesCom(w, sprung, nullptr).z() / avg;
      pitch_rest += chassisPitch(w, tr) / avg;
    }
  }
}

/// The suspension as the analytic references see it, from the world as
/// built and settled: the sprung mass m, its pitch inertia I, the strut arms
/// a (front) and b (rear) about its centre of mass, the strut and tyre
/// elements, and the axle rates (struts in series with their tyres).
struct SuspensionModel {
  Elasticity sf, sr, tf, trr;  // front strut, rear strut, front tyre, rear tyre (radial)
  double kF = 0.0, kR = 0.0;   // axle totals [N/m]
  double m = 0.0, I = 0.0, a = 0.0, b = 0.0;
};

/// The sprung mass and inertia, arms and rates (in r too) and the 1-DoF
/// heave and pitch frequencies.
SuspensionModel suspensionModel(const World& w, const Truck& tr, const std::vector<std::uint32_t>& sprung,
                                BounceResult& r) {
  const Vec3 com = bodiesCom(w, sprung, &r.sprung_mass_kg);
  const Body& chassis = w.body(tr.chassis());
  const Vec3 xc = chassis.pose.rot * Vec3::UnitX();
  Mat3 inertia = Mat3::Zero();
  for (std::uint32_t b : sprung) {
    const Body& bd = w.body(b);
    const Mat3 rot = bd.pose.rot.toRotationMatrix();
    const Vec3 d = bd.pose.pos - com;
    inertia += rot * bd.inertia * rot.transpose() + bd.mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  r.pitch_inertia_kgm2 = inertia(1, 1);
  auto anchorArm = [&](const std::string& joint) {
    const Joint& j = w.joints()[tr.joint(joint)];
    return (w.body(j.body_a).pose.apply(j.frame_a.pos) - com).dot(xc);
  };
  r.front_arm_m = 0.5 * (anchorArm("front_suspension_left") + anchorArm("front_suspension_right"));
  r.rear_arm_m = -0.5 * (anchorArm("rear_suspension_left") + anchorArm("rear_suspension_right"));
  SuspensionModel s;
  s.sf = w.joints()[tr.joint("front_suspension_left/spring")].spring;
  s.sr = w.joints()[tr.joint("rear_suspension_left/spring")].spring;
  s.tf = w.joints()[tr.joint("tyre_mount_front_left")].elasticity[2];  // radial, vertical at rest
  s.trr = w.joints()[tr.joint("tyre_mount_rear_left_outer")].elasticity[2];
  r.k_front_corner = s.sf.stiffness * s.tf.stiffness / (s.sf.stiffness + s.tf.stiffness);
  r.k_rear_side = s.sr.stiffness * 2.0 * s.trr.stiffness / (s.sr.stiffness + 2.0 * s.trr.stiffness);
  s.kF = 2.0 * r.k_front_corner;
  s.kR = 2.0 * r.k_rear_side;
  r.k_total = s.kF + s.kR;
  s.m = r.sprung_mass_kg;
  s.I = r.pitch_inertia_kgm2;
  s.a = r.front_arm_m;
  s.b = r.rear_arm_m;
  r.f_heave_1dof_hz = std::sqrt(r.k_total / s.m) / (2.0 * M_PI);
  r.f_pitch_1dof_hz = std::sqrt((s.kF * s.a * s.a + s.kR * s.b * s.b) / s.I) / (2.0 * M_PI);
  return s;
}

/// 2-DoF heave z (sprung COM, up) and pitch theta (about +y, nose down):
/// front springs compress with z - a theta, rear ones with z + b theta.
/// Returns the M-normalised mode shapes (columns, ascending frequency).
Eigen::Matrix2d heavePitchModes(const SuspensionModel& s, BounceResult& r) {
  const double kF = s.kF, kR = s.kR, m = s.m, I = s.I, a = s.a, b = s.b;
  Eigen::Matrix2d K2, M2;
  K2 << kF + kR, -(kF * a - kR * b), -(kF * a - kR * b), kF * a * a + kR * b * b;
  M2 << m, 0.0, 0.0, I;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d> es2(K2, M2);  // M-normalised, ascending
  const Eigen::Matrix2d phi = es2.eigenvectors();
  double share_sum = 0.0;
  for (int k = 0; k < 2; ++k) {
    r.f_mode_hz[k] = std::sqrt(es2.eigenvalues()[k]) / (2.0 * M_PI);
    // Released with a uniform vertical speed v0: mode k's heave amplitude is
    // phi_zk (phi_k^T M e_z) v0 / omega_k = m phi_zk^2 v0 / omega_k.
    r.mode_heave_share[k] = m * phi(0, k) * phi(0, k) / std::sqrt(es2.eigenvalues()[k]);
    share_sum += r.mode_heave_share[k];
  }
  for (double& sh : r.mode_heave_share) sh /= share_sum;
  r.heave_mode = r.mode_heave_share[1] > r.mode_heave_share[0] ? 1 : 0;
  r.f_heave_2dof_hz = r.f_mode_hz[r.heave_mode];
  return phi;
}

/// The 4-DoF model's matrices: heave, pitch, and the masses between strut and
/// tyre spring (front: kingpin + hub per side; rear: bogie + four hubs); the
/// tyres rest on the terrain.
struct FourDofModel {
  Eigen::Matrix4d K = Eigen::Matrix4d::Zero(), C = Eigen::Matrix4d::Zero(), M = Eigen::Matrix4d::Zero();
};

FourDofModel fourDofModel(const World& w, const Truck& tr, const SuspensionModel& s) {
  double muf = 0.0, mur = w.body(tr.body("rear_bogie")).mass;
  for (const char* side : {"left", "right"}) {
    muf += w.body(tr.body(std::string("kingpin_") + side)).mass + w.body(tr.body(std::string("hub_front_") + side)).mass;
  }
  for (const std::string& ty : kBounceTyres) {
    if (ty.rfind("rear", 0) == 0) mur += w.body(tr.body("hub_" + ty)).mass;
  }
  FourDofModel f;
  f.M.diagonal() << s.m, s.I, muf, mur;
  auto element = [&f](const Elasticity& e, double n, const Eigen::Vector4d& d) {
    f.K += n * e.stiffness * d * d.transpose();
    f.C += n * e.damping * d * d.transpose();
  };
  element(s.sf, 2.0, Eigen::Vector4d(1.0, -s.a, -1.0, 0.0));  // front struts
  element(s.tf, 2.0, Eigen::Vector4d(0.0, 0.0, 1.0, 0.0));    // front tyres
  element(s.sr, 2.0, Eigen::Vector4d(1.0, s.b, 0.0, -1.0));   // rear struts
  element(s.trr, 4.0, Eigen::Vector4d(0.0, 0.0, 0.0, 1.0));   // rear tyres
  return f;
}

/// The heave-dominated one of the 4-DoF model's two low modes (the same
/// criterion as heavePitchModes'), undamped.
void fourDofHeave(const FourDofModel& f, double m, BounceResult& r) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix4d> es4(f.K, f.M);
  double best = -1.0;
  for (int k = 0; k < 2; ++k) {
    const double sh = m * std::pow(es4.eigenvectors()(0, k), 2) / std::sqrt(es4.eigenvalues()[k]);
    if (sh > best) {
      best = sh;
      r.f_heave_4dof_hz = std::sqrt(es4.eigenvalues()[k]) / (2.0 * M_PI);
    }
  }
}

/// Damped: x' = A x with A = [0 1; -M^-1 K  -M^-1 C]; the damped heave mode
/// is the eigenvalue whose frequency lies nearest the undamped one.
void fourDofDampedHeave(const FourDofModel& f, BounceResult& r) {
  Eigen::Matrix<double, 8, 8> A = Eigen::Matrix<double, 8, 8>::Zero();
  const Eigen::Matrix4d Minv = f.M.inverse();
  A.topRightCorner<4, 4>() = Eigen::Matrix4d::Identity();
  A.bottomLeftCorner<4, 4>() = -Minv * f.K;
  A.bottomRightCorner<4, 4>() = -Minv * f.C;
  Eigen::EigenSolver<Eigen::Matrix<double, 8, 8>> esd(A);
  const double w_heave = 2.0 * M_PI * r.f_heave_4dof_hz;
  double nearest = kInfinity;
  for (int k = 0; k < 8; ++k) {
    const std::complex<double> lam = esd.eigenvalues()[k];
    if (lam.imag() <= 0.0 || std::abs(lam.imag() - w_heave) >= nearest) continue;
    nearest = std::abs(lam.imag() - w_heave);
    r.f_heave_4dof_damped_hz = lam.imag() / (2.0 * M_PI);
    r.damping_ratio_estimate = -lam.real() / std::abs(lam);
  }
}

/// Lifts the truck rigidly by `height` (the shafts have no position) and
/// stops every body.
void liftAtRest(World& w, const Truck& tr, double height) {
  for (std::uint32_t b : tr.bodies()) {
    Body& bd = w.body(b);
    if (!bd.shaft) bd.pose.pos.z() += height;
    bd.v = Vec3::Zero();
    bd.w = Vec3::Zero();
  }
}

/// Releases the lifted truck and records every step: the sprung COM height
/// and chassis pitch against their rest (in r), the landing, the airborne
/// window, the largest drop and rebound, and the final height. Returns the
/// chassis COM height against its rest, per step.
std::vector<double> recordDrop(World& w, const Truck& tr, const std::vector<std::uint32_t>& sprung,
                               const BounceOptions& o, double z_rest, double pitch_rest, BounceResult& r) {
  std::vector<std::uint32_t> tyre_bodies;
  for (const std::string& ty : kBounceTyres) tyre_bodies.push_back(tr.body("tyre_" + ty));
  const int steps = static_cast<int>(std::lround(o.record_s / o.h));
  std::vector<double> zc;  // chassis COM height - its rest
  const double zc_rest = w.body(tr.chassis()).pose.pos.z() - o.drop_height;
  if (o.impact_velocity >= 0.0) w.settings().impact_velocity = o.impact_velocity;
  bool touched = false;
  int first_contact = -1;
  std::vector<double> vz;  // sprung COM vertical speed
  for (int i = 0; i < steps; ++i) {
    const double vz_before = bodiesComVz(w, sprung);
    w.step();
    const double t = (i + 1) * o.h;
    vz.push_back(bodiesComVz(w, sprung));
    r.t.push_back(t);
    r.z.push_back(bodiesCom(w, sprung, nullptr).z() - z_rest);
    r.pitch.push_back(chassisPitch(w, tr) - pitch_rest);
    zc.push_back(w.body(tr.chassis()).pose.pos.z() - zc_rest);
    bool all_down = true;
    for (std::uint32_t ty : tyre_bodies) {
      if (tyreGroundForce(w, {ty}) <= 0.0) all_down = false;
    }
    bool any_down = false;
    for (std::uint32_t ty : tyre_bodies) {
      if (tyreGroundForce(w, {ty}) > 0.0) any_down = true;
    }
    // Impact-stage impulses do not show in the contact forces: count those too.
    if ((any_down || w.stats().impacts > 0) && first_contact < 0) {
      first_contact = i;
      r.first_contact_s = t;
      r.landing_speed_before_m_s = vz_before;
    }
    if (!all_down) r.airborne_until_s = t;
    if (all_down) touched = true;
    r.max_drop_m = std::max(r.max_drop_m, -r.z.back());
    if (touched) r.max_rebound_m = std::max(r.max_rebound_m, r.z.back());
  }
  if (first_contact >= 0) {
    const int after = first_contact + static_cast<int>(std::lround(0.01 / o.h));
    if (after < steps) r.landing_speed_after_m_s = vz[after];
  }
  const int last = std::min(steps, std::max(1, static_cast<int>(std::lround(0.5 / o.h))));
  for (int i = steps - last; i < steps; ++i) r.final_height_m += (r.z[i] + z_rest) / last;
  return zc;
}

/// Frequencies in the linear window (every tyre on the ground): zero
/// crossings of the sprung and the chassis COM heights and of the 2-DoF
/// modal coordinates q = phi^T M x; the damping ratio from the log
/// decrement of the peaks.
void measureFrequencies(const std::vector<double>& zc, const Eigen::Matrix2d& phi, const SuspensionModel& s,
                        BounceResult& r) {
  const double t0 = r.airborne_until_s;
  std::vector<double> peaks;
  r.f_measured_hz = signalFrequency(r.t, r.z, t0, 0.01, &r.crossings, &peaks);
  r.f_measured_chassis_hz = signalFrequency(r.t, zc, t0, 0.01);
  if (peaks.size() >= 3) {
    std::vector<double> k(peaks.size()), lp(peaks.size());
    for (std::size_t i = 0; i < peaks.size(); ++i) {
      k[i] = static_cast<double>(i);
      lp[i] = std::log(peaks[i]);
    }
    const double delta = -2.0 * fitLine(k, lp, nullptr, nullptr);  // log decrement per cycle
    r.damping_ratio_measured = delta / std::sqrt(4.0 * M_PI * M_PI + delta * delta);
  }
  for (int mode = 0; mode < 2; ++mode) {
    std::vector<double> q(r.t.size());
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = phi(0, mode) * s.m * r.z[i] + phi(1, mode) * s.I * r.pitch[i];
    r.f_measured_modal_hz[mode] = signalFrequency(r.t, q, t0, 0.01);
  }
}

}  // namespace

BounceResult runBounceTest(const BounceOptions& o) {
  TruckScene sc = makeScene(o.config_file, o.state, o.h, o.threads);
  World& w = *sc.world;
  const Truck& tr = sc.truck;
  BounceResult r;
  r.state = o.state;
  const std::vector<std::uint32_t> sprung = {tr.body("chassis"), tr.body("dump_body")};

  double z_rest = 0.0, pitch_rest = 0.0;
  settleAtRest(w, tr, sprung, o, z_rest, pitch_rest);
  r.rest_height_m = z_rest;

  // Analytic references.
  const SuspensionModel s = suspensionModel(w, tr, sprung, r);
  const Eigen::Matrix2d phi = heavePitchModes(s, r);
  const FourDofModel four = fourDofModel(w, tr, s);
  fourDofHeave(four, s.m, r);
  fourDofDampedHeave(four, r);

  // Lift rigidly, release at rest, and measure.
  liftAtRest(w, tr, o.drop_height);
  const std::vector<double> zc = recordDrop(w, tr, sprung, o, z_rest, pitch_rest, r);
  measureFrequencies(zc, phi, s, r);
  return r;
}

JointViolation jointViolation(const World& w, const Joint& j) {
  JointViolation v;
  if (!j.enabled) return v;
  const Body& a = w.body(j.body_a);
  const Body& b = w.body(j.body_b);
  const Vec3 pa = a.pose.apply(j.frame_a.pos), pb = b.pose.apply(j.frame_b.pos);
  const Quat qa = a.pose.rot * j.frame_a.rot, qb = b.pose.rot * j.frame_b.rot;
  auto relativeAngle = [&]() {  // 2 atan2(|vec|, |w|): accurate for small angles too
    const Quat q = (qa.conjugate() * qb).normalized();
    return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
  };
  switch (j.type) {
    case JointType::Lock:
      v.applicable = true;
      v.position_m = (pb - pa).norm();
      v.angle_rad = relativeAngle();
      break;
    case JointType::Hinge: {
      v.applicable = true;
      v.position_m = (pb - pa).norm();
      const Vec3 za = qa * Vec3::UnitZ(), zb = qb * Vec3::UnitZ();
      v.angle_rad = std::atan2(za.cross(zb).norm(), za.dot(zb));
      break;
    }
    case JointType::Prismatic: {
      v.applicable = true;
      const Vec3 za = qa * Vec3::UnitZ(), d = pb - pa;
      v.position_m = (d - d.dot(za) * za).norm();
      v.angle_rad = relativeAngle();
      break;
    }
    default:
      break;
  }
  return v;
}

StraightLineResult runStraightLine(const StraightLineOptions& o) {
  TruckScene sc = makeScene(o.config_file, o.state, o.h, o.threads);
  World& w = *sc.world;
  const Truck& tr = sc.truck;
  const int settle = static_cast<int>(std::lround(o.settle_s / o.h));
  for (int i = 0; i < settle; ++i) w.step();
  tr.setSpeed(w, o.speed_kmh / 3.6);

  StraightLineResult r;
  r.state = o.state;
  r.initial_speed_m_s = tr.forwardSpeed(w);
  for (const std::string& link : tr.links()) {
    if (link.rfind("tyre_", 0) != 0) continue;
    const Body& ty = w.body(tr.body(link));
    double radius = 0.0;
    for (std::uint32_t s : ty.shapes) {
      if (w.shapes()[s].type == ShapeType::Cylinder) radius = std::max(radius, w.shapes()[s].radius);
    }
    const Vec3 bottom = ty.pose.pos - radius * Vec3::UnitZ();
    r.release_tyre_slip_m_s = std::max(r.release_tyre_slip_m_s, ty.pointVelocity(bottom).norm());
  }
  const Body& c0 = w.body(tr.chassis());
  const Vec3 x0 = c0.pose.pos;
  Vec3 heading0 = c0.pose.rot * Vec3::UnitX();
  heading0.z() = 0.0;
  heading0.normalize();
  const Vec3 lateral0 = Vec3::UnitZ().cross(heading0);
  const double roll0 = std::asin((c0.pose.rot * Vec3::UnitY()).z());

  // Joints with ideal position rows and engaged velocity couplings.
  std::vector<std::pair<std::string, std::uint32_t>> holonomic, couplings;
  for (const auto& jn : tr.jointNames()) {
    const Joint& j = w.joints()[jn.second];
    if (jointViolation(w, j).applicable) holonomic.push_back(jn);
    if (j.type == JointType::VelocityCoupling && std::isinf(j.max_torque)) couplings.push_back(jn);
  }
  const std::size_t nj = holonomic.size();
  std::vector<double> t, pos, ang, cpl;  // pos/ang: nj per sample
  const int max_steps = static_cast<int>(std::lround(o.max_time_s / o.h));
  const int every = std::max(1, static_cast<int>(std::lround(0.1 / o.h)));
  r.t.push_back(0.0);
  r.v.push_back(r.initial_speed_m_s);
  for (int i = 0; i < max_steps; ++i) {
    w.step();
    if ((i + 1) % every == 0) {
      r.t.push_back((i + 1) * o.h);
      r.v.push_back(tr.forwardSpeed(w));
    }
    const Body& c = w.body(tr.chassis());
    const Vec3 dx = c.pose.pos - x0;
    const Vec3 heading = c.pose.rot * Vec3::UnitX();
    const double turn = std::atan2(heading0.cross(heading).z(), heading0.dot(heading)) * 180.0 / M_PI;
    r.max_heading_change_deg = std::max(r.max_heading_change_deg, std::abs(turn));
    r.max_lateral_drift_m = std::max(r.max_lateral_drift_m, std::abs(dx.dot(lateral0)));
    const double roll = std::asin((c.pose.rot * Vec3::UnitY()).z());
    r.max_roll_deg = std::max(r.max_roll_deg, std::abs(roll - roll0) * 180.0 / M_PI);
    t.push_back((i + 1) * o.h);
    for (const auto& jn : holonomic) {
      const JointViolation v = jointViolation(w, w.joints()[jn.second]);
      pos.push_back(v.position_m);
      ang.push_back(v.angle_rad);
    }
    double cm = 0.0;
    for (const auto& jn : couplings) {
      const Joint& j = w.joints()[jn.second];
      double g = 0.0;
      for (const CouplingTerm& term : j.terms) {
        const Body& bd = w.body(term.body);
        g += term.coefficient * (bd.pose.rot * term.axis.normalized()).dot(bd.w);
      }
      cm = std::max(cm, std::abs(g));
    }
    cpl.push_back(cm);
    r.distance_m = dx.dot(heading0);
    if (r.distance_m >= o.distance_m) break;
  }
  r.duration_s = t.empty() ? 0.0 : t.back();
  r.final_speed_m_s = tr.forwardSpeed(w);

  // First and last window.
  const std::size_t n = t.size();
  const std::size_t win = std::min<std::size_t>(n, std::max<std::size_t>(1, std::lround(o.window_s / o.h)));
  r.joints.resize(nj);
  for (std::size_t k = 0; k < nj; ++k) r.joints[k].name = holonomic[k].first;
  for (std::size_t s = 0; s < n; ++s) {
    const bool first = s < win, lastw = s >= n - win;
    for (std::size_t k = 0; k < nj; ++k) {
      StraightLineResult::PerJoint& pj = r.joints[k];
      const double p = pos[s * nj + k], a = ang[s * nj + k];
      if (first) {
        pj.pos_first_m = std::max(pj.pos_first_m, p);
        pj.ang_first_rad = std::max(pj.ang_first_rad, a);
      }
      if (lastw) {
        pj.pos_last_m = std::max(pj.pos_last_m, p);
        pj.ang_last_rad = std::max(pj.ang_last_rad, a);
      }
    }
    if (first) r.coupling_first_rad_s = std::max(r.coupling_first_rad_s, cpl[s]);
    if (lastw) r.coupling_last_rad_s = std::max(r.coupling_last_rad_s, cpl[s]);
  }
  for (const StraightLineResult::PerJoint& pj : r.joints) {
    if (pj.pos_first_m >= r.joint_pos_first_m) {
      r.joint_pos_first_m = pj.pos_first_m;
      r.worst_pos_joint_first = pj.name;
    }
    if (pj.pos_last_m >= r.joint_pos_last_m) {
      r.joint_pos_last_m = pj.pos_last_m;
      r.worst_pos_joint_last = pj.name;
    }
    if (pj.ang_first_rad >= r.joint_ang_first_rad) {
      r.joint_ang_first_rad = pj.ang_first_rad;
      r.worst_ang_joint_first = pj.name;
    }
    if (pj.ang_last_rad >= r.joint_ang_last_rad) {
      r.joint_ang_last_rad = pj.ang_last_rad;
      r.worst_ang_joint_last = pj.name;
    }
  }
  return r;
}

}  // namespace berm_sim
