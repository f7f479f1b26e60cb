//! Feature maps: Gaussian RBF grids (sparse or dense) and tabular grids, behind [`FeatureMap`].
//!
//! A feature map turns a state vector into the list of its active features `(j, phi_j)`
//! ([`ActiveSet`]). Q for all actions is then `sum_j phi_j * row_j` over that list.
//!
//! RBF: cores sit on a regular grid over a box; core `k` of axis `d` is at
//! `min_d + k * h_d` with spacing `h_d = (max_d - min_d) / (count_d - 1)`. A feature is the
//! product of one-dimensional Gaussians, `phi = prod_d exp(-(x_d - c_d)^2 / (2 sigma_d^2))`,
//! with `sigma_d = sigma * h_d` (`sigma` in spacings, 0.5 by default), that is
//! `phi = exp(-q / (2 sigma^2))` with `q = sum_d ((x_d - c_d) / h_d)^2` the squared distance
//! in spacings. Normalised, the features are divided by their sum, so
//! `Q = sum(phi w) / sum(phi)` as in the authors' code; the learner's gradient is then the
//! normalised feature vector. Inputs outside the box are clamped to it.
//!
//! Sparse evaluation keeps only the cores within `radius` spacings of `x` in the Euclidean
//! sense, `q <= radius^2` (a ball in spacing units, not a box); the sum in the normalisation
//! runs over the same cores. The candidates are enumerated axis by axis over the bounding
//! box, each axis's range shrunk to what the partial sum of the earlier axes leaves, so only
//! kept cores are visited. Should the ball hold no core (radius below `sqrt(dims) / 2`), the
//! nearest core is kept alone.
//!
//! Why `radius = 2.25` by default: with `sigma = 0.5` spacing, every core left out weighs at
//! most `exp(-2 radius^2)` of a core on the state (`exp(-10.1) = 4e-5` at 2.25,
//! `exp(-8) = 3.4e-4` at 2). A ball keeps about `4/3 pi radius^3` cores (48 at 2.25, 33 at
//! 2; the old per-axis box of radius 2 kept up to 125), but it leaves out more cores near
//! the bound than the box did, and the normalised error is set by how many lie just outside.
//! `sparse_matches_dense` measures the worst normalised-Q error over 2000 random kicking
//! states with random weights in [-1, 1]: 1.6e-4 at 2.25 (the old box: 3.8e-4), but 1.1e-3
//! at 2, so the ball of radius 2 is three times worse than the box it would replace.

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

/// Default sparse radius, in spacings (Euclidean); see the module doc.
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

/// Per-axis candidate cores of an RBF evaluation, reused from step to step.
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// Position of the state on each axis, in spacings from `min`.
    u: Vec<f64>,
    /// First candidate core of each axis.
    lo: Vec<usize>,
    /// Offset of each axis's candidates in `g` and `sq`.
    off: Vec<usize>,
    /// One-dimensional Gaussian of each candidate core.
    g: Vec<f64>,
    /// Squared distance of each candidate core, in spacings.
    sq: Vec<f64>,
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

