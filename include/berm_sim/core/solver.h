// The constraint problem of one step and the solvers that work on it.
//
// Entities: particles first (entity i = particle i), then rigid bodies
// (entity np + b). Every row's Jacobian acts on the entities' linear and
// angular velocities. Solvers share one interface so that PGS, the hybrid
// direct + PGS solver and later parallel or GPU variants can be swapped and
// benchmarked on the same scenes (cf. solver2d's one-solver-per-file layout).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "berm_sim/core/contact_key.h"
#include "berm_sim/core/math.h"

namespace berm_sim {

/// Velocity and inverse mass of one entity, packed into one 64-byte cache
/// line: a contact update touches exactly one line per particle.
struct alignas(64) EntityMotion {
  Vec3 v = Vec3::Zero();     // linear velocity [m/s]
  double inv_mass = 0.0;     // [1/kg]; 0 = not moved by impulses
  Vec3 w = Vec3::Zero();     // angular velocity [rad/s]
  double inv_inertia = 0.0;  // particles: scalar [1/(kg m^2)]; bodies: 0 (see inv_inertia_body)
};

/// Velocities and inverse masses of all entities.
struct SolverBodies {
  std::uint32_t num_particles = 0;
  std::vector<EntityMotion> m;         // (n) all entities
  std::vector<Mat3> inv_inertia_body;  // (nb) bodies: world inverse inertia tensor
  std::vector<std::uint8_t> movable;   // (n) 1 if impulses change the entity

  std::size_t size() const { return m.size(); }
  bool isParticle(std::uint32_t e) const { return e < num_particles; }
  /// Inverse inertia times a vector, for either kind of entity.
  Vec3 invInertiaTimes(std::uint32_t e, const Vec3& x) const {
    return isParticle(e) ? Vec3(m[e].inv_inertia * x) : Vec3(inv_inertia_body[e - num_particles] * x);
  }
};

/// Rows of a contact: 0 normal, 1-2 friction, 3-4 rolling resistance (on the
/// relative angular velocity in the tangent plane, model.md section 1),
/// 5 spin friction of the Hertz patch about the normal (hertzSpinFrictionArm).
constexpr int kContactRows = 6;

/// Contact of particle a with particle b, or with a static or kinematic body
/// (then b's velocity is the constant ub/wb and b is not moved). Rows as
/// kContactRows. Normal n points from b to a; the contact point is at
/// x_a - ra n.
struct SphereContact {
  std::uint32_t a = 0, b = 0;
  std::uint8_t b_particle = 0;
  std::uint8_t impacting = 0;
  std::uint16_t color = 0;
  Vec3 n = Vec3::UnitZ(), t1 = Vec3::UnitX(), t2 = Vec3::UnitY();
  double ra = 0.0, rb = 0.0;     // centre-to-contact distances [m]
  Vec3 ub = Vec3::Zero();        // non-particle b: velocity at the contact point
  Vec3 wb = Vec3::Zero();        // non-particle b: angular velocity
  double rhs_n = 0.0;            // SPOOK right-hand side of the normal row [m/s]
  double sigma_n = 0.0;          // SPOOK regularisation of the normal row
  double upsilon = 0.0;          // SPOOK Upsilon of the normal row
  double inv_dn = 0.0, inv_dt = 0.0, inv_dr = 0.0;  // 1 / (diag + Sigma)
  double dn = 0.0, dt = 0.0, dr = 0.0;              // diag + Sigma (residual scale)
  double sigma_t = 0.0, sigma_r = 0.0;
  double mu = 0.0;               // surface friction
  double rolling_bound = 0.0;    // mu_r * r_eff [m]
  double spin_bound = 0.0;       // (3 pi / 16) mu a [m] (hertzSpinFrictionArm)
  double restitution = 0.0;
  double depth = 0.0;            // penetration at generation [m]
  double lambda[kContactRows] = {};  // impulses [N s], [N m s]
  ContactKey key;                // identity for warm starting
};

/// Contact involving at least one rigid body with a full inertia tensor.
struct BodyContact {
  std::uint32_t a = 0, b = 0;
  std::uint8_t impacting = 0;
  Vec3 n = Vec3::UnitZ(), t1 = Vec3::UnitX(), t2 = Vec3::UnitY();
  Vec3 ra, rb;                   // lever arms from the centres of mass [m]
  Vec3 ang_a[kContactRows], ang_b[kContactRows];    // angular Jacobian of each row on a (+) and b (-)
  Vec3 resp_a[kContactRows], resp_b[kContactRows];  // M^-1 angular response: invI * ang
  double inv_mass_a = 0.0, inv_mass_b = 0.0;
  double rhs_n = 0.0, upsilon = 0.0;
  double inv_d[kContactRows] = {};
  double sigma[kContactRows] = {};
  double mu = 0.0, rolling_bound = 0.0, spin_bound = 0.0, restitution = 0.0, depth = 0.0;
  double lambda[kContactRows] = {};
  ContactKey key;                // identity for warm starting
};

/// One scalar row of a joint: J = [la aa | lb ab] on entities a and b, plus
/// up to 6 further angular terms (a VelocityCoupling over several bodies).
struct JointRow {
  std::uint32_t a = 0, b = 0;
  Vec3 la, aa, lb, ab;           // Jacobian blocks
  Vec3 ma_l, ma_a, mb_l, mb_a;   // M^-1 J^T blocks
  double rhs = 0.0, sigma = 0.0, inv_d = 0.0, upsilon = 0.0;
  double lo = -1e300, hi = 1e300;  // impulse bounds [N s]
  double lambda = 0.0;
  std::uint32_t joint = 0;       // owning joint
  std::uint8_t row_in_joint = 0;
  std::uint8_t compliant = 0;    // finite stiffness: a spring transmits no impulse (impact stage)
  std::uint8_t n_extra = 0;      // further angular terms
  std::uint32_t extra[6] = {};   // their entities
  Vec3 extra_ang[6];             // Jacobian (angular)
  Vec3 extra_m_ang[6];           // M^-1 J^T (angular)

