//! The Gaussian RBF grid: the geometry of the box, the candidate cores per axis, the sparse
//! ball walk and the evaluation (the model and the choice of radius: [`RbfGrid`]).

use super::{ActiveSet, Axis, FeatureMap, RbfConfig, Support};

/// Per-axis candidate cores of an RBF evaluation, reused from step to step.
#[derive(Clone, Debug, Default)]
pub(super) struct Scratch {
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

/// A Gaussian RBF grid.
///
/// Cores sit on a regular grid over a box; core `k` of axis `d` is at
/// `min_d + k * h_d` with spacing `h_d = (max_d - min_d) / (count_d - 1)`. A feature is the
/// product of one-dimensional Gaussians, `phi = prod_d exp(-(x_d - c_d)^2 / (2 sigma_d^2))`,
/// with `sigma_d = sigma * h_d` (`sigma` in spacings, 0.5 by default), that is
/// `phi = exp(-q / (2 sigma^2))` with `q = sum_d ((x_d - c_d) / h_d)^2` the squared distance
/// in spacings. Normalised, the features are divided by their sum, so
/// `Q = sum(phi w) / sum(phi)` as in the authors' code; the learner's gradient is then the
/// normalised feature vector. Inputs outside the box are clamped to it.
///
/// Sparse evaluation keeps only the cores within `radius` spacings of `x` in the Euclidean
/// sense, `q <= radius^2` (a ball in spacing units, not a box); the sum in the normalisation
/// runs over the same cores. The candidates are enumerated axis by axis over the bounding
/// box, each axis's range shrunk to what the partial sum of the earlier axes leaves, so only
/// kept cores are visited. Should the ball hold no core (radius below `sqrt(dims) / 2`), the
/// nearest core is kept alone.
///
/// Why `radius = 2.25` by default: with `sigma = 0.5` spacing, every core left out weighs at
/// most `exp(-2 radius^2)` of a core on the state (`exp(-10.1) = 4e-5` at 2.25,
/// `exp(-8) = 3.4e-4` at 2). A ball keeps about `4/3 pi radius^3` cores (48 at 2.25, 33 at
/// 2; the old per-axis box of radius 2 kept up to 125), but it leaves out more cores near
/// the bound than the box did, and the normalised error is set by how many lie just outside.
/// `sparse_matches_dense` measures the worst normalised-Q error over 2000 random kicking
/// states with random weights in [-1, 1]: 1.6e-4 at 2.25 (the old box: 3.8e-4), but 1.1e-3
/// at 2, so the ball of radius 2 is three times worse than the box it would replace.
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

    /// The kept candidates of axis `d` under a partial core at squared distance `q`: the
    /// positions `first..end` among the axis's candidates, and the index of the first one.
    #[inline(always)]
    fn kept(&self, s: &Scratch, d: usize, idx: u32, q: f64) -> (usize, usize, u32) {
        let count = self.config.axes[d].count as u32;
        let (lo, n) = (s.lo[d], s.off[d + 1] - s.off[d]);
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
        (first, end, idx * count + (lo + first) as u32)
    }

    /// Pushes the kept cores of axes `d..` under the partial core `(idx, q, phi)` of the
    /// earlier axes; returns the sum of the pushed values. The last axis is pushed by
    /// [`leaf`] inside the loop of the one before (no call per row of the ball).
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
        let (first, end, base) = self.kept(s, d, idx, q);
        let off = s.off[d];
        let (g, sq) = (&s.g[off + first..off + end], &s.sq[off + first..off + end]);
        let dims = s.lo.len();
        if d + 1 == dims {
            return leaf(base, phi, g, out_idx, out_phi);
        }
        let mut sum = 0.0;
        for ((j, &gt), &st) in (base..).zip(g).zip(sq) {
            let (q, phi) = (q + st, phi * gt);
            sum += if d + 2 == dims {
                let (first, end, base) = self.kept(s, d + 1, j, q);
                let off = s.off[d + 1];
                leaf(base, phi, &s.g[off + first..off + end], out_idx, out_phi)
            } else {
                self.walk(s, d + 1, j, q, phi, out_idx, out_phi)
            };
        }
        sum
    }
}

/// Most candidates per axis that [`RbfGrid::ball3`] takes: radii below 3.5 spacings.
const BALL3_CANDIDATES: usize = 8;

