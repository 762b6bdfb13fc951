// The simulation world and its SPOOK time step.
//
// World::step() reads as the recipe of one step (model.md section 1):
//   1. prepare      inverse inertias, solver velocities
//   2. collide      particle grid, particle-shape, shape-shape contacts
//   3. build rows   contact geometry and effective masses, joint Jacobians
//   4. impact stage Newton restitution for impacting contacts, all other
//                   constraints held at velocity level
//   5. forces       gravity, applied forces, gyroscopic term -> v_free
//   6. SPOOK rhs    -a g + Upsilon G v for every row, warm start
//   7. solve        hybrid direct (joints) + PGS (contacts)
//   8. integrate    positions and orientations
//   9. store        impulses for the next warm start; blow-up check
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "berm_sim/core/body.h"
#include "berm_sim/core/broadphase_grid.h"
#include "berm_sim/core/joint.h"
#include "berm_sim/core/material.h"
#include "berm_sim/core/particles.h"
#include "berm_sim/core/solver.h"
#include "berm_sim/core/thread_governor.h"
#include "berm_sim/core/trimesh.h"

namespace berm_sim {

/// Thrown by World::step() when the state becomes non-finite or runs away.
class NumericalBlowUp : public std::runtime_error {
 public:
  NumericalBlowUp(std::uint64_t step, const std::string& what)
      : std::runtime_error("numerical blow-up at step " + std::to_string(step) + ": " + what),
        step_(step) {}
  std::uint64_t step() const { return step_; }

