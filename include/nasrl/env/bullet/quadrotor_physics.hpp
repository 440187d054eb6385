#pragma once
// The Bullet objects of bullet::Quadrotor: one box body above a static floor plane, in a world
// whose scratch arrays are reserved up front so that steps never allocate.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>

#include <btBulletDynamicsCommon.h>
#include <Eigen/Core>

#include "nasrl/env/bullet/bullet_world.hpp"
#include "nasrl/env/bullet/quadrotor_airframe.hpp"

namespace nasrl::env::bullet {

// The quadrotor's room and clock.
struct QuadrotorRoom {
  static constexpr double physics_dt = 0.005;    // s, 200 Hz
  static constexpr double half_width = 5.0;      // m, x and y in [-5, 5]
  static constexpr double height = 10.0;         // m, z in [0, 10]
  static constexpr double floor_friction = 0.6;  // QuadSwarm's mu
};

namespace detail {

// Bullet's solver and world grow their scratch arrays on first use; reserving them for far more
// contacts than one box on a plane can make keeps every later step free of allocations.
inline constexpr int reserved_contacts = 32;
struct ReservedSolver : btSequentialImpulseConstraintSolver {
  ReservedSolver() {
    m_tmpSolverBodyPool.reserve(reserved_contacts);
    m_tmpSolverContactConstraintPool.reserve(reserved_contacts);
    m_tmpSolverNonContactConstraintPool.reserve(reserved_contacts);
    m_tmpSolverContactFrictionConstraintPool.reserve(reserved_contacts);
    m_tmpSolverContactRollingFrictionConstraintPool.reserve(reserved_contacts);
    m_orderTmpConstraintPool.reserve(reserved_contacts);
    m_orderNonContactConstraintPool.reserve(reserved_contacts);
    m_orderFrictionConstraintPool.reserve(reserved_contacts);
    m_tmpConstraintSizesPool.reserve(reserved_contacts);
  }
};
struct ReservedWorld : btDiscreteDynamicsWorld {
  using btDiscreteDynamicsWorld::btDiscreteDynamicsWorld;
  void reserve() {
    m_predictiveManifolds.reserve(reserved_contacts);
    m_sortedConstraints.reserve(reserved_contacts);
  }

 protected:
  // Bullet's version empties the CCD manifold list with clear(), which frees it, so every
  // fast approach to the floor would allocate it again; this one keeps the capacity.
  void createPredictiveContacts(btScalar time_step) override {
    for (int i = 0; i < m_predictiveManifolds.size(); ++i)
      m_dispatcher1->releaseManifold(m_predictiveManifolds[i]);
    m_predictiveManifolds.resize(0);
    if (m_nonStaticRigidBodies.size() > 0)
      createPredictiveContactsInternal(&m_nonStaticRigidBodies[0], m_nonStaticRigidBodies.size(),
                                       time_step);
  }
};

// A floor plane whose bounding box covers the room's floor only (a plane's own is infinite,
// which keeps the box-plane pair in the narrowphase at every substep of a flight).
struct BoundedPlane : btStaticPlaneShape {
  using btStaticPlaneShape::btStaticPlaneShape;
  void getAabb(const btTransform&, btVector3& low, btVector3& high) const override {
    low = btVector3(-QuadrotorRoom::half_width - 1, -QuadrotorRoom::half_width - 1, -1);
    high = btVector3(QuadrotorRoom::half_width + 1, QuadrotorRoom::half_width + 1, 0);
  }
};

// The quadrotor's Bullet objects; members are destroyed in reverse order, the world first.
struct QuadrotorPhysics {
  explicit QuadrotorPhysics(const QuadrotorDynamics& d)
      : collision_config(small_collision_pools(8)),
        dispatcher(std::make_unique<btCollisionDispatcher>(&collision_config)),
        floor_shape(btVector3(0, 0, 1), 0),
        body_shape(to_bt(d.collision_half_extents)) {
    world =
        std::make_unique<ReservedWorld>(dispatcher.get(), &broadphase, &solver, &collision_config);
    world->reserve();
    world->setGravity(btVector3(0, 0, -d.gravity));
    // A box meeting a plane gets one contact point by default (its deepest corner); with the
    // drone's small inertia that corner impulse spins the body instead of stopping it, and a
    // 5 m/s landing sinks 8 cm into the floor. Perturbed queries give the full contact patch.
    collision_config.setPlaneConvexMultipointIterations(3, 3);
    // Only the floor contact needs the solver; 4 iterations rest the box as still as the
    // default 10 (see the floor test) at 60 % of the cost.
    world->getSolverInfo().m_numIterations = 4;
    floor = std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(0.0, nullptr, &floor_shape));
    floor->setFriction(1.0);
    floor->setRestitution(0.0);
    // Bullet's default 4 cm margin would swallow a 1 cm thick box; the box keeps its outer size.
    body_shape.setMargin(0.001);
    body = std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(d.mass, nullptr, &body_shape, to_bt(d.inertia)));
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setFriction(QuadrotorRoom::floor_friction);
    body->setRestitution(0.0);
    // Continuous collision: a crash at up to ~25 m/s (full thrust, upside down) would
    // otherwise sink the 2 cm thin box deep into the floor within one substep.
    body->setCcdMotionThreshold(d.collision_half_extents.z());
    body->setCcdSweptSphereRadius(d.collision_half_extents.z());
    world->addRigidBody(floor.get());
    world->addRigidBody(body.get());
    // Exercise the largest contact sets once, so that Bullet's solver and manifold arrays
    // reach their final size here rather than at some later crash: the box resting flat on
    // the floor (a full manifold of four contacts), then dropped at 10 m/s from just above it
    // (a CCD predictive contact, created only while the floor pair holds no contact, next to
    // the landing's own contacts).
    btTransform pose = btTransform::getIdentity();
    for (int s = 0; s < 2 * warm_up_substeps; ++s) {
      const bool dropping = s >= warm_up_substeps;
      if (dropping || s == 0) {
        pose.setOrigin(btVector3(0, 0, d.collision_half_extents.z() + (dropping ? 0.04 : 0.0)));
        body->setCenterOfMassTransform(pose);
        body->setLinearVelocity(btVector3(0, 0, dropping ? -10.0 : 0.0));
        world->getBroadphase()->getOverlappingPairCache()->cleanProxyFromPairs(
            body->getBroadphaseHandle(), dispatcher.get());
      }
      world->stepSimulation(QuadrotorRoom::physics_dt, 0, QuadrotorRoom::physics_dt);
    }
  }
  ~QuadrotorPhysics() {
    world->removeRigidBody(body.get());
    world->removeRigidBody(floor.get());
  }
  QuadrotorPhysics(const QuadrotorPhysics&) = delete;
  QuadrotorPhysics& operator=(const QuadrotorPhysics&) = delete;

