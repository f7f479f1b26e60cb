//! The linear source of knowledge of Eq. 5, with optional offsets, |x| terms and branches.
//!
//! `a = K x + K_abs |x| + offset` with `x = [rho, gamma, phi]` (mm, deg, deg) and `a` the
//! source's action vector (`[vx, vy, vtheta]` in mm/s, mm/s, deg/s). A branch selects another
//! gain set when its condition holds on the observation; the first matching branch wins,
//! else the default gains apply. The output is clipped into each agent's action range by
//! the caller ([`crate::transfer`]).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Row-major 3x3 matrix (how gains read in a TOML file).
pub type Rows = [[f64; 3]; 3];

/// One gain set of Eq. 5.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gains {
    /// K over `[rho, gamma, phi]`, row `i` gives output `i` (mm/s per mm, mm/s per deg, ...).
    pub k: Rows,
    /// Gains over `[|rho|, |gamma|, |phi|]` (zero unless needed, e.g. dribbling's vx).
    pub k_abs: Rows,
    /// Constant term per output (e.g. kicking vx = 120 mm/s).
    pub offset: [f64; 3],
}

impl Gains {
    /// `K x + K_abs |x| + offset`.
    pub fn apply(&self, x: Vector3<f64>) -> Vector3<f64> {
        let k = Matrix3::from_fn(|i, j| self.k[i][j]);
        let ka = Matrix3::from_fn(|i, j| self.k_abs[i][j]);
        k * x + ka * x.abs() + Vector3::from(self.offset)
    }

    fn is_finite(&self) -> bool {
        self.k
            .iter()
            .chain(&self.k_abs)
            .flatten()
            .chain(&self.offset)
            .all(|v| v.is_finite())
    }
}

/// The observation component a condition tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceVar {
    /// Robot-ball distance (mm), observation 0.
    Rho,
    /// Ball bearing (deg), observation 1.
    Gamma,
    /// Robot-ball-target angle (deg), observation 2.
    Phi,
    /// Ball-target distance (mm), observation 3.
    Psi,
}

/// `var < value` (or `|var| < value` when `abs`), or its negation with `greater`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Tested component.
    pub var: SourceVar,
    /// Threshold, in the component's unit.
    pub value: f64,
    /// Test `|var|` instead of `var`.
    #[serde(default)]
    pub abs: bool,
    /// Test `>=` instead of `<`.
    #[serde(default)]
    pub greater: bool,
}

impl Condition {
    /// `rho < value`.
    pub fn rho_below(value: f64) -> Self {
        Self {
            var: SourceVar::Rho,
            value,
            abs: false,
            greater: false,
        }
    }

    fn holds(&self, obs: &[f64]) -> bool {
        let i = self.var as usize;
        let v = obs.get(i).copied().unwrap_or(0.0);
        let v = if self.abs { v.abs() } else { v };
        (v < self.value) != self.greater
    }
}

/// A gain set used where its condition holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Branch {
    /// When this branch applies.
    pub when: Condition,
    /// Its gains.
    pub gains: Gains,
}

/// The linear source of Eq. 5.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearSource {
    /// Branches tried in order.
    #[serde(default)]
    pub branches: Vec<Branch>,
    /// Gains where no branch applies.
    pub default: Gains,
    /// `[min, max]` of rho, gamma and phi, clipped before the gains and branches see them
    /// (the authors' code feeds its sources the learners' clipped state); none: unclipped.
    #[serde(default)]
    pub input_clip: Option<[[f64; 2]; 3]>,
}

/// The learners' kicking state box `[rho mm, gamma deg, phi deg]`, which the authors' code
/// clips every observation to before the source and the features see it.
pub const KICKING_STATE_BOX: [[f64; 2]; 3] = [[0.0, 800.0], [-70.0, 70.0], [-90.0, 90.0]];

impl LinearSource {
    /// The source action for an observation `[rho, gamma, phi, ...]` (clipped first when
    /// [`Self::input_clip`] says so).
    pub fn action(&self, obs: &[f64]) -> Vector3<f64> {
        let mut o = [0.0; 4];
        let n = obs.len().min(4);
        o[..n].copy_from_slice(&obs[..n]);
        if let Some(bounds) = &self.input_clip {
            for (v, [lo, hi]) in o.iter_mut().zip(bounds) {
                *v = v.clamp(*lo, *hi);
            }
        }
        let g = self
            .branches
            .iter()
            .find(|b| b.when.holds(&o[..n]))
            .map_or(&self.default, |b| &b.gains);
        g.apply(Vector3::new(o[0], o[1], o[2]))
    }

