//! Discrete action sets over a continuous range, and the joint action set of the CRL baseline.

use serde::{Deserialize, Serialize};

/// `count` evenly spaced actions from `min` to `max` inclusive (units of the commanded
/// quantity: mm/s, deg/s, or a unitless force for the mountain car).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionSet {
    /// Smallest action value.
    pub min: f64,
    /// Largest action value (equal to `min` when `count == 1`).
    pub max: f64,
    /// Number of discrete actions, at least 1 (kicking vx: 16).
    pub count: usize,
}

impl Default for ActionSet {
    /// The mountain car's {-1, 0, 1}.
    fn default() -> Self {
        Self {
            min: -1.0,
            max: 1.0,
            count: 3,
        }
    }
}

impl ActionSet {
    /// An action set; see the field docs.
    pub fn new(min: f64, max: f64, count: usize) -> Self {
        Self { min, max, count }
    }

    /// True when the set is usable: finite bounds, `min <= max`, `count >= 1`, and
    /// `min < max` whenever `count > 1`.
    pub fn is_valid(&self) -> bool {
        self.min.is_finite()
            && self.max.is_finite()
            && self.count >= 1
            && (self.min < self.max || (self.count == 1 && self.min == self.max))
    }

    /// Distance between neighbouring actions (0 for a single action).
    pub fn step(&self) -> f64 {
        if self.count <= 1 {
            0.0
        } else {
            (self.max - self.min) / (self.count - 1) as f64
        }
    }

    /// Width of the range, `max - min` (the NeASh `range`).
    pub fn range(&self) -> f64 {
        self.max - self.min
    }

    /// The value of action `i` (clamped to the last action).
    pub fn value(&self, i: usize) -> f64 {
        let i = i.min(self.count.saturating_sub(1));
        if i + 1 == self.count {
            self.max
        } else {
            self.min + self.step() * i as f64
        }
    }

    /// `v` clipped into `[min, max]`; NaN maps to `min`.
    pub fn clip(&self, v: f64) -> f64 {
        if v.is_nan() {
            self.min
        } else {
            v.clamp(self.min, self.max)
        }
    }

    /// Index of the action nearest to `v` (clipped first; halves round away from zero).
    pub fn nearest(&self, v: f64) -> usize {
        if self.count <= 1 {
            return 0;
        }
        let u = ((self.clip(v) - self.min) / self.step()).round();
        (u as usize).min(self.count - 1)
    }
}

/// The joint action set of a centralized learner: the Cartesian product of per-dimension sets.
///
/// Joint index `j = ((i0 * n1) + i1) * n2 + i2 ...`: the first dimension varies slowest.
#[derive(Clone, Debug, PartialEq)]
pub struct JointActions {
    sets: Vec<ActionSet>,
    len: usize,
}

impl JointActions {
    /// The product of `sets`; `None` if it is empty or its size overflows `usize`.
    pub fn new(sets: &[ActionSet]) -> Option<Self> {
        if sets.is_empty() {
            return None;
        }
        let len = sets
            .iter()
            .try_fold(1usize, |n, s| n.checked_mul(s.count))?;
        Some(Self {
            sets: sets.to_vec(),
            len,
        })
    }

    /// Number of joint actions (kicking: 16 * 15 * 17 = 4080).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a joint set has at least one action.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The per-dimension sets.
    pub fn sets(&self) -> &[ActionSet] {
        &self.sets
    }

    /// Joint index of per-dimension indices (`None` if a length or an index is out of range).
    pub fn joint(&self, indices: &[usize]) -> Option<usize> {
        if indices.len() != self.sets.len() {
            return None;
        }
        let mut j = 0;
        for (&i, s) in indices.iter().zip(&self.sets) {
            if i >= s.count {
                return None;
            }
            j = j * s.count + i;
        }
        Some(j)
    }

    /// Writes the per-dimension indices of joint index `j` into `out` (one per dimension).
    pub fn split(&self, mut j: usize, out: &mut [usize]) {
        for (o, s) in out.iter_mut().zip(&self.sets).rev() {
            *o = j % s.count;
            j /= s.count;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_and_nearest() {
        let vx = ActionSet::new(0.0, 120.0, 16);
        assert_eq!(vx.step(), 8.0);
        assert_eq!(vx.value(0), 0.0);
        assert_eq!(vx.value(15), 120.0);
        assert_eq!(vx.value(3), 24.0);
        assert_eq!(vx.nearest(27.9), 3);
        assert_eq!(vx.nearest(28.1), 4);
        assert_eq!(vx.nearest(-50.0), 0);
        assert_eq!(vx.nearest(1e9), 15);
        assert_eq!(vx.nearest(f64::NAN), 0);
        for i in 0..16 {
            assert_eq!(vx.nearest(vx.value(i)), i);
        }
        assert!(!ActionSet::new(1.0, 1.0, 2).is_valid());
        assert!(ActionSet::new(1.0, 1.0, 1).is_valid());
    }

    #[test]
    fn joint_round_trip_kicking() {
        let sets = [
            ActionSet::new(0.0, 120.0, 16),
            ActionSet::new(-70.0, 70.0, 15),
            ActionSet::new(-30.0, 30.0, 17),
        ];
        let joint = JointActions::new(&sets).unwrap();
        assert_eq!(joint.len(), 4080);
        assert_eq!(16 * 15 * 17, 4080);
        let mut idx = [0usize; 3];
        let mut seen = vec![false; joint.len()];
        for (j, seen) in seen.iter_mut().enumerate() {
            joint.split(j, &mut idx);
            assert!(idx[0] < 16 && idx[1] < 15 && idx[2] < 17);
            assert_eq!(joint.joint(&idx), Some(j));
            assert!(!*seen);
            *seen = true;
        }
        assert_eq!(joint.joint(&[1, 2, 3]), Some((15 + 2) * 17 + 3));
        assert_eq!(joint.joint(&[16, 0, 0]), None);
        assert_eq!(joint.joint(&[0, 0]), None);
    }
}