  double velocity(const SolverBodies& s) const {
    double u = la.dot(s.m[a].v) + aa.dot(s.m[a].w) + lb.dot(s.m[b].v) + ab.dot(s.m[b].w);
    for (int k = 0; k < n_extra; ++k) u += extra_ang[k].dot(s.m[extra[k]].w);
    return u;
  }
  void apply(SolverBodies& s, double dl) const {
    s.m[a].v += dl * ma_l;
    s.m[a].w += dl * ma_a;
    s.m[b].v += dl * mb_l;
    s.m[b].w += dl * mb_a;
    for (int k = 0; k < n_extra; ++k) s.m[extra[k]].w += dl * extra_m_ang[k];
  }
};

/// Normal velocity G_n v of a contact, approaching < 0 [m/s] (the impact
/// stage's test and the SPOOK right-hand side, model.md section 1).
inline double normalVelocity(const SphereContact& c, const SolverBodies& s) {
  const Vec3 vb = c.b_particle ? s.m[c.b].v : c.ub;
  return c.n.dot(s.m[c.a].v - vb);
}
inline double normalVelocity(const BodyContact& c, const SolverBodies& s) {
  return c.n.dot(s.m[c.a].v - s.m[c.b].v) + c.ang_a[0].dot(s.m[c.a].w) - c.ang_b[0].dot(s.m[c.b].w);
}

/// Lanes per SphereBatch: contacts solved together by one vector kernel.
constexpr int kSphereBatchLanes = 4;

/// The contact-point and angular velocity of the non-particle partner
/// (a static or kinematic body) of the lanes of one SphereBatch that have one;
/// only batches with such a lane have a block (SphereBatch::body_lanes).
struct alignas(64) SphereBodyLanes {
  static constexpr int W = kSphereBatchLanes;
  double ub[3][W], wb[3][W];
};

/// kSphereBatchLanes sphere contacts of one colour laid out field by field
/// (structure of arrays), the solver-side copy that the parallel sweep
/// streams through: one contiguous, aligned block per batch holding only what
/// the kernel cannot derive. The sweeps at 100,000 particles stream more
/// than the last-level cache holds, so every byte here costs time:
///  - t2 is not stored: the kernel takes n x t1, as orthonormalBasis (math.h);
///  - sigma_t, sigma_r and the row diagonals dn, dt, dr (the residual scales)
///    are not stored: the kernel rebuilds them from the entities' masses,
///    ra, rb, sigma_n and the friction regularisation as
///    setSphereContactDiagonals does;
///  - ub, wb live in a SphereBodyLanes block, for the batches that need one.
/// The coefficients are stored as float (the impulses as double): World
/// rounds them to float where they are made (roundCoefficient), so the
/// scalar kernel works with the very same values and the float storage loses
/// nothing. So a contact must have come through setSphereContactFrame and
/// setSphereContactDiagonals, with the
/// masses the sweep sees (World does this) for a batch to give the scalar
/// kernel's bits. Lanes beyond `lanes` are padding (zero coefficients, never
/// written back). Fields as in SphereContact.
struct alignas(64) SphereBatch {
  static constexpr int W = kSphereBatchLanes;
  static constexpr std::uint32_t kNoBodyLanes = 0xffffffffu;
  float n[3][W], t1[3][W];
  float ra[W], rb[W];
  float rhs_n[W], sigma_n[W], inv_dn[W];
  float inv_dt[W], inv_dr[W];
  float mu[W], rolling_bound[W], spin_bound[W];
  double lambda[kContactRows][W];
  std::uint32_t a[W], b[W];
  std::uint32_t body_lanes = kNoBodyLanes;  // index of this batch's SphereBodyLanes
  std::uint8_t b_particle[W];
  std::uint8_t lanes = 0;