 private:
  std::uint64_t step_;
};

/// Wall time of each stage of a step [s] (World::step's order). Summed over
/// steps (operator+=) they are the run's profile (`berm_sim run --profile`).
struct StageTimes {
  double prepare = 0.0;      // kinetic energy, sleeping, the solver's body copies
  double collide = 0.0;      // broad and narrow phase, contact generation
  double rows = 0.0;         // joint rows
  double impact = 0.0;       // the impact stage
  double forces = 0.0;       // SPOOK right-hand sides, external forces
  double warm_start = 0.0;   // looking up and applying the stored impulses
  double colouring = 0.0;    // contact colouring and packing into batches
  double direct = 0.0;       // the joints' direct solve: assembly, factorisation, solves
  double sweeps = 0.0;       // the main stage's iterations less the direct solves
  double integrate = 0.0;    // impulses read back, integration, storing impulses, checks
  StageTimes& operator+=(const StageTimes& o) {
    prepare += o.prepare;
    collide += o.collide;
    rows += o.rows;
    impact += o.impact;
    forces += o.forces;
    warm_start += o.warm_start;
    colouring += o.colouring;
    direct += o.direct;
    sweeps += o.sweeps;
    integrate += o.integrate;
    return *this;
  }
  double total() const {
    return prepare + collide + rows + impact + forces + warm_start + colouring + direct + sweeps + integrate;
  }
};

/// Per-step statistics (data for callers, the ROS node and benchmarks).
struct StepStats {
  std::uint64_t step = 0;
  SolverStats solve;
  SolverStats impact;
  int impact_substages = 0;
  std::uint32_t impacts = 0;
  std::uint32_t warm_started = 0;
  double max_penetration = 0.0;  // [m]
  std::uint32_t sleeping = 0;    // frozen particles (Settings::sleep_speed)
  bool pairs_rebuilt = false;    // the particle grid and candidate pairs were rebuilt this step
  std::uint32_t candidate_pairs = 0;  // particle pairs tested exactly this step
  double kinetic_energy = 0.0;   // [J]
  double wall_collide_s = 0.0;  // contact generation [s]
  double wall_solve_s = 0.0;    // rows, impact stage, warm start and solve [s]
  double wall_iterate_s = 0.0;  // the main solver's iterations alone [s]
  double wall_total_s = 0.0;
  int threads = 1;              // threads this step ran on (Settings::adaptive_threads)
  StageTimes stages;            // wall_total_s by stage
};

class World {
 public:
  struct Settings {
    double h = 1e-3;                  // time step [s]
    Vec3 gravity = Vec3(0, 0, -9.81); // [m/s^2]
    int iterations = 100;             // max PGS sweeps of the main stage
    double tolerance = 1e-5;          // PGS stop on max row velocity change [m/s]
    int impact_iterations = 50;       // max sweeps per impact sub-stage
    int impact_substages = 16;        // max sequential impact sub-stages
    double impact_velocity = 0.05;    // incoming normal speed that makes an impact [m/s]
    /// Compliant joint rows (tyre locks, suspension struts) in the impact
    /// stage. false: they take no impulse there (a spring needs time to
    /// build up force), so a tyre meets the rock alone and its rebound is
    /// left to the lock's damper. true: they are held at velocity level
    /// (G v+ = 0) like the ideal joints, the reading of "all remaining
    /// constraints on velocity level" (model.md section 1).
    bool impact_holds_compliant = false;
    int contact_damping_steps = 2;    // default normal damping time tau = steps * h
    int joint_damping_steps = 2;      // SPOOK stabilisation of ideal joints
    double contact_margin = 0.0;      // absolute contact margin [m]; see margin_per_radius
    double margin_per_radius = 0.05;  // plus this fraction of the smaller radius
    double friction_regularization = 1e-8;  // Sigma of friction/rolling rows, relative to diag
    double grid_cell = 0.0;           // particle grid cell [m]; 0 = automatic
    /// Verlet skin of the particle broad phase [m]: the grid and the list of
    /// candidate pairs are built for pairs closer than the contact margin
    /// plus this skin, and kept until some particle has moved more than half
    /// of it (or a radius or the particle count changed). Every step still
    /// tests each candidate exactly, so the contacts (and their order) are
    /// the same as with a rebuild every step. < 0: automatic, chosen at each
    /// rebuild: 0.1 x the mean radius, or 8 h x the largest particle speed
    /// if that is more, at most the mean radius; 0: rebuild every step.
    double pair_skin = -1.0;
    int threads = 1;                  // the most threads a step uses
    /// Let each step use fewer than `threads` when that measures faster (a
    /// busy machine: thread_governor.h). The results do not change: every
    /// stage gives the same bits for any thread count.
    bool adaptive_threads = true;
    bool warm_start = true;
    std::string solver = "hybrid";    // "hybrid" or "pgs"
    double max_speed = 1e3;           // speeds above this are a blow-up [m/s]
    bool joints_disable_collision = true;  // bodies joined by a joint do not collide
    /// Particle sleeping (a simple form of the adaptive model reduction of
    /// Servin & Wang 2016): a particle outside every wake region whose speed
    /// (and rim speed |w| r) stayed below sleep_speed [m/s] for sleep_steps
    /// steps is frozen in place: zero velocity, fixed in the solver, and its
    /// contacts with other frozen particles and static shapes are not solved
    /// (their impulses are kept to warm-start them when it wakes). It wakes
    /// when a wake region reaches it, and only then: a particle hit by
    /// another, or by a moving kinematic shape, stays frozen, so the regions
    /// must cover everything that moves. 0 (the default): never.
    double sleep_speed = 0.0;
    int sleep_steps = 50;
  };

  World();
  explicit World(const Settings& s);

  Settings& settings() { return settings_; }
  const Settings& settings() const { return settings_; }
  MaterialTable& materials() { return materials_; }
  const MaterialTable& materials() const { return materials_; }
  Particles& particles() { return particles_; }
  const Particles& particles() const { return particles_; }

  /// Where particles are kept awake (Settings::sleep_speed): a particle whose
  /// centre is inside one of these boxes never sleeps and wakes at once.
  void setWakeRegions(std::vector<Aabb> regions) { wake_regions_ = std::move(regions); }
  const std::vector<Aabb>& wakeRegions() const { return wake_regions_; }
  bool particleAsleep(std::size_t i) const { return i < asleep_.size() && asleep_[i]; }

