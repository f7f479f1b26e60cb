//! Feature maps: Gaussian RBF grids (sparse or dense) and tabular grids, behind [`FeatureMap`].
//!
//! A feature map turns a state vector into the list of its active features `(j, phi_j)`
//! ([`ActiveSet`]). Q for all actions is then `sum_j phi_j * row_j` over that list.
//!
//! RBF: cores sit on a regular grid over a box; core `k` of axis `d` is at
//! `min_d + k * h_d` with spacing `h_d = (max_d - min_d) / (count_d - 1)`. A feature is the
//! product of one-dimensional Gaussians, `phi = prod_d exp(-(x_d - c_d)^2 / (2 sigma_d^2))`,
//! with `sigma_d = sigma * h_d` (`sigma` in spacings, 0.5 by default). Normalised, the
//! features are divided by their sum, so `Q = sum(phi w) / sum(phi)` as in the authors' code;
//! the learner's gradient is then the normalised feature vector. Sparse evaluation keeps only
//! the cores within `radius` spacings of `x` on each axis (a box, not a ball); the sum in the
//! normalisation runs over the same cores. Inputs outside the box are clamped to it.
//!
//! Why `radius = 2` by default: with `sigma = 0.5` spacing, a core `k` spacings away weighs
//! `exp(-2 k^2)`. At radius 2 every core left out weighs at most `exp(-8) = 3.4e-4` of a core
//! on the state, and `sparse_matches_dense` measures a worst normalised-Q error of 3.8e-4 of
//! the weight range over 2000 random kicking states (stated tolerance 1e-3); at radius 1.5 the
//! same test gives 1.2e-2 (a left-out core can sit just beyond 1.5 spacings, weight
//! `exp(-4.5)`), so 1.5 is not harmless. Radius 2 keeps 4 or 5 cores per axis.

use serde::{Deserialize, Serialize};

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

/// Which cores an RBF grid evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Support {
    /// Only cores within `radius` spacings of the state on every axis.
    Sparse {
        /// Truncation radius in spacings (default 2 for sigma = 0.5 spacing).
        radius: f64,
    },
    /// Every core (to check that truncation is harmless; slow).
    Dense,
}