  static constexpr int warm_up_substeps = 10;

  [[nodiscard]] Eigen::Vector3d position() const {
    return from_bt(body->getCenterOfMassPosition());
  }
  [[nodiscard]] Eigen::Vector3d velocity() const { return from_bt(body->getLinearVelocity()); }
  [[nodiscard]] Eigen::Vector3d world_angular_velocity() const {
    return from_bt(body->getAngularVelocity());
  }
  [[nodiscard]] Eigen::Matrix3d rotation() const {  // body -> world
    const btMatrix3x3& basis = body->getCenterOfMassTransform().getBasis();
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = basis[r][c];
    return R;
  }
  [[nodiscard]] Eigen::Vector3d body_angular_velocity() const {
    return rotation().transpose() * world_angular_velocity();
  }

  // Puts the body at exactly this state and forgets its forces and the floor pair's cached
  // contacts, which belong to the old pose.
  void place(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
             const Eigen::Matrix3d& rotation, const Eigen::Vector3d& body_angular_velocity) {
    btTransform transform;
    transform.setOrigin(to_bt(position));
    transform.setBasis(btMatrix3x3(rotation(0, 0), rotation(0, 1), rotation(0, 2), rotation(1, 0),
                                   rotation(1, 1), rotation(1, 2), rotation(2, 0), rotation(2, 1),
                                   rotation(2, 2)));
    body->setCenterOfMassTransform(transform);
    body->setLinearVelocity(to_bt(velocity));
    body->setAngularVelocity(to_bt(rotation * body_angular_velocity));
    body->clearForces();
    world->getBroadphase()->getOverlappingPairCache()->cleanProxyFromPairs(
        body->getBroadphaseHandle(), dispatcher.get());
  }

  // Thrusts (N) at the motor positions along the body's z axis, and the propellers' yaw torque.
  void apply_motor_forces(const Eigen::Vector4d& thrusts, const QuadrotorDynamics& d) {
    const btMatrix3x3& basis = body->getCenterOfMassTransform().getBasis();
    const btVector3 up = basis.getColumn(2);
    double yaw_torque = 0.0;
    for (int i = 0; i < 4; ++i) {
      const auto u = static_cast<std::size_t>(i);
      body->applyForce(up * thrusts[i], basis * to_bt(d.motor_positions[u]));
      yaw_torque += d.spin[u] * d.torque_to_thrust * thrusts[i];
    }
    body->applyTorque(up * yaw_torque);
  }

  [[nodiscard]] bool state_is_finite() const {
    const btTransform& t = body->getCenterOfMassTransform();
    double sum = 0.0;
    for (int k = 0; k < 3; ++k)
      sum += t.getOrigin()[k] + t.getBasis()[k].x() + t.getBasis()[k].y() + t.getBasis()[k].z() +
             body->getLinearVelocity()[k] + body->getAngularVelocity()[k];
    return std::isfinite(sum);  // NaN and Inf propagate into the sum
  }

  // Walls and ceiling clamp the position and cancel the outward velocity (QuadSwarm clips the
  // position); the floor is a Bullet contact.
  void confine_to_room() {
    btTransform transform = body->getCenterOfMassTransform();
    btVector3 origin = transform.getOrigin();
    btVector3 velocity = body->getLinearVelocity();
    bool clamped = false;
    for (int k = 0; k < 3; ++k) {
      const double low = k < 2 ? -QuadrotorRoom::half_width : -1e300;
      const double high = k < 2 ? QuadrotorRoom::half_width : QuadrotorRoom::height;
      if (origin[k] < low || origin[k] > high) {
        origin[k] = std::clamp<double>(origin[k], low, high);
        if ((origin[k] <= low && velocity[k] < 0) || (origin[k] >= high && velocity[k] > 0))
          velocity[k] = 0;
        clamped = true;
      }
    }
    if (!clamped) return;
    transform.setOrigin(origin);
    body->setCenterOfMassTransform(transform);
    body->setLinearVelocity(velocity);
  }

  // A contact point within `tolerance` (m) of the floor.
  [[nodiscard]] bool floor_contact(double tolerance) const {
    for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
      for (int c = 0; c < manifold->getNumContacts(); ++c)
        if (manifold->getContactPoint(c).getDistance() <= tolerance) return true;
    }
    return false;
  }

  btDefaultCollisionConfiguration collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  btSimpleBroadphase broadphase{4};
  ReservedSolver solver;
  BoundedPlane floor_shape;
  btBoxShape body_shape;
  std::unique_ptr<btRigidBody> floor;
  std::unique_ptr<btRigidBody> body;
  std::unique_ptr<ReservedWorld> world;
};
}  // namespace detail
}  // namespace nasrl::env::bullet
