//! Joint limits: position range, velocity bound, torque bounds.

use serde::{Deserialize, Serialize};

use crate::error::Constraint;

/// The limits of one joint (SI units: rad or m, rad/s or m/s, N·m or N).
///
/// Torque bounds may be asymmetric (eq. 4.20); velocity is symmetric, as in
/// the thesis' formulation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointLimit {
    /// Lower position bound.
    pub position_min: f64,
    /// Upper position bound.
    pub position_max: f64,
    /// Velocity bound: |q̇| ≤ velocity_max.
    pub velocity_max: f64,
    /// Lower torque bound (negative).
    pub torque_min: f64,
    /// Upper torque bound (positive).
    pub torque_max: f64,
}

impl JointLimit {
    /// Symmetric velocity and torque bounds with a position range.
    pub fn symmetric(position: (f64, f64), velocity_max: f64, torque_max: f64) -> Self {
        Self {
            position_min: position.0,
            position_max: position.1,
            velocity_max,
            torque_min: -torque_max,
            torque_max,
        }
    }

    /// Whether `q` lies in the position range.
    #[inline]
    pub fn contains_position(&self, q: f64) -> bool {
        (self.position_min..=self.position_max).contains(&q)
    }
}

/// A limit that makes no sense (inverted range, non-positive bound, NaN).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("joint {joint}: invalid {constraint} limit: {reason}")]
pub struct InvalidLimit {
    /// Joint index (0-based).
    pub joint: usize,
    /// Which limit.
    pub constraint: Constraint,
    /// What is wrong.
    pub reason: String,
}

/// The limits of every joint of a robot.
///
/// ```
/// use rpar_sdk::{JointLimit, Limits};
///
/// let limits = Limits::new(vec![JointLimit::symmetric((-2.7, 2.7), 1.0, 10.0); 5]).unwrap();
/// assert_eq!(limits.dof(), 5);
/// assert!(Limits::new(vec![JointLimit::symmetric((1.0, -1.0), 1.0, 10.0)]).is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Limits {
    joints: Vec<JointLimit>,
}

impl Limits {
    /// Validated limits: every range ordered, every bound finite and positive.
    pub fn new(joints: Vec<JointLimit>) -> Result<Self, InvalidLimit> {
        for (joint, l) in joints.iter().enumerate() {
            let bad = |constraint, reason: &str| InvalidLimit {
                joint,
                constraint,
                reason: reason.to_owned(),
            };
            if !(l.position_min.is_finite() && l.position_max.is_finite()) {
                return Err(bad(Constraint::Position, "range is not finite"));
            }
            if l.position_min > l.position_max {
                return Err(bad(Constraint::Position, "lower bound above upper bound"));
            }
            if !(l.velocity_max.is_finite() && l.velocity_max > 0.0) {
                return Err(bad(Constraint::Velocity, "bound must be finite and > 0"));
            }
            if !(l.torque_min.is_finite() && l.torque_max.is_finite()) {
                return Err(bad(Constraint::Torque, "bounds are not finite"));
            }
            if !(l.torque_min < 0.0 && l.torque_max > 0.0) {
                return Err(bad(
                    Constraint::Torque,
                    "bounds must satisfy torque_min < 0 < torque_max",
                ));
            }
        }
        Ok(Self { joints })
    }

    /// Number of joints.
    #[inline]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The per-joint limits.
    #[inline]
    pub fn joints(&self) -> &[JointLimit] {
        &self.joints
    }

    /// Limits of joint `j`.
    pub fn joint(&self, j: usize) -> Option<&JointLimit> {
        self.joints.get(j)
    }

    /// The first joint whose position is out of range, with its value.
    pub fn first_position_violation(&self, q: &[f64]) -> Option<(usize, f64)> {
        q.iter()
            .zip(&self.joints)
            .position(|(v, l)| !l.contains_position(*v))
            .map(|j| (j, q[j]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_each_kind_of_nonsense() {
        let ok = JointLimit::symmetric((-1.0, 1.0), 1.0, 10.0);
        let cases = [
            (
                JointLimit {
                    velocity_max: 0.0,
                    ..ok
                },
                Constraint::Velocity,
            ),
            (
                JointLimit {
                    torque_min: 1.0,
                    ..ok
                },
                Constraint::Torque,
            ),
            (
                JointLimit {
                    position_max: f64::NAN,
                    ..ok
                },
                Constraint::Position,
            ),
        ];
        for (bad, constraint) in cases {
            let err = Limits::new(vec![ok, bad]).unwrap_err();
            assert_eq!(err.joint, 1);
            assert_eq!(err.constraint, constraint);
        }
    }

    #[test]
    fn finds_position_violations() {
        let l = Limits::new(vec![JointLimit::symmetric((-1.0, 1.0), 1.0, 10.0); 3]).expect("valid");
        assert_eq!(l.first_position_violation(&[0.0, 0.5, -0.9]), None);
        assert_eq!(l.first_position_violation(&[0.0, 1.5, -1.9]), Some((1, 1.5)));
    }
}