  /// Body 0 is the static world body (ground frame, joints to the world).
  std::uint32_t addBody(const Body& b);
  Body& body(std::uint32_t i) { return bodies_.at(i); }
  const Body& body(std::uint32_t i) const { return bodies_.at(i); }
  std::size_t numBodies() const { return bodies_.size(); }
  std::uint32_t addShape(std::uint32_t body, const Shape& s);
  const std::vector<Shape>& shapes() const { return shapes_; }
  std::uint32_t addJoint(const Joint& j);
  Joint& joint(std::uint32_t i) { return joints_.at(i); }
  const std::vector<Joint>& joints() const { return joints_; }

  /// Advances by one step h. Throws NumericalBlowUp on a non-finite or
  /// runaway state (the state is then left as it was computed, for study).
  void step();
  double time() const { return time_; }
  std::uint64_t stepCount() const { return step_count_; }
  const StepStats& stats() const { return stats_; }

  /// Contacts of the last step (after the solve; impulses in lambda).
  const std::vector<SphereContact>& sphereContacts() const { return sphere_contacts_; }
  const std::vector<BodyContact>& bodyContacts() const { return body_contacts_; }

  double kineticEnergy() const;
  /// FNV-1a hash of positions and velocities (determinism checks).
  std::uint64_t stateHash() const;
  /// Degrees of freedom left by the joints' equality rows (105 - 95 = 10 for
  /// the truck), counted as the rank deficiency of the constraint Jacobian
  /// over the dynamic bodies' 6 (shaft: 1) coordinates.
  int multibodyDof() const;

 private:
  void prepareBodies();
  void collide();
  void collideParticlePairs();
  bool pairListStale(double grid_margin) const;
  void collideParticleShapes();
  void collideBodyShapes();
  void buildRows();
  void impactStage();
  void applyForces();
  void spookRhs();
  void warmStart();
  void colorSphereContacts();
  void packSphereBatches();
  void applyWarmStart();
  void solveMain();
  void integrate();
  void storeImpulses();
  void checkState();

  void makeSphereContact(std::uint32_t a, std::uint32_t b_entity, bool b_particle, std::uint32_t b_shape,
                         int sub, const ContactPoint& cp, std::uint16_t mat_b, double rb_radius,
                         SphereContact& out) const;
  void addBodyContact(std::uint32_t ea, std::uint32_t eb, std::uint64_t key, const ContactPoint& cp,
                      const ContactMaterial& m, double rolling_radius, double eff_diameter, bool sphere);
  double margin(double r) const { return settings_.contact_margin + settings_.margin_per_radius * r; }
  std::uint32_t entityOfBody(std::uint32_t b) const { return static_cast<std::uint32_t>(particles_.size()) + b; }
  Solver& solver();

  Settings settings_;
  MaterialTable materials_;
  Particles particles_;
  std::vector<Body> bodies_;
  std::vector<Shape> shapes_;
  std::vector<Joint> joints_;

  double time_ = 0.0;
  std::uint64_t step_count_ = 0;
  StepStats stats_;
  double ke_before_step_ = 0.0;
  double last_h_ = 0.0;  // step of the stored impulses [s]

