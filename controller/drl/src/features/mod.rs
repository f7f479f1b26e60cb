//! Feature maps: Gaussian RBF grids (sparse or dense, [`RbfGrid`] in `rbf.rs`) and tabular
//! grids, behind [`FeatureMap`]; here the configuration, the active set and the tabular grid.
//!
//! A feature map turns a state vector into the list of its active features `(j, phi_j)`
//! ([`ActiveSet`]). Q for all actions is then `sum_j phi_j * row_j` over that list.

use serde::{Deserialize, Serialize};
use shortest::Shortest;

mod rbf;

pub use rbf::RbfGrid;
use rbf::Scratch;

/// One axis of a grid: `count` cores (RBF) or cells (tabular) over `[min, max]`, in the
/// unit of the state variable (mm, deg, ...).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Lower bound of the box (first core centre / left edge of the first cell).
    pub min: f64,
    /// Upper bound of the box (last core centre / right edge of the last cell).
    pub max: f64,
    /// Cores or cells on this axis, at least 1 (kicking rho: 15).
    pub count: usize,
}

impl Default for Axis {
    fn default() -> Self {
        Self {
            min: 0.0,
            max: 1.0,
            count: 2,
        }
    }
}

impl Axis {
    /// An axis; see the field docs.
    pub fn new(min: f64, max: f64, count: usize) -> Self {
        Self { min, max, count }
    }

    fn is_valid(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.count >= 1 && self.min < self.max
    }
}

/// Default sparse radius, in spacings (Euclidean); why: [`RbfGrid`].
pub const DEFAULT_RADIUS: f64 = 2.25;

/// Which cores an RBF grid evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Support {
    /// Only cores within `radius` spacings of the state, Euclidean: `sum_d ((x_d - c_d) /
    /// h_d)^2 <= radius^2`.
    Sparse {
        /// Truncation radius in spacings, Euclidean ([`DEFAULT_RADIUS`] for sigma = 0.5
        /// spacing).
        radius: f64,
    },
    /// Every core (to check that truncation is harmless; slow).
    Dense,
}

impl Default for Support {
    fn default() -> Self {
        Support::Sparse {
            radius: DEFAULT_RADIUS,
        }
    }
}

/// A Gaussian RBF grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfConfig {
    /// Axes, one per state component the agent sees.
    pub axes: Vec<Axis>,
    /// Gaussian width in spacings (default 0.5: half the spacing).
    #[serde(default = "default_sigma")]
    pub sigma: f64,
    /// Normalise the features to sum 1 (default true, as in the authors' code).
    #[serde(default = "default_true")]
    pub normalised: bool,
    /// Sparse (default, radius [`DEFAULT_RADIUS`] spacings, Euclidean) or dense evaluation.
    #[serde(default)]
    pub support: Support,
}

fn default_sigma() -> f64 {
    0.5
}

fn default_true() -> bool {
    true
}

/// A tabular grid: one active feature (the cell containing the state), value 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TabularConfig {
    /// Axes; `count` is the number of cells.
    pub axes: Vec<Axis>,
}

/// The feature map of one learner, as configured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FeatureConfig {
    /// Gaussian RBF grid.
    Rbf(RbfConfig),
    /// Tabular grid.
    Tabular(TabularConfig),
}

impl FeatureConfig {
    /// An RBF grid with the defaults (sigma half a spacing, normalised, sparse radius
    /// [`DEFAULT_RADIUS`]).
    pub fn rbf(axes: Vec<Axis>) -> Self {
        FeatureConfig::Rbf(RbfConfig {
            axes,
            sigma: default_sigma(),
            normalised: true,
            support: Support::default(),
        })
    }

    /// The axes, whatever the kind.
    pub fn axes(&self) -> &[Axis] {
        match self {
            FeatureConfig::Rbf(c) => &c.axes,
            FeatureConfig::Tabular(c) => &c.axes,
        }
    }

    /// Checks the configuration; `Err` names the offending part.
    pub fn validate(&self) -> Result<(), String> {
        let axes = self.axes();
        if axes.is_empty() {
            return Err("no axes".into());
        }
        if let Some(i) = axes.iter().position(|a| !a.is_valid()) {
            return Err(format!("axis {i} is invalid: {:?}", axes[i]));
        }
        if self.n_features().is_none() {
            return Err("too many features".into());
        }
        if let FeatureConfig::Rbf(c) = self {
            if !(c.sigma.is_finite() && c.sigma > 0.0) {
                return Err(format!("sigma must be > 0, got {}", Shortest(c.sigma)));
            }
            if let Support::Sparse { radius } = c.support {
                if !(radius.is_finite() && radius > 0.0) {
                    return Err(format!("radius must be > 0, got {}", Shortest(radius)));
                }
            }
        }
        Ok(())
    }

    /// Number of features (`None` on overflow or beyond `u32`).
    pub fn n_features(&self) -> Option<usize> {
        let n = self
            .axes()
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.count))?;
        (n <= u32::MAX as usize).then_some(n)
    }

    /// Builds the feature map (call [`validate`](Self::validate) first).
    pub fn build(&self) -> Features {
        match self {
            FeatureConfig::Rbf(c) => Features::Rbf(RbfGrid::new(c.clone())),
            FeatureConfig::Tabular(c) => Features::Tabular(TabularGrid {
                axes: c.axes.clone(),
            }),
        }
    }
}