impl RbfGrid {
    /// [`walk`](Self::walk) of a sparse three-axis grid without a branch on the data: every
    /// candidate of the bounding box is written, and the output advances past the kept ones.
    /// A candidate `t` is kept when `u - h <= t <= u + h`, which for an integer `t` is
    /// exactly `walk`'s `ceil(u - h) <= t <= floor(u + h)` with the same `h`, and the values,
    /// products and partial sums are `walk`'s in its order, so the cores and their bits are
    /// the same (`ball3_equals_walk`). The walk's loops end where the data says; here only
    /// the output position depends on it. `None` for other grids.
    fn ball3(&self, s: &Scratch, out_idx: &mut Vec<u32>, out_phi: &mut Vec<f64>) -> Option<f64> {
        let r2 = self.radius2();
        let n = [0, 1, 2].map(|d| s.off.get(d + 1).map_or(0, |e| e - s.off[d]));
        if s.lo.len() != 3
            || r2.is_infinite()
            || n.iter().any(|&n| n > BALL3_CANDIDATES)
            || s.u.iter().any(|u| !u.is_finite())
        {
            return None;
        }
        let axis = |d: usize| {
            let range = s.off[d]..s.off[d + 1];
            (&s.g[range.clone()], &s.sq[range], s.u[d] - s.lo[d] as f64)
        };
        let ((g0, sq0, u0), (g1, sq1, u1), (g2, _, u2)) = (axis(0), axis(1), axis(2));
        // `walk`'s half-width of the kept run when `rem` of the squared radius is left.
        let half = |rem: f64| rem.max(0.0).sqrt();
        let within = |u: f64, h: f64, t: usize| u - h <= t as f64 && t as f64 <= u + h;
        let h0 = half(r2);
        let count = [1, 2].map(|d| self.config.axes[d].count as u32);
        let lo = [0, 1, 2].map(|d| s.lo[d] as u32);
        let start = out_idx.len();
        let slots = start + n[0] * n[1] * n[2];
        out_idx.resize(slots, 0);
        out_phi.resize(slots, 0.0);
        let (oi, op) = (&mut out_idx[..], &mut out_phi[..]);
        let mut len = start;
        let mut total = 0.0;
        for i in 0..n[0] {
            if !within(u0, h0, i) {
                continue;
            }
            let (q0, p0) = (sq0[i], g0[i]);
            let h1 = half(r2 - q0);
            let base_i = (lo[0] + i as u32) * count[0];
            let mut sum_i = 0.0;
            for j in 0..n[1] {
                let kept_j = within(u1, h1, j);
                let (q, p) = (q0 + sq1[j], p0 * g1[j]);
                let base = (base_i + lo[1] + j as u32) * count[1] + lo[2];
                let h2 = half(r2 - q);
                let mut row = 0.0;
                for (t, &gt) in g2.iter().enumerate() {
                    let kept = kept_j && within(u2, h2, t);
                    let v = p * gt;
                    oi[len] = base + t as u32;
                    op[len] = v;
                    // `v` or +0.0 (which leaves the sum as it is) by a mask, not a branch.
                    row += f64::from_bits(v.to_bits() & u64::from(kept).wrapping_neg());
                    len += usize::from(kept);
                }
                sum_i += row;
            }
            total += sum_i;
        }
        out_idx.truncate(len);
        out_phi.truncate(len);
        Some(total)
    }
}

/// Pushes the cores `base + t` with values `phi * g[t]`; returns their sum, added in order.
#[inline(always)]
fn leaf(base: u32, phi: f64, g: &[f64], out_idx: &mut Vec<u32>, out_phi: &mut Vec<f64>) -> f64 {
    let mut sum = 0.0;
    for (j, &gt) in (base..).zip(g) {
        let p = phi * gt;
        out_idx.push(j);
        out_phi.push(p);
        sum += p;
    }
    sum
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
        let mut total = match self.ball3(scratch, idx, phi) {
            Some(total) => total,
            None => self.walk(scratch, 0, 0, 0.0, 1.0, idx, phi),
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use crate::features::DEFAULT_RADIUS;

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

    /// The branch-free ball of three axes against the walk: the same cores, values and sum,
    /// bit for bit, over radii from below the nearest-core fallback to the largest it takes,
    /// at random states and at states on the grid, on half spacings and at a radius exactly.
    #[test]
    fn ball3_equals_walk() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut scratch = Scratch::default();
        let (mut walked, mut balled) = ((vec![], vec![]), (vec![], vec![]));
        let mut cores = 0;
        for radius in [0.4, 1.0, 1.5, 2.0, DEFAULT_RADIUS, 2.5, 3.0, 3.45] {
            let grid = kicking(Support::Sparse { radius }, true);
            let axes = grid.config.axes.clone();
            for i in 0..3000 {
                let x: Vec<f64> = axes
                    .iter()
                    .map(|a| {
                        let h = (a.max - a.min) / (a.count - 1) as f64;
                        let k = rng.gen_range(0..a.count) as f64;
                        let u = match i % 4 {
                            0 => rng.gen_range(-0.2..1.2) * (a.count - 1) as f64,
                            1 => k,
                            2 => k + 0.5,
                            _ => k + radius * [1.0, -1.0][rng.gen_range(0..2)],
                        };
                        a.min + u * h
                    })
                    .collect();
                grid.candidates(&x, &mut scratch);
                let (wi, wp) = (&mut walked.0, &mut walked.1);
                wi.clear();
                wp.clear();
                let sum_walk = grid.walk(&scratch, 0, 0, 0.0, 1.0, wi, wp);
                let (bi, bp) = (&mut balled.0, &mut balled.1);
                bi.clear();
                bp.clear();
                let sum_ball = grid.ball3(&scratch, bi, bp).expect("three axes");
                assert_eq!(wi, bi, "radius {radius}, x {x:?}");
                let bits = |v: &[f64]| v.iter().map(|p| p.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(wp), bits(bp), "radius {radius}, x {x:?}");
                assert_eq!(sum_walk.to_bits(), sum_ball.to_bits());
                cores += wi.len();
            }
        }
        assert!(cores > 100_000, "{cores} cores");
        // More than eight candidates an axis, and the dense grid: the walk.
        let mut out = (vec![], vec![]);
        for support in [Support::Sparse { radius: 4.0 }, Support::Dense] {
            let grid = kicking(support, true);
            grid.candidates(&[400.0, 0.0, 0.0], &mut scratch);
            assert!(grid.ball3(&scratch, &mut out.0, &mut out.1).is_none());
        }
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
}
