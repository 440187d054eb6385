#pragma once
// The walker's config, info and pose, and its Bullet body (bullet::Walker in walker.hpp): the
// BipedalWalker dimensions, one episode's bodies and the world they live in.

#include <BulletCollision/CollisionShapes/btHeightfieldTerrainShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "nasrl/core/types.hpp"
#include "nasrl/env/bullet/bullet_world.hpp"
#include "nasrl/env/bullet/walker_joint_limit.hpp"
#include "nasrl/env/bullet/walker_terrain.hpp"

namespace nasrl::env::bullet {

struct WalkerConfig {
  // Bullet steps per 50 Hz control step: 2 (100 Hz physics). Joint-limit violation under random
  // actions (100 episodes, every control step): p99 0.011 rad, p99.9 0.040 rad, max 0.09 rad;
  // the earlier default (4 substeps, cone friction, limit erp 0.2) gave 0.010 / 0.049 / 0.16 rad
  // at half the speed. 3 substeps: 0.0035 / 0.018 / 0.07 rad.
  int physics_substeps = 2;
  int solver_iterations = 10;    // Bullet's default; Featherstone keeps the joints exact anyway
  double gravity = 10.0;         // m/s^2, Box2D's default world gravity
  double ground_friction = 2.5;  // BipedalWalker FRICTION, on the terrain
  double leg_friction = 0.2;     // Box2D's default fixture friction, which the legs keep
  double hull_friction = 0.1;
  // Pairs combine as Box2D does, sqrt(f_ground * f_body) (about 0.71 for a foot).
  double terrain_roughness = 1.0;  // 1: BipedalWalker's terrain; 0: flat ground
  double initial_push = 5.0;       // N; BipedalWalker INITIAL_RANDOM: push on the hull ~ U(-5, 5)
  int max_episode_steps = 1600;
};

struct WalkerInfo {
  bool fell = false;              // the hull touched the ground or walked off the start (x < 0)
  bool physics_diverged = false;  // the Bullet state became non-finite: terminated, zero obs
  double x_distance = 0.0;        // hull x minus its x at reset (m)
  std::array<double, 4> joint_torques{};  // mean motor torque over the step (N m), action order
};

// Where the walker is, for tests, plots and trajectory logs (not part of the observation).
struct WalkerPose {
  double hull_x = 0.0;  // the hull's Box2D body origin (m), the point BipedalWalker rewards
  double hull_z = 0.0;
  double hull_angle = 0.0;  // rad, positive nose up
  double hull_vx = 0.0;     // velocity of the hull's centre of mass (m/s)
  double hull_vz = 0.0;
  double hull_angular_velocity = 0.0;    // rad/s
  std::array<double, 4> joint_angles{};  // hip A, knee A, hip B, knee B (rad)
  std::array<double, 4> joint_speeds{};  // rad/s
};

namespace detail {

// BipedalWalker's dimensions (px) and constants, converted to meters where they are lengths.
struct BipedalWalkerSpec {
  static constexpr double scale = WalkerTerrain::scale;
  static constexpr double fps = 50.0;
  static constexpr double viewport_w = 600.0;
  static constexpr double viewport_h = 400.0;
  static constexpr double motors_torque = 80.0;
  static constexpr double speed_hip = 4.0;
  static constexpr double speed_knee = 6.0;
  static constexpr std::array<std::array<double, 2>, 5> hull_polygon_px{
      {{-30, 9}, {6, 9}, {34, 1}, {34, -8}, {-30, -8}}};
  static constexpr double hull_density = 5.0;  // kg/m^2
  static constexpr double leg_density = 1.0;
  static constexpr double leg_down = -8.0 / scale;  // hip anchor below the hull origin
  static constexpr double leg_w = 8.0 / scale;
  static constexpr double leg_h = 34.0 / scale;
  static constexpr double shin_w = 0.8 * leg_w;
  static constexpr double hip_lower = -0.8, hip_upper = 1.1;
  static constexpr double knee_lower = -1.6, knee_upper = -0.1;
  static constexpr double initial_hip = 0.05;  // legs start at -0.05 (A) and +0.05 (B) rad
  static constexpr double start_x = WalkerTerrain::step * WalkerTerrain::start_pad / 2.0;
  static constexpr double body_depth = 0.2;     // m, extrusion of the planar shapes in y
  static constexpr double terrain_depth = 1.0;  // m
  // Bullet collision margins (m), in the role of Box2D's 1 cm polygon skin: inside the leg boxes,
  // around the hull polygon and on top of the ground, where the feet rest.
  static constexpr double shape_margin = 0.01;
  static constexpr double terrain_margin = 0.01;
  static constexpr double touch_distance = 0.005;  // m between skins that counts as contact
};

// Area, centroid and second moments about the centroid of the hull polygon, by the shoelace
// formulas.
struct PolygonMoments {
  double area = 0.0, cx = 0.0, cz = 0.0;
  double ixx = 0.0, izz = 0.0;  // integral of z^2 and of x^2 over the area, about the centroid
};

inline PolygonMoments hull_polygon_moments() {
  using Spec = BipedalWalkerSpec;
  PolygonMoments m;
  double sx = 0.0, sz = 0.0, sxx = 0.0, szz = 0.0;
  const auto& p = Spec::hull_polygon_px;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x0 = p[i][0] / Spec::scale, z0 = p[i][1] / Spec::scale;
    const double x1 = p[(i + 1) % p.size()][0] / Spec::scale;
    const double z1 = p[(i + 1) % p.size()][1] / Spec::scale;
    const double cross = x0 * z1 - x1 * z0;
    m.area += cross / 2.0;
    sx += (x0 + x1) * cross / 6.0;
    sz += (z0 + z1) * cross / 6.0;
    sxx += (x0 * x0 + x0 * x1 + x1 * x1) * cross / 12.0;
    szz += (z0 * z0 + z0 * z1 + z1 * z1) * cross / 12.0;
  }
  if (m.area < 0.0) {  // clockwise vertices: every sum above has the opposite sign
    m.area = -m.area;
    sx = -sx, sz = -sz, sxx = -sxx, szz = -szz;
  }
  m.cx = sx / m.area;
  m.cz = sz / m.area;
  m.izz = sxx - m.area * m.cx * m.cx;
  m.ixx = szz - m.area * m.cz * m.cz;
  return m;
}

// Link indices of the multibody.
enum WalkerLink : int { slider_x = 0, slider_z, hull, thigh_a, shin_a, thigh_b, shin_b, count };

// Collision filter groups: the body collides with the ground only, as in BipedalWalker.
inline constexpr int ground_group = 1;
inline constexpr int body_group = 2;

// One episode's bodies in the walker's persistent world: the terrain, the multibody, its
// colliders, motors and limits. The destructor takes them all out of the world again and resets
// the broadphase, so that the next episode starts from the same (empty) world state as the first.
struct WalkerEpisode {
  WalkerEpisode(const WalkerConfig& config, btMultiBodyDynamicsWorld& world,
                btCollisionShape& hull_shape, btCollisionShape& thigh_shape,
                btCollisionShape& shin_shape, const WalkerTerrain& terrain);
  WalkerEpisode(const WalkerEpisode&) = delete;
  WalkerEpisode& operator=(const WalkerEpisode&) = delete;
  ~WalkerEpisode();