  // Per-step scratch, reused so that steady stepping does not allocate.
  ParticleGrid grid_;
  SolverBodies sb_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_;  // candidate pairs (Settings::pair_skin)
  std::vector<Vec3> pairs_x_;       // particle centres when pairs_ and grid_ were built
  std::vector<double> pairs_r_;     // ... and radii
  double pairs_margin_ = -1.0, pairs_skin_ = -1.0, pairs_setting_ = -2.0, pairs_cell_ = -1.0;  // ... and settings
  std::vector<SphereContact> sphere_contacts_, sphere_scratch_;
  std::vector<BodyContact> body_contacts_;
  std::vector<JointRow> joint_rows_;
  std::vector<JointRowSpec> row_specs_;
  std::uint32_t num_pp_contacts_ = 0;  // sphere_contacts_[0, n) are particle pairs
  std::vector<std::uint32_t> impact_index_;  // sphere contacts in the impact sub-stage
  std::vector<std::uint8_t> impact_flag_;    // scratch: which sphere contacts are impacts
  std::vector<std::uint32_t> impact_body_index_;
  std::vector<BodyContact> impact_body_contacts_;
  std::vector<JointRow> impact_rows_;
  std::vector<std::uint32_t> query_;
  std::vector<std::uint8_t> plane_hit_;       // (particles) scratch: touches the plane being tested
  std::vector<ContactPoint> plane_cp_;        // (particles) ... there
  std::vector<std::uint8_t> pair_valid_;      // (candidate pairs) the pair touches
  std::vector<ContactPoint> pair_cp_;         // (candidate pairs) ... there
  std::vector<std::uint32_t> pair_hits_;      // the touching candidates, in pair order
  std::vector<SphereBatch> sphere_batches_;      // the colours' sphere contacts, packed (solver.h)
  std::vector<SphereBodyLanes> sphere_body_lanes_;  // their non-particle partners' velocities
  std::vector<std::uint32_t> batch_source_;      // lane k*W+l of batch k is sphere_contacts_[batch_source_[...]]
  std::vector<SphereContact> serial_contacts_;   // the serially solved sphere contacts
  std::vector<std::uint32_t> serial_source_;     // serial_contacts_[i] = sphere_contacts_[serial_source_[i]]
  AabbTree shape_tree_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> shape_pairs_;
  static constexpr int kMaxColors = 256;       // sphere-contact colours (colorSphereContacts)
  std::vector<std::uint64_t> color_masks_;     // kMaxColors / 64 words per entity
  std::vector<std::uint32_t> color_count_;
  std::vector<std::uint32_t> color_slot_;        // (sphere contacts) place within its colour
  std::vector<std::uint32_t> color_first_lane_;  // (colours) first lane of the colour's batches
  std::vector<std::uint32_t> body_lane_contacts_;  // coloured sphere contacts with a non-particle b
  /// A contact's impulses kept for the next step's warm start, in world
  /// axes: the tangent basis is rebuilt from the normal every step and may
  /// turn (or switch branch) as the normal turns, so friction and rolling
  /// impulses are stored as vectors and projected onto the new basis.
  struct StoredImpulse {
    std::uint64_t key;
    double normal;  // lambda_n [N s]
    Vec3 friction;  // lambda_t1 t1 + lambda_t2 t2 [N s]
    Vec3 rolling;   // lambda_r1 t1 + lambda_r2 t2 + lambda_spin n [N m s]
    void store(std::uint64_t k, const Vec3& n, const Vec3& t1, const Vec3& t2, const double* lambda) {
      key = k;
      normal = lambda[0];
      friction = lambda[1] * t1 + lambda[2] * t2;
      rolling = lambda[3] * t1 + lambda[4] * t2 + lambda[5] * n;
    }
    void restore(const Vec3& n, const Vec3& t1, const Vec3& t2, double* lambda) const {
      lambda[0] = normal;
      lambda[1] = friction.dot(t1);
      lambda[2] = friction.dot(t2);
      lambda[3] = rolling.dot(t1);
      lambda[4] = rolling.dot(t2);
      lambda[5] = rolling.dot(n);
    }
  };
  std::vector<StoredImpulse> prev_pp_, prev_ps_, prev_body_;  // sorted by key
  std::vector<StoredImpulse> kept_, merged_;  // scratch of storeImpulses (capacity reused)
  // Sleeping (Settings::sleep_speed).
  std::vector<Aabb> wake_regions_;
  std::vector<std::uint8_t> asleep_;
  std::vector<std::uint16_t> still_steps_;
  void updateSleep();
  SolverProblem problem_;
  PgsSolver pgs_;
  HybridSolver hybrid_;
  HybridSolver impact_hybrid_;
  ThreadGovernor governor_;
  int threads_ = 1;  // threads of the current step (governor_)
};

}  // namespace berm_sim