/// `floor(x)` as an integer, saturating at the `i64` range (inline: no libm call).
fn floor(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// `ceil(x)` as an integer, saturating at the `i64` range (inline: no libm call).
fn ceil(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) < x {
        t + 1
    } else {
        t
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

impl RbfGrid {
    /// Squared radius of the kept ball in spacings (infinite when dense).
    fn radius2(&self) -> f64 {
        match self.config.support {
            Support::Dense => f64::INFINITY,
            Support::Sparse { radius } => radius * radius,
        }
    }

    /// Fills the scratch with each axis's candidate cores (the ball's bounding box).
    fn candidates(&self, x: &[f64], s: &mut Scratch) {
        let inv = 1.0 / (2.0 * self.config.sigma * self.config.sigma);
        let r = self.radius2().sqrt();
        s.u.clear();
        s.lo.clear();
        s.off.clear();
        s.g.clear();
        s.sq.clear();
        for (a, &xd) in self.config.axes.iter().zip(x) {
            let (u, _) = position(a, xd);
            let last = a.count - 1;
            let lo = ceil(u - r).max(0) as usize;
            let hi = floor(u + r).clamp(0, last as i64) as usize;
            // No core within r on this axis: the nearest one is the candidate (for the
            // fallback of `active`; the ball then holds no core).
            let (lo, hi) = if lo > hi {
                let k = (u.round() as usize).min(last);
                (k, k)
            } else {
                (lo, hi)
            };
            s.u.push(u);
            s.lo.push(lo);
            s.off.push(s.g.len());
            for k in lo..=hi {
                let d = u - k as f64;
                s.sq.push(d * d);
                s.g.push((-d * d * inv).exp());
            }
        }
        s.off.push(s.g.len());
    }

    /// Pushes the kept cores of axes `d..` under the partial core `(idx, q, phi)` of the
    /// earlier axes; returns the sum of the pushed values.
    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        s: &Scratch,
        d: usize,
        idx: u32,
        q: f64,
        phi: f64,
        out_idx: &mut Vec<u32>,
        out_phi: &mut Vec<f64>,
    ) -> f64 {
        let count = self.config.axes[d].count as u32;
        let (lo, off, n) = (s.lo[d], s.off[d], s.off[d + 1] - s.off[d]);
        let rem = self.radius2() - q;
        let (first, end) = if rem.is_infinite() {
            (0, n)
        } else {
            // (u - k)^2 <= rem  <=>  k in [u - sqrt(rem), u + sqrt(rem)].
            let h = rem.max(0.0).sqrt();
            let u = s.u[d] - lo as f64;
            let first = ceil(u - h).max(0) as usize;
            let end = (floor(u + h) + 1).clamp(0, n as i64) as usize;
            (first.min(end), end)
        };
        let (g, sq) = (&s.g[off..off + n], &s.sq[off..off + n]);
        let base = idx * count + lo as u32;
        let mut sum = 0.0;
        if d + 1 == s.lo.len() {
            for (t, &gt) in (first..end).zip(&g[first..end]) {
                let p = phi * gt;
                out_idx.push(base + t as u32);
                out_phi.push(p);
                sum += p;
            }
        } else {
            for ((t, &gt), &st) in (first..end).zip(&g[first..end]).zip(&sq[first..end]) {
                sum += self.walk(
                    s,
                    d + 1,
                    base + t as u32,
                    q + st,
                    phi * gt,
                    out_idx,
                    out_phi,
                );
            }
        }
        sum
    }
}

impl FeatureMap for RbfGrid {
    fn n_features(&self) -> usize {
        self.config.axes.iter().map(|a| a.count).product()
    }

    fn dims(&self) -> usize {
        self.config.axes.len()
    }

    fn active(&self, x: &[f64], out: &mut ActiveSet) {
        let ActiveSet {
            idx,
            phi,
            norm,
            scratch,
        } = out;
        idx.clear();
        phi.clear();
        self.candidates(x, scratch);
        let mut total = self.walk(scratch, 0, 0, 0.0, 1.0, idx, phi);
        if idx.is_empty() {
            // The ball holds no core: keep the nearest one.
            let (mut j, mut p) = (0u32, 1.0);
            for (d, a) in self.config.axes.iter().enumerate() {
                let s = &*scratch;
                let (g, sq) = (&s.g[s.off[d]..s.off[d + 1]], &s.sq[s.off[d]..s.off[d + 1]]);
                let t = (0..g.len())
                    .min_by(|&i, &k| sq[i].total_cmp(&sq[k]))
                    .unwrap_or(0);
                j = j * a.count as u32 + (s.lo[d] + t) as u32;
                p *= g[t];
            }
            idx.push(j);
            phi.push(p);
            total = p;
        }
        *norm = 1.0;
        if self.config.normalised {
            let s = 1.0 / total;
            phi.iter_mut().for_each(|p| *p *= s);
            *norm = total;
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
    }

    /// Squared distance in spacings from `x` to core `j` of the kicking grid.
    fn q_of(j: u32, x: &[f64; 3]) -> f64 {
        let j = j as usize;
        let k = [j / (11 * 13), (j / 13) % 11, j % 13];
        let (min, h) = ([0.0, -70.0, -90.0], [800.0 / 14.0, 14.0, 15.0]);
        (0..3)
            .map(|d| ((x[d] - min[d]) / h[d] - k[d] as f64).powi(2))
            .sum()
    }

    /// The sparse set is exactly the dense cores with `q <= radius^2` (same values, same
    /// order), and in the interior it holds about `4/3 pi r^3` cores on average (within 5 %).
    #[test]
    fn sparse_is_the_ball() {
        let dense = kicking(Support::Dense, false);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut d, mut s) = (ActiveSet::default(), ActiveSet::default());
        for radius in [1.0, 2.0, 2.5] {
            let sparse = kicking(Support::Sparse { radius }, false);
            let (mut total, n) = (0usize, 1000);
            for i in 0..n {
                // Half the states anywhere (edges, corners), half in the interior.
                let x = if i % 2 == 0 {
                    [
                        rng.gen_range(-50.0..850.0),
                        rng.gen_range(-80.0..80.0),
                        rng.gen_range(-100.0..100.0),
                    ]
                } else {
                    [
                        rng.gen_range(200.0..600.0),
                        rng.gen_range(-35.0..35.0),
                        rng.gen_range(-45.0..45.0),
                    ]
                };
                dense.active(&x, &mut d);
                sparse.active(&x, &mut s);
                let xc = [
                    x[0].clamp(0.0, 800.0),
                    x[1].clamp(-70.0, 70.0),
                    x[2].clamp(-90.0, 90.0),
                ];
                let want: Vec<(u32, f64)> = d
                    .idx
                    .iter()
                    .zip(&d.phi)
                    .filter(|(&j, _)| q_of(j, &xc) <= radius * radius)
                    .map(|(&j, &p)| (j, p))
                    .collect();
                assert_eq!(s.len(), want.len(), "r {radius}, x {x:?}");
                for ((&j, &p), &(wj, wp)) in s.idx.iter().zip(&s.phi).zip(&want) {
                    assert_eq!(j, wj);
                    assert!((p - wp).abs() <= 1e-14, "{p} vs {wp}");
                }
                if i % 2 == 1 {
                    total += s.len();
                }
            }
            let mean = total as f64 / (n / 2) as f64;
            let ball = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
            assert!(
                (mean / ball - 1.0).abs() < 0.05,
                "r {radius}: {mean} vs {ball}"
            );
        }
    }

    /// A ball too small to hold a core keeps the nearest core alone, normalised to 1.
    #[test]
    fn tiny_radius_keeps_the_nearest_core() {
        let g = kicking(Support::Sparse { radius: 0.1 }, true);
        let mut out = ActiveSet::default();
        // Spacings: 57.14 mm, 14 deg, 15 deg; nearest core (2, 5, 3).
        g.active(&[130.0, 4.0, -40.0], &mut out);
        assert_eq!(out.idx, vec![2 * 143 + 5 * 13 + 3]);
        assert_eq!(out.phi, vec![1.0]);
    }

    /// Sparse against dense: the worst normalised Q error over 2000 random states and random
    /// weights in [-1, 1], per radius (measured: 1.3e-5 at 2.5, 1.6e-4 at 2.25, 1.1e-3 at 2,
    /// 3.2e-2 at 1.5; the old per-axis box of radius 2 gave 3.8e-4). At the default radius it
    /// is below 3e-4 (stated tolerance: 0.015 % of the weight range, no worse than the old
    /// box); at radius 2 it is above, which shows the test can fail.
    #[test]
    fn sparse_matches_dense() {
        let dense = kicking(Support::Dense, true);
        let radii = [DEFAULT_RADIUS, 2.5, 2.0, 1.5];
        let grids: Vec<RbfGrid> = radii
            .iter()
            .map(|&radius| kicking(Support::Sparse { radius }, true))
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let w: Vec<f64> = (0..2145).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let mut out = ActiveSet::default();
        let mut q = |g: &RbfGrid, x: &[f64]| {
            g.active(x, &mut out);
            out.idx
                .iter()
                .zip(&out.phi)
                .map(|(&j, &p)| p * w[j as usize])
                .sum::<f64>()
        };
        let mut worst = [0.0f64; 4];
        for _ in 0..2000 {
            let x = [
                rng.gen_range(0.0..800.0),
                rng.gen_range(-70.0..70.0),
                rng.gen_range(-90.0..90.0),
            ];
            let qd = q(&dense, &x);
            for (e, g) in worst.iter_mut().zip(&grids) {
                *e = e.max((q(g, &x) - qd).abs());
            }
        }
        eprintln!("worst |Q sparse - Q dense| at radii {radii:?}: {worst:?}");
        assert!(worst[0] < 3e-4, "default radius error {}", worst[0]);
        assert!(worst[1] < worst[0], "radius 2.5 error {}", worst[1]);
        assert!(worst[2] > 3e-4, "radius 2 error {}", worst[2]);
        assert!(worst[3] > worst[2], "radius 1.5 error {}", worst[3]);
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