    /// True when every number is finite (and every input clip a finite `[min, max]` with
    /// `min <= max`, which the clip needs).
    pub fn is_finite(&self) -> bool {
        let clip_ok = self.input_clip.is_none_or(|c| {
            c.iter()
                .all(|[lo, hi]| lo.is_finite() && hi.is_finite() && lo <= hi)
        });
        clip_ok
            && self.default.is_finite()
            && self
                .branches
                .iter()
                .all(|b| b.gains.is_finite() && b.when.value.is_finite())
    }

    fn kick_far() -> Gains {
        Gains {
            k: [[0.0; 3], [0.0, 0.0, -0.1], [0.0, 1.0, 0.0]],
            offset: [120.0, 0.0, 0.0],
            ..Gains::default()
        }
    }

    /// Kicking SrcHQ: if rho < 100 then vx = 120, vy = -0.9 phi, vth = -phi; else
    /// vx = 120, vy = -0.1 phi, vth = gamma.
    pub fn kicking_hq() -> Self {
        let near = Gains {
            k: [[0.0; 3], [0.0, 0.0, -0.9], [0.0, 0.0, -1.0]],
            offset: [120.0, 0.0, 0.0],
            ..Gains::default()
        };
        Self {
            branches: vec![Branch {
                when: Condition::rho_below(100.0),
                gains: near,
            }],
            default: Self::kick_far(),
            input_clip: Some(KICKING_STATE_BOX),
        }
    }

    /// Kicking SrcLQ: always vx = 120, vy = -0.1 phi, vth = gamma.
    pub fn kicking_lq() -> Self {
        Self {
            branches: Vec::new(),
            default: Self::kick_far(),
            input_clip: Some(KICKING_STATE_BOX),
        }
    }

    /// Dribbling: vx = 1.3 rho - 0.5|gamma| - 0.5|phi|, vy = -9 phi, vth = 5 (gamma - 0.4 phi).
    pub fn dribbling() -> Self {
        let default = Gains {
            k: [[1.3, 0.0, 0.0], [0.0, 0.0, -9.0], [0.0, 5.0, -2.0]],
            k_abs: [[0.0, -0.5, -0.5], [0.0; 3], [0.0; 3]],
            offset: [0.0; 3],
        };
        Self {
            branches: Vec::new(),
            default,
            input_clip: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reversed_or_nan_input_clip_is_not_a_valid_source() {
        let mut s = LinearSource::kicking_hq();
        assert!(s.is_finite());
        s.input_clip = Some([[0.0, 800.0], [70.0, -70.0], [-90.0, 90.0]]);
        assert!(!s.is_finite());
        s.input_clip = Some([[0.0, f64::NAN], [-70.0, 70.0], [-90.0, 90.0]]);
        assert!(!s.is_finite());
    }

    #[test]
    fn kicking_sources() {
        let hq = LinearSource::kicking_hq();
        let lq = LinearSource::kicking_lq();
        let near = [50.0, 10.0, 20.0, 1500.0];
        let far = [500.0, 10.0, 20.0, 1500.0];
        assert_eq!(hq.action(&near), Vector3::new(120.0, -18.0, -20.0));
        assert_eq!(hq.action(&far), Vector3::new(120.0, -2.0, 10.0));
        assert_eq!(lq.action(&near), Vector3::new(120.0, -2.0, 10.0));
        assert_eq!(lq.action(&far), hq.action(&far));
    }

    #[test]
    fn dribbling_source_abs_terms() {
        let s = LinearSource::dribbling();
        let a = s.action(&[100.0, -10.0, 4.0, 0.0]);
        let want = Vector3::new(130.0 - 5.0 - 2.0, -36.0, 5.0 * (-10.0 - 1.6));
        assert!((a - want).norm() < 1e-12, "{a}");
        let greater = Condition {
            var: SourceVar::Phi,
            value: 3.0,
            abs: true,
            greater: true,
        };
        assert!(greater.holds(&[0.0, 0.0, -4.0]) && !greater.holds(&[0.0, 0.0, 2.0]));
    }

    #[test]
    fn toml_round_trip() {
        let s = LinearSource::kicking_hq();
        let text = toml::to_string(&s).unwrap();
        let back: LinearSource = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
        assert!(toml::from_str::<LinearSource>("default = {}\nbogus = 1").is_err());
    }
}