impl Default for Support {
    fn default() -> Self {
        Support::Sparse { radius: 2.0 }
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
    /// Sparse (default, radius 2 spacings) or dense evaluation.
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
    /// An RBF grid with the defaults (sigma half a spacing, normalised, sparse radius 2).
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
                return Err(format!("sigma must be > 0, got {}", c.sigma));
            }
            if let Support::Sparse { radius } = c.support {
                if !(radius.is_finite() && radius > 0.0) {
                    return Err(format!("radius must be > 0, got {radius}"));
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
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ActiveSet {
    /// Feature indices (row-major over the axes: the first axis varies slowest).
    pub idx: Vec<u32>,
    /// Feature values, normalised when the map is.
    pub phi: Vec<f64>,
    tmp_idx: Vec<u32>,
    tmp_phi: Vec<f64>,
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

    /// Replaces the contents with `(idx, phi)` pairs.
    pub fn set(&mut self, idx: &[u32], phi: &[f64]) {
        self.idx.clear();
        self.idx.extend_from_slice(idx);
        self.phi.clear();
        self.phi.extend_from_slice(phi);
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

/// A Gaussian RBF grid (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct RbfGrid {
    config: RbfConfig,
}

impl RbfGrid {
    /// The grid of a validated configuration.
    pub fn new(config: RbfConfig) -> Self {
        Self { config }
    }

    /// One-dimensional Gaussian of core `k` on `axis` at the clamped position `x` (closed form).
    pub fn gaussian(&self, axis: usize, k: usize, x: f64) -> f64 {
        let a = self.config.axes[axis];
        let (u, _) = position(&a, x);
        let d = u - k as f64;
        (-d * d / (2.0 * self.config.sigma * self.config.sigma)).exp()
    }
}

/// Position of `x` on `a` in spacings from `min` (clamped), and the spacing.
fn position(a: &Axis, x: f64) -> (f64, f64) {
    if a.count <= 1 {
        return (0.0, a.max - a.min);
    }
    let h = (a.max - a.min) / (a.count - 1) as f64;
    ((x.clamp(a.min, a.max) - a.min) / h, h)
}

impl FeatureMap for RbfGrid {
    fn n_features(&self) -> usize {
        self.config.axes.iter().map(|a| a.count).product()
    }

    fn dims(&self) -> usize {
        self.config.axes.len()
    }

    fn active(&self, x: &[f64], out: &mut ActiveSet) {
        let inv = 1.0 / (2.0 * self.config.sigma * self.config.sigma);
        out.idx.clear();
        out.phi.clear();
        out.idx.push(0);
        out.phi.push(1.0);
        let mut total = 1.0;
        for (a, &xd) in self.config.axes.iter().zip(x) {
            let (u, _) = position(a, xd);
            let last = a.count - 1;
            let (lo, hi) = match self.config.support {
                Support::Dense => (0, last),
                Support::Sparse { radius } => {
                    let lo = (u - radius).ceil().max(0.0) as usize;
                    let hi = ((u + radius).floor() as usize).min(last);
                    (lo.min(hi), hi)
                }
            };
            std::mem::swap(&mut out.idx, &mut out.tmp_idx);
            std::mem::swap(&mut out.phi, &mut out.tmp_phi);
            out.idx.clear();
            out.phi.clear();
            let mut sum = 0.0;
            for k in lo..=hi {
                let d = u - k as f64;
                let g = (-d * d * inv).exp();
                sum += g;
                for (&i, &p) in out.tmp_idx.iter().zip(&out.tmp_phi) {
                    out.idx.push(i * a.count as u32 + k as u32);
                    out.phi.push(p * g);
                }
            }
            total *= sum;
        }
        if self.config.normalised {
            let s = 1.0 / total;
            out.phi.iter_mut().for_each(|p| *p *= s);
        }
    }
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
        out.idx.clear();
        out.phi.clear();
        out.idx.push(j);
        out.phi.push(1.0);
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
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn kicking(support: Support, normalised: bool) -> RbfGrid {
        RbfGrid::new(RbfConfig {
            axes: vec![
                Axis::new(0.0, 800.0, 15),
                Axis::new(-70.0, 70.0, 11),
                Axis::new(-90.0, 90.0, 13),
            ],
            sigma: 0.5,
            normalised,
            support,
        })
    }

    #[test]
    fn rbf_matches_closed_form() {
        let g = kicking(Support::Dense, false);
        assert_eq!(g.n_features(), 2145);
        let x = [123.0, -17.0, 40.0];
        let mut out = ActiveSet::default();
        g.active(&x, &mut out);
        assert_eq!(out.len(), 2145);
        let (h0, h1, h2) = (800.0 / 14.0, 14.0, 15.0);
        for (&j, &p) in out.idx.iter().zip(&out.phi) {
            let j = j as usize;
            let (k0, k1, k2) = (j / (11 * 13), (j / 13) % 11, j % 13);
            let c = [
                k0 as f64 * h0,
                -70.0 + k1 as f64 * h1,
                -90.0 + k2 as f64 * h2,
            ];
            let s = [0.5 * h0, 0.5 * h1, 0.5 * h2];
            let e: f64 = (0..3)
                .map(|d| (x[d] - c[d]).powi(2) / (2.0 * s[d] * s[d]))
                .sum();
            assert!(
                (p - (-e).exp()).abs() <= 1e-12 * (-e).exp().max(1e-300),
                "feature {j}"
            );
        }
        // The core at (0, 0, 90) of a state sitting on it has value 1.
        g.active(&[0.0, 0.0, 90.0], &mut out);
        let j = 5 * 13 + 12;
        let p = out.phi[out.idx.iter().position(|&i| i == j).unwrap()];
        assert!((p - 1.0).abs() < 1e-15);
        // Clamping: outside the box equals the nearest face.
        let mut a = ActiveSet::default();
        let mut b = ActiveSet::default();
        g.active(&[5000.0, -300.0, 12.0], &mut a);
        g.active(&[800.0, -70.0, 12.0], &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn normalised_sums_to_one() {
        let g = kicking(Support::default(), true);
        let mut out = ActiveSet::default();
        g.active(&[400.0, 3.0, -33.0], &mut out);
        let s: f64 = out.phi.iter().sum();
        assert!((s - 1.0).abs() < 1e-12);
        // radius 2: 4 or 5 cores per axis.
        assert!(out.len() >= 64 && out.len() <= 125, "{}", out.len());
    }

    /// Sparse (default radius 2) against dense: the worst normalised Q error over random states
    /// and random weights in [-1, 1] is below 1e-3 (stated tolerance), i.e. 0.05 % of the
    /// weight range; with radius 1.5 or 1.0 it is not, which shows the test can fail.
    #[test]
    fn sparse_matches_dense() {
        let dense = kicking(Support::Dense, true);
        let sparse = kicking(Support::default(), true);
        let mid = kicking(Support::Sparse { radius: 1.5 }, true);
        let coarse = kicking(Support::Sparse { radius: 1.0 }, true);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let w: Vec<f64> = (0..2145).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let q = |g: &RbfGrid, x: &[f64]| {
            let mut out = ActiveSet::default();
            g.active(x, &mut out);
            out.idx
                .iter()
                .zip(&out.phi)
                .map(|(&j, &p)| p * w[j as usize])
                .sum::<f64>()
        };
        let (mut worst, mut worst_mid, mut worst_coarse) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..2000 {
            let x = [
                rng.gen_range(0.0..800.0),
                rng.gen_range(-70.0..70.0),
                rng.gen_range(-90.0..90.0),
            ];
            let qd = q(&dense, &x);
            worst = worst.max((q(&sparse, &x) - qd).abs());
            worst_mid = worst_mid.max((q(&mid, &x) - qd).abs());
            worst_coarse = worst_coarse.max((q(&coarse, &x) - qd).abs());
        }
        eprintln!(
            "worst |Q sparse - Q dense|: r=2 {worst:e}, r=1.5 {worst_mid:e}, r=1 {worst_coarse:e}"
        );
        assert!(worst < 1e-3, "sparse 1.5 error {worst}");
        assert!(worst_mid > 1e-3, "radius 1.5 error {worst_mid}");
        assert!(worst_coarse > worst_mid, "radius 1.0 error {worst_coarse}");
    }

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
