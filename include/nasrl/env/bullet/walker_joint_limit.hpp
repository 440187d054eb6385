#pragma once
// The walker's joint limits (walker_body.hpp): a btMultiBodyJointLimitConstraint that adds its
// rows before a limit is reached, as Box2D's limits do.

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>

#include <cmath>

namespace nasrl::env::bullet::detail {

// btMultiBodyJointLimitConstraint adds its rows only once a limit is already violated, so a
// joint that reaches its limit during a step (a foot landing on a straight knee) overshoots by up
// to v dt first. This one also adds a row when the joint may reach the limit within the step,
// speculative as Box2D's limits are: the joint may close at most the remaining gap; a violation
// is pushed out with a Baumgarte factor of `violation_erp` (Bullet's 0.2 left p99 violations
// of 0.027 rad at 100 Hz physics; 0.8 leaves 0.011).
class SpeculativeJointLimit final : public btMultiBodyJointLimitConstraint {
 public:
  static constexpr double reach_margin = 0.05;  // rad beyond v dt within which a row is added
  static constexpr double violation_erp = 0.8;  // fraction of a violation removed per step

  using btMultiBodyJointLimitConstraint::btMultiBodyJointLimitConstraint;

  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override {
    if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
    const double q = m_bodyA->getJointPos(m_linkA);
    const double qdot = m_bodyA->getJointVel(m_linkA);
    const double dt = info.m_timeStep;
    setPosition(0, q - m_lowerBound);
    setPosition(1, m_upperBound - q);
    const btMultibodyLink& link = m_bodyA->getLink(m_linkA);
    const btVector3 axis =
        quatRotate(link.m_cachedWorldTransform.getRotation(), link.m_axes[0].m_topVec);
    for (int row = 0; row < 2; ++row) {
      const double gap = getPosition(row);
      const double closing_speed = row == 0 ? -qdot : qdot;
      if (gap > std::fmax(closing_speed, 0.0) * dt + reach_margin) continue;
      btMultiBodySolverConstraint& constraint = rows.expandNonInitializing();
      constraint.m_orgConstraint = this;
      constraint.m_orgDofIndex = row;
      constraint.m_multiBodyA = m_bodyA;
      constraint.m_multiBodyB = m_bodyB;
      const btVector3 none(0, 0, 0);
      const double relative_velocity =
          fillMultiBodyConstraint(constraint, data, jacobianA(row), jacobianB(row), none, none,
                                  none, none, 0.0, info, 0.0, m_maxAppliedImpulse);
      const double direction = row == 0 ? 1.0 : -1.0;
      constraint.m_contactNormal1.setZero();
      constraint.m_contactNormal2.setZero();
      constraint.m_relpos1CrossNormal = direction * axis;
      constraint.m_relpos2CrossNormal = -direction * axis;
      const double target_velocity = gap >= 0.0 ? -gap / dt : -gap * violation_erp / dt;
      constraint.m_rhs = (target_velocity - relative_velocity) * constraint.m_jacDiagABInv;
      constraint.m_rhsPenetration = 0.0;
    }
  }
};

}  // namespace nasrl::env::bullet::detail