  /// Copies contact c into lane l (l == lanes appends). A contact with a
  /// non-particle b gives the batch a SphereBodyLanes block at the end of
  /// `body_lanes` (zeroed) unless it has one.
  void set(int l, const SphereContact& c, std::vector<SphereBodyLanes>& body_lanes);
  /// The two halves of set(), for packing in parallel: setLane copies
  /// everything but b's body velocities and leaves `lanes` alone (the caller
  /// sets it); setBodyLane copies those for a non-particle b (one thread at
  /// a time: it may append a block).
  void setLane(int l, const SphereContact& c);
  void setBodyLane(int l, const SphereContact& c, std::vector<SphereBodyLanes>& body_lanes);
  /// Makes the lanes from `lanes` on padding; call it once lanes 0 ...
  /// lanes - 1 are set, before a sweep, if lanes < W.
  void pad();
  /// Copies lane l's impulses back to c.
  void getImpulses(int l, SphereContact& c) const;
};

/// Rounds a sphere-contact coefficient to the nearest float (SphereBatch
/// stores them as floats; relative change at most 6e-8).
/// The empty asm keeps GCC 12's SLP vectorizer from folding the
/// double -> float -> double round trip of neighbouring components away (seen
/// here: two of three components left unrounded at -O2).
inline double roundCoefficient(double x) {
  float f = static_cast<float>(x);
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  asm("" : "+x"(f));
#elif defined(__GNUC__)
  asm("" : "+r"(f));
#endif
  return static_cast<double>(f);
}

/// Sets a sphere contact's normal n and tangent t1 (orthonormalBasis), both
/// rounded to float components, and t2 = n x t1 of the rounded ones; the
/// batched kernel rebuilds t2 the same way (both compiled without FMA
/// contraction).
void setSphereContactFrame(SphereContact& c, const Vec3& n);

/// Sets a sphere contact's row diagonals from the inverse masses and
/// inertias of a and b (zero for a non-particle b) and c.ra, c.rb: dn, dt, dr
/// (diagonal + Sigma), their inverses (0 for a row on nothing movable) and
/// the friction and rolling regularisations sigma_t, sigma_r =
/// friction_regularization x diagonal; the inverses rounded to float
/// (roundCoefficient). c.sigma_n, c.ra, c.rb must be set (and rounded). The batched
/// kernel rebuilds dn, dt, dr the same way, operation for operation.
void setSphereContactDiagonals(SphereContact& c, double ima, double iia, double imb, double iib,
                               double friction_regularization);

/// Everything a solver works on for one step.
struct SolverProblem {
  SolverBodies* bodies = nullptr;
  std::vector<JointRow>* joint_rows = nullptr;  // equality rows first
  std::uint32_t num_equality_rows = 0;
  std::vector<BodyContact>* body_contacts = nullptr;
  /// The parallel part of the sphere contacts, packed by colour: colour k is
  /// (*sphere_batches)[batch_begin[k] .. batch_begin[k+1]); no two contacts
  /// of a colour share a movable particle. May be null (no colours). The
  /// colours are swept in order; the first parallel_colors of them with all
  /// threads (a barrier after each), the rest by one thread.
  std::vector<SphereBatch>* sphere_batches = nullptr;
  std::vector<SphereBodyLanes>* sphere_body_lanes = nullptr;  // SphereBatch::body_lanes
  /// The friction_regularization the batches' contacts were made with
  /// (setSphereContactDiagonals); the batched kernel rebuilds sigma_t, sigma_r.
  double sphere_friction_regularization = 0.0;
  std::vector<std::uint32_t> batch_begin;
  std::uint32_t parallel_colors = 0;
  /// The other sphere contacts, solved serially in index order after the
  /// batches of every sweep.
  std::vector<SphereContact>* sphere_contacts = nullptr;
  /// Active-set sweeps (SolverSettings::active_threshold > 0): one number per
  /// particle (at least num_particles), the sweep in which a contact on it last
  /// changed by more than the threshold; sweeps are numbered on across steps
  /// from active_sweep, which the solver advances. Sized by the caller to
  /// the entities; may be null (every contact swept every sweep).
  std::vector<std::uint32_t>* active_stamp = nullptr;
  std::uint32_t active_sweep = 0;