/// The active features of a state: indices and values (structure of arrays), plus scratch.
///
/// Equality compares the features and `norm` only, not the scratch.
#[derive(Clone, Debug)]
pub struct ActiveSet {
    /// Feature indices (row-major over the axes: the first axis varies slowest).
    pub idx: Vec<u32>,
    /// Feature values, normalised when the map is.
    pub phi: Vec<f64>,
    /// What the raw activations were divided by (their sum over the kept cores), 1 when the
    /// map does not normalise: the raw activation of feature `k` is `phi[k] * norm`.
    pub norm: f64,
    scratch: Scratch,
}

impl Default for ActiveSet {
    fn default() -> Self {
        Self {
            idx: Vec::new(),
            phi: Vec::new(),
            norm: 1.0,
            scratch: Scratch::default(),
        }
    }
}

impl PartialEq for ActiveSet {
    fn eq(&self, other: &Self) -> bool {
        self.idx == other.idx && self.phi == other.phi && self.norm == other.norm
    }
}

impl ActiveSet {
    /// Number of active features.
    pub fn len(&self) -> usize {
        self.idx.len()
    }

    /// True when no feature is active.
    pub fn is_empty(&self) -> bool {
        self.idx.is_empty()
    }

    /// Replaces the contents with `(idx, phi)` pairs divided by `norm` (1: not normalised).
    pub fn set(&mut self, idx: &[u32], phi: &[f64], norm: f64) {
        self.idx.clear();
        self.idx.extend_from_slice(idx);
        self.phi.clear();
        self.phi.extend_from_slice(phi);
        self.norm = norm;
    }
}

/// A map from state vectors to active features.
pub trait FeatureMap {
    /// Total number of features.
    fn n_features(&self) -> usize;
    /// Number of state components expected.
    fn dims(&self) -> usize;
    /// Writes the active features of `x` (length [`dims`](Self::dims), finite) into `out`.
    fn active(&self, x: &[f64], out: &mut ActiveSet);
}

/// A tabular grid: the state's cell is the one active feature, with value 1.
#[derive(Clone, Debug, PartialEq)]
pub struct TabularGrid {
    axes: Vec<Axis>,
}

impl FeatureMap for TabularGrid {
    fn n_features(&self) -> usize {
        self.axes.iter().map(|a| a.count).product()
    }

    fn dims(&self) -> usize {
        self.axes.len()
    }

    fn active(&self, x: &[f64], out: &mut ActiveSet) {
        let mut j = 0u32;
        for (a, &xd) in self.axes.iter().zip(x) {
            let u = (xd.clamp(a.min, a.max) - a.min) / (a.max - a.min) * a.count as f64;
            let cell = (u.floor() as usize).min(a.count - 1);
            j = j * a.count as u32 + cell as u32;
        }
        out.set(&[j], &[1.0], 1.0);
    }
}

/// A built feature map of either kind.
#[derive(Clone, Debug, PartialEq)]
pub enum Features {
    /// Gaussian RBF grid.
    Rbf(RbfGrid),
    /// Tabular grid.
    Tabular(TabularGrid),
}

impl FeatureMap for Features {
    fn n_features(&self) -> usize {
        match self {
            Features::Rbf(f) => f.n_features(),
            Features::Tabular(f) => f.n_features(),
        }
    }

    fn dims(&self) -> usize {
        match self {
            Features::Rbf(f) => f.dims(),
            Features::Tabular(f) => f.dims(),
        }
    }

    fn active(&self, x: &[f64], out: &mut ActiveSet) {
        match self {
            Features::Rbf(f) => f.active(x, out),
            Features::Tabular(f) => f.active(x, out),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tabular_cells() {
        let t = FeatureConfig::Tabular(TabularConfig {
            axes: vec![Axis::new(0.0, 10.0, 5), Axis::new(-1.0, 1.0, 2)],
        })
        .build();
        assert_eq!(t.n_features(), 10);
        let mut out = ActiveSet::default();
        t.active(&[4.5, 0.5], &mut out);
        assert_eq!(
            (out.idx.as_slice(), out.phi.as_slice()),
            (&[2 * 2 + 1][..], &[1.0][..])
        );
        t.active(&[10.0, -7.0], &mut out);
        assert_eq!(out.idx, vec![4 * 2]);
        t.active(&[-3.0, 1.0], &mut out);
        assert_eq!(out.idx, vec![1]);
    }

    #[test]
    fn validation() {
        assert!(FeatureConfig::rbf(vec![]).validate().is_err());
        assert!(FeatureConfig::rbf(vec![Axis::new(1.0, 0.0, 3)])
            .validate()
            .is_err());
        assert!(FeatureConfig::rbf(vec![Axis::new(0.0, 1.0, 0)])
            .validate()
            .is_err());
        assert!(FeatureConfig::rbf(vec![Axis::new(0.0, 1.0, 3)])
            .validate()
            .is_ok());
    }
}