  btMultiBodyDynamicsWorld& world;
  std::vector<double> terrain_grid;  // two identical rows of heights, the heightfield's data
  std::unique_ptr<btHeightfieldTerrainShape> terrain_shape;
  btCollisionObject terrain_object;
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;  // hull, thigh/shin A, B
  std::array<std::unique_ptr<btMultiBodyJointMotor>, 4> motors;
  std::array<std::unique_ptr<SpeculativeJointLimit>, 4> limits;
};

inline constexpr std::array<int, 4> motor_links{thigh_a, shin_a, thigh_b, shin_b};

inline WalkerEpisode::WalkerEpisode(const WalkerConfig& config,
                                    btMultiBodyDynamicsWorld& physics_world,
                                    btCollisionShape& hull_shape, btCollisionShape& thigh_shape,
                                    btCollisionShape& shin_shape, const WalkerTerrain& terrain)
    : world(physics_world) {
  using Spec = BipedalWalkerSpec;

  // Ground: a heightfield two rows deep in y; Bullet centres it on its bounding box.
  const int columns = WalkerTerrain::point_count;
  terrain_grid.resize(2 * static_cast<std::size_t>(columns));
  for (int row = 0; row < 2; ++row)
    for (int i = 0; i < columns; ++i)
      terrain_grid[static_cast<std::size_t>(row * columns + i)] =
          terrain.heights[static_cast<std::size_t>(i)];
  const double low = terrain.min_height() - 0.1, high = terrain.max_height() + 0.1;
  terrain_shape = std::make_unique<btHeightfieldTerrainShape>(columns, 2, terrain_grid.data(), low,
                                                              high, 2, false);
  terrain_shape->setLocalScaling(btVector3(WalkerTerrain::step, Spec::terrain_depth, 1.0));
  terrain_shape->setMargin(Spec::terrain_margin);
  btTransform terrain_pose;
  terrain_pose.setIdentity();
  terrain_pose.setOrigin(btVector3(terrain.length() / 2.0, 0.0, (low + high) / 2.0));
  terrain_object.setCollisionShape(terrain_shape.get());
  terrain_object.setWorldTransform(terrain_pose);
  terrain_object.setFriction(1.0);  // the pair frictions live on the body colliders
  terrain_object.setRestitution(0.0);
  world.addCollisionObject(&terrain_object, ground_group, body_group);

  // Masses and inertias: Box2D's planar ones (density x area, polar moment) about the pitch axis.
  const PolygonMoments hull_moments = hull_polygon_moments();
  const double hull_mass = Spec::hull_density * hull_moments.area;
  const double depth2 = Spec::body_depth * Spec::body_depth;
  const btVector3 hull_inertia(
      hull_mass * (hull_moments.ixx / hull_moments.area + depth2 / 12.0),
      hull_mass * (hull_moments.ixx + hull_moments.izz) / hull_moments.area,
      hull_mass * (hull_moments.izz / hull_moments.area + depth2 / 12.0));
  const auto box_inertia = [&](double mass, double width, double height) {
    return btVector3(mass * (depth2 + height * height) / 12.0,
                     mass * (width * width + height * height) / 12.0,
                     mass * (width * width + depth2) / 12.0);
  };
  const double thigh_mass = Spec::leg_density * Spec::leg_w * Spec::leg_h;
  const double shin_mass = Spec::leg_density * Spec::shin_w * Spec::leg_h;
  const btVector3 thigh_inertia = box_inertia(thigh_mass, Spec::leg_w, Spec::leg_h);
  const btVector3 shin_inertia = box_inertia(shin_mass, Spec::shin_w, Spec::leg_h);

  const btVector3 zero(0, 0, 0);
  const btVector3 pitch_axis(0, -1, 0);
  const btQuaternion aligned = btQuaternion::getIdentity();
  const btVector3 hip_offset(-hull_moments.cx, 0.0, Spec::leg_down - hull_moments.cz);
  const btVector3 half_leg_down(0, 0, -Spec::leg_h / 2.0);
  body = std::make_unique<btMultiBody>(count, 0.0, zero, true, false);
  // The two sliders are massless: the articulated inertia of what hangs below them carries them.
  body->setupPrismatic(slider_x, 0.0, zero, -1, aligned, btVector3(1, 0, 0), zero, zero, true);
  body->setupPrismatic(slider_z, 0.0, zero, slider_x, aligned, btVector3(0, 0, 1), zero, zero,
                       true);
  body->setupRevolute(hull, hull_mass, hull_inertia, slider_z, aligned, pitch_axis, zero, zero,
                      true);
  for (const auto [thigh, shin] :
       {std::array{int{thigh_a}, int{shin_a}}, std::array{int{thigh_b}, int{shin_b}}}) {
    body->setupRevolute(thigh, thigh_mass, thigh_inertia, hull, aligned, pitch_axis, hip_offset,
                        half_leg_down, true);
    body->setupRevolute(shin, shin_mass, shin_inertia, thigh, aligned, pitch_axis, half_leg_down,
                        half_leg_down, true);
  }
  body->finalizeMultiDof();
  body->setLinearDamping(0.0);  // Bullet's default 0.04 has no counterpart in Box2D
  body->setAngularDamping(0.0);
  body->setHasSelfCollision(false);

  // Initial pose: hull level, legs at +-0.05 rad, knees at their upper limit, feet on the start
  // pad.
  const std::array<double, 4> joints{-Spec::initial_hip, Spec::knee_upper, Spec::initial_hip,
                                     Spec::knee_upper};
  double lowest_foot = 0.0;  // relative to the hull origin
  for (int leg = 0; leg < 2; ++leg) {
    const double thigh_angle = joints[static_cast<std::size_t>(2 * leg)];
    const double shin_angle = thigh_angle + joints[static_cast<std::size_t>(2 * leg + 1)];
    const double knee_z = Spec::leg_down - Spec::leg_h * std::cos(thigh_angle);
    for (const double side : {-0.5, 0.5}) {
      const double corner_z =
          knee_z + side * Spec::shin_w * std::sin(shin_angle) - Spec::leg_h * std::cos(shin_angle);
      lowest_foot = std::fmin(lowest_foot, corner_z);
    }
  }
  // Bullet only looks for contacts within the ground's skin: sink the lowest corner 2 mm into it,
  // so that both feet, whose lowest corners differ by a millimetre, start in contact.
  const double origin_z =
      terrain.height_at(Spec::start_x) + Spec::terrain_margin - 0.002 - lowest_foot;
  body->setJointPos(slider_x, Spec::start_x + hull_moments.cx);
  body->setJointPos(slider_z, origin_z + hull_moments.cz);
  body->setJointPos(hull, 0.0);
  for (std::size_t j = 0; j < motor_links.size(); ++j) body->setJointPos(motor_links[j], joints[j]);

  const auto add_collider = [&](int link, btCollisionShape& shape, double friction) {
    auto collider = std::make_unique<btMultiBodyLinkCollider>(body.get(), link);
    collider->setCollisionShape(&shape);
    collider->setFriction(friction);
    collider->setRestitution(0.0);
    body->getLink(link).m_collider = collider.get();
    colliders.push_back(std::move(collider));
  };
  const double hull_pair_friction = std::sqrt(config.ground_friction * config.hull_friction);
  const double leg_pair_friction = std::sqrt(config.ground_friction * config.leg_friction);
  add_collider(hull, hull_shape, hull_pair_friction);
  add_collider(thigh_a, thigh_shape, leg_pair_friction);
  add_collider(shin_a, shin_shape, leg_pair_friction);
  add_collider(thigh_b, thigh_shape, leg_pair_friction);
  add_collider(shin_b, shin_shape, leg_pair_friction);
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
  body->forwardKinematics(world_to_local, local_origin);
  body->updateCollisionObjectWorldTransforms(world_to_local, local_origin);

  world.addMultiBody(body.get());
  for (auto& collider : colliders)
    world.addCollisionObject(collider.get(), body_group, ground_group);
  const std::array<double, 4> lower{Spec::hip_lower, Spec::knee_lower, Spec::hip_lower,
                                    Spec::knee_lower};
  const std::array<double, 4> upper{Spec::hip_upper, Spec::knee_upper, Spec::hip_upper,
                                    Spec::knee_upper};
  for (std::size_t j = 0; j < motor_links.size(); ++j) {
    motors[j] = std::make_unique<btMultiBodyJointMotor>(body.get(), motor_links[j], 0.0, 0.0);
    limits[j] =
        std::make_unique<SpeculativeJointLimit>(body.get(), motor_links[j], lower[j], upper[j]);
    motors[j]->finalizeMultiDof();  // now, in reset, rather than allocating in the first step
    limits[j]->finalizeMultiDof();
    world.addMultiBodyConstraint(motors[j].get());
    world.addMultiBodyConstraint(limits[j].get());
  }
  // Fill the contact manifolds so that the first observation already reports the feet down.
  world.performDiscreteCollisionDetection();
}

inline WalkerEpisode::~WalkerEpisode() {
  for (std::size_t j = 0; j < motors.size(); ++j) {
    world.removeMultiBodyConstraint(limits[j].get());
    world.removeMultiBodyConstraint(motors[j].get());
  }
  for (auto& collider : colliders) world.removeCollisionObject(collider.get());
  world.removeMultiBody(body.get());
  world.removeCollisionObject(&terrain_object);
  // With no proxies left this restores a fresh tree and fresh proxy ids.
  world.getBroadphase()->resetPool(world.getDispatcher());
}

// Everything Bullet the walker owns, in one allocation so that the Walker stays cheaply movable.
// The world, dispatcher and solver live as long as the walker: their arrays, once grown, are
// reused by every episode, so steps do not allocate. Members are declared so that their reverse
// order tears the world down before what it references.
struct WalkerPhysics {
  explicit WalkerPhysics(const WalkerConfig& config)
      : collision_configuration(small_collision_pools(32)),  // five body-ground pairs
        hull_shape(),
        thigh_shape(thigh_half()),
        shin_shape(shin_half()),
        dispatcher(&collision_configuration),
        world(&dispatcher, &broadphase, &solver, &collision_configuration) {
    using Spec = BipedalWalkerSpec;
    world.setGravity(btVector3(0, 0, -config.gravity));
    world.getSolverInfo().m_numIterations = config.solver_iterations;
    // Bullet's split impulse drops the position correction of joint limits violated by more than
    // its threshold (multibody constraints have no split pass): plain Baumgarte instead.
    world.getSolverInfo().m_splitImpulse = false;
    // Box (two independent rows) instead of Bullet's implicit cone friction: in the plane the
    // second direction is y and carries no load, so the box is exact Coulomb friction there, and
    // the coupled cone rows converged slower (joint-limit violation p99 0.042 -> 0.027 rad at
    // 100 Hz physics) and cost ~7 % more per step.
    world.getSolverInfo().m_solverMode |= SOLVER_DISABLE_IMPLICIT_CONE_FRICTION;
    const PolygonMoments moments = hull_polygon_moments();
    for (const double y : {-Spec::body_depth / 2.0, Spec::body_depth / 2.0})
      for (const auto& p : Spec::hull_polygon_px)
        hull_shape.addPoint(
            btVector3(p[0] / Spec::scale - moments.cx, y, p[1] / Spec::scale - moments.cz), false);
    hull_shape.recalcLocalAabb();
    hull_shape.setMargin(Spec::shape_margin);   // added outside the polygon
    thigh_shape.setMargin(Spec::shape_margin);  // taken from inside the boxes
    shin_shape.setMargin(Spec::shape_margin);
  }

  static btVector3 thigh_half() {
    using Spec = BipedalWalkerSpec;
    return btVector3(Spec::leg_w / 2.0, Spec::body_depth / 2.0, Spec::leg_h / 2.0);
  }
  static btVector3 shin_half() {
    using Spec = BipedalWalkerSpec;
    return btVector3(Spec::shin_w / 2.0, Spec::body_depth / 2.0, Spec::leg_h / 2.0);
  }

  btDefaultCollisionConfiguration collision_configuration;
  btConvexHullShape hull_shape;
  btBoxShape thigh_shape;
  btBoxShape shin_shape;
  btCollisionDispatcher dispatcher;
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world;
  std::unique_ptr<WalkerEpisode> episode;
};

}  // namespace detail

}  // namespace nasrl::env::bullet