  std::uint32_t numColors() const { return batch_begin.empty() ? 0 : std::uint32_t(batch_begin.size() - 1); }
  std::uint32_t numSphereContacts() const;
  /// The sphere contacts beyond the colours (the plain list, swept one by one).
  std::uint32_t numSerialSphereContacts() const {
    return sphere_contacts ? static_cast<std::uint32_t>(sphere_contacts->size()) : 0;
  }
};

struct SolverSettings {
  int max_iterations = 100;
  /// Stop when the largest row velocity change of an iteration is below
  /// this [m/s] (a max-norm, so the test is independent of thread count).
  double tolerance = 1e-5;
  int threads = 1;
  /// Active-set sweeps [m/s], 0: off. After the first sweep of a step, a
  /// batch of sphere contacts is swept only if a contact on one of its
  /// particles changed by more than this in the sweep before or earlier in
  /// this sweep; the others are left as they are: the sweeps go where the
  /// residual is (issue #10). A heuristic, not a bound: a particle whose
  /// contacts each change by less than the threshold is not marked however
  /// far its velocity drifts over several sweeps. The joints and the body
  /// contacts (tyres, truck) are swept every sweep. The residual (and the
  /// tolerance test that ends the solve) covers the swept contacts only, so
  /// with a threshold above the tolerance the skipped rock is converged to
  /// about the threshold.
  double active_threshold = 0.0;
};

/// What an active-set sweep needs (SolverProblem::active_stamp). Sweep
/// numbers are 32-bit: after 2^32 sweeps (4e7 steps of 100) they wrap, and
/// old stamps then only make batches due (more sweeping, never less).
struct ActiveSweep {
  std::uint32_t* stamp = nullptr;  // per entity
  std::uint32_t sweep = 0;         // this sweep's number
  bool all = true;                 // the step's first sweep: every batch
  double threshold = 0.0;          // [m/s]
  /// True if entity e's contacts changed in the sweep before or in this one
  /// (its contacts are due). Sweeps are numbered from 1; stamps start at 0.
  bool due(std::uint32_t e) const { return stamp[e] + 1 >= sweep; }
  void mark(std::uint32_t e) const { stamp[e] = sweep; }
};

/// Solver statistics of one solve (data, published and benchmarked).
struct SolverStats {
  int iterations = 0;
  double residual = 0.0;          // last iteration's max row velocity change [m/s]
  std::uint32_t sphere_contacts = 0;
  std::uint32_t body_contacts = 0;
  std::uint32_t joint_rows = 0;
  std::uint32_t colors = 0;
  std::uint32_t serial_sphere_contacts = 0;  // beyond the colours: swept one by one
  double wall_direct_s = 0.0;     // hybrid: assembling, factorising and solving the joint block [s]
  /// Active-set sweeps: batch updates made and skipped, summed over sweeps.
  std::uint64_t batches_swept = 0, batches_skipped = 0;
};

class Solver {
 public:
  virtual ~Solver() = default;
  virtual const char* name() const = 0;
  virtual SolverStats solve(SolverProblem& p, const SolverSettings& s) = 0;
};

/// Projected Gauss-Seidel over every row, joints included (the baseline).
class PgsSolver final : public Solver {
 public:
  const char* name() const override { return "pgs"; }
  SolverStats solve(SolverProblem& p, const SolverSettings& s) override;
};

/// Hybrid: the joints' equality rows as one block solved exactly by a
/// factorisation in every Gauss-Seidel sweep, PGS for contacts and bounded
/// joint rows (the split solve of Lindmark & Servin 2018 / AGX Dynamics).
class HybridSolver final : public Solver {
 public:
  const char* name() const override { return "hybrid"; }
  SolverStats solve(SolverProblem& p, const SolverSettings& s) override;

 private:
  // Reused between steps so a step of unchanged size allocates nothing.
  Eigen::MatrixXd matrix_;
  Eigen::LDLT<Eigen::MatrixXd> factor_;
  Eigen::VectorXd residual_, delta_;
};

// Row kernels shared by the solvers (solver_pgs.cpp). Each returns the
// magnitude of the row velocity change it made [m/s].
double solveSphereContact(SphereContact& c, SolverBodies& s);
double solveBodyContact(BodyContact& c, SolverBodies& s);
double solveJointRow(JointRow& r, SolverBodies& s);
/// Applies a contact's stored impulses to the velocities (warm start).
void applySphereContactImpulse(const SphereContact& c, SolverBodies& s);
/// The same for every lane of batches [begin, end) of one colour, with the
/// arithmetic of applySphereContactImpulse on the batch's values (t2 = n x t1
/// as setSphereContactFrame makes it), so a lane moves the velocities as its
/// contact would; b is written only if it can move (solver_batch.cpp).
void applySphereBatchImpulses(const SphereBatch* begin, const SphereBatch* end, SolverBodies& s);
void applyBodyContactImpulse(const BodyContact& c, SolverBodies& s);
/// One sweep over the sphere contacts: the batches colour by colour (in
/// parallel within a colour), then the serial ones; returns the max change.
/// The ActiveSweep of iteration `iteration` of a solve (advances
/// p.active_sweep); an inactive one (null stamp) if the set is off.
ActiveSweep beginActiveSweep(SolverProblem& p, const SolverSettings& set, int iteration);
/// One sweep over the sphere contacts with that ActiveSweep (every batch if
/// it is inactive or the step's first; else only the due ones).
double sweepSphereContacts(SolverProblem& p, const SolverSettings& set, const ActiveSweep& a, SolverStats& st);
/// Marks a body contact's movable particles if it changed by more than the
/// threshold (the tyres' and truck's contacts with the rock).
void markBodyContact(const BodyContact& c, const SolverProblem& p, const ActiveSweep& a, double change);
/// The vector kernel over batches [begin, end) of one colour; returns the
/// max change (solver_batch.cpp). body_lanes: the blocks the batches' body_lanes
/// index (may be null if no batch has one); friction_regularization: as
/// given to setSphereContactDiagonals for the batches' contacts.
/// With `active`, only the batches with a due entity, counted in *skipped
/// the others, and the entities of every lane that changed by more than the
/// threshold are marked.
double sweepSphereBatches(SphereBatch* begin, SphereBatch* end, const SphereBodyLanes* body_lanes,
                          double friction_regularization, SolverBodies& s, const ActiveSweep* active = nullptr,
                          std::uint64_t* skipped = nullptr);
/// The same with the baseline (x86-64: SSE2) copy of the kernel, whatever the
/// CPU; sweepSphereBatches uses it where the CPU lacks AVX2 (tests compare
/// the two).
double sweepSphereBatchesBaseline(SphereBatch* begin, SphereBatch* end, const SphereBodyLanes* body_lanes,
                                  double friction_regularization, SolverBodies& s, const ActiveSweep* active = nullptr,
                                  std::uint64_t* skipped = nullptr);
/// True if sweepSphereBatches runs the AVX2 copy of the kernel on this CPU.
bool sphereBatchKernelUsesAvx2();

}  // namespace berm_sim
