//! Sparse eligibility traces: a list of `(feature, action, value)` entries.
//!
//! One learning step ([`Traces::step`]) visits the state's features with the action taken,
//! applies every entry to the weights, decays it by `gamma * lambda` and drops it once its
//! magnitude falls below `min` (so no value ever becomes subnormal), all in one pass over
//! the entries. An entry holds its weight's index `j * n_actions + a` (the pass adds to it
//! without recomputing it) and its action. The visited features are first marked in a
//! per-feature table (with the position of their activation); an entry of the visited
//! action looks its feature up there, takes the activation and clears the mark, and the
//! features still marked after the pass get new entries at the end. Each entry's arithmetic
//! is exactly the visit-then-apply order (`e += phi`, `w += step * e`, `e *= decay`), each
//! weight gets one addition, and the entries keep their order (old ones first, new ones in
//! the state's feature order), so the pass changes only the work, not the numbers. A mark
//! is valid only when its stamp equals the current generation, so starting a new set of
//! marks is one increment.

use serde::{Deserialize, Serialize};

/// A stamp no generation takes (generations start at 1): a consumed mark.
const CONSUMED: u32 = 0;

/// How a visited state-action pair's trace is refreshed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceKind {
    /// `e(j, a) <- e(j, a) + phi_j` (the authors' code).
    #[default]
    Accumulating,
    /// `e(j, a) <- phi_j` (the binary-feature replacing trace carried over to real phi).
    Replacing,
}

/// One trace entry (16 bytes: a step streams through them).
#[derive(Clone, Copy, Debug)]
struct Entry {
    value: f64,
    /// Index of the weight: `feature * n_actions + action`.
    cell: u32,
    action: u32,
}

/// The visit of one step: the state's active features and the action taken.
#[derive(Clone, Copy, Debug)]
pub struct Visit<'a> {
    /// Active feature indices (distinct, as every feature map gives them).
    pub idx: &'a [u32],
    /// Their activations; the trace gets `phi * scale` where that is `>= min`.
    pub phi: &'a [f64],
    /// Factor on the activations (the raw activations' `norm`, or 1).
    pub scale: f64,
    /// The action taken.
    pub action: u32,
    /// Accumulating or replacing.
    pub kind: TraceKind,
}

/// Sparse eligibility traces of one learner.
///
/// Equality compares the shape and the live entries (feature, action, value, in order) only.
#[derive(Clone, Debug)]
pub struct Traces {
    /// Per feature: `[generation stamp, position in the visit]`.
    mark: Vec<[u32; 2]>,
    n_actions: u32,
    generation: u32,
    entries: Vec<Entry>,
}

impl PartialEq for Traces {
    fn eq(&self, other: &Self) -> bool {
        self.mark.len() == other.mark.len()
            && self.n_actions == other.n_actions
            && self.entries.len() == other.entries.len()
            && self.entries.iter().zip(&other.entries).all(|(a, b)| {
                (a.cell, a.action, a.value.to_bits()) == (b.cell, b.action, b.value.to_bits())
            })
    }
}

impl Traces {
    /// Empty traces over `n_features` features and `n_actions` actions (their product fits
    /// a `u32`, as every table below [`crate::MAX_WEIGHTS`] does).
    pub fn new(n_features: usize, n_actions: usize) -> Self {
        assert!(
            u32::try_from(n_features * n_actions).is_ok(),
            "trace table too large"
        );
        Self {
            mark: vec![[CONSUMED, 0]; n_features],
            n_actions: n_actions as u32,
            generation: 1,
            entries: Vec::new(),
        }
    }

    /// The live entries as `(feature, action, value)`, in order.
    pub fn triples(&self) -> impl Iterator<Item = (u32, u32, f64)> + '_ {
        let na = self.n_actions;
        self.entries
            .iter()
            .map(move |e| ((e.cell - e.action) / na, e.action, e.value))
    }

    /// Number of live entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no trace is live.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Bytes held (marks plus entry capacity).
    pub fn memory_bytes(&self) -> usize {
        self.mark.capacity() * std::mem::size_of::<[u32; 2]>()
            + self.entries.capacity() * std::mem::size_of::<Entry>()
    }

    /// Invalidates every mark (a new generation).
    fn new_generation(&mut self) {
        if self.generation == u32::MAX {
            self.mark.iter_mut().for_each(|m| *m = [CONSUMED, 0]);
            self.generation = CONSUMED;
        }
        self.generation += 1;
    }

    /// Removes every entry.
    pub fn clear(&mut self) {
        self.entries.clear();
    }

    /// Panics unless `weights` holds the whole table (what the pass relies on).
    fn check_table(&self, weights: &[f64]) {
        assert!(
            weights.len() >= self.mark.len() * self.n_actions as usize,
            "weight table too short"
        );
    }

    /// The weight index of `(feature, action)`; panics when either is out of range.
    fn cell(&self, feature: u32, action: u32) -> u32 {
        assert!((feature as usize) < self.mark.len() && action < self.n_actions);
        feature * self.n_actions + action
    }

    /// Refreshes the trace of `(feature, action)` with `phi` according to `kind` (a linear
    /// search: for tests and snapshot restore; a learning step uses [`step`](Self::step)).
    pub fn visit(&mut self, feature: u32, action: u32, phi: f64, kind: TraceKind) {
        let cell = self.cell(feature, action);
        match self.entries.iter_mut().find(|e| e.cell == cell) {
            Some(e) => match kind {
                TraceKind::Accumulating => e.value += phi,
                TraceKind::Replacing => e.value = phi,
            },
            None => self.entries.push(Entry {
                value: phi,
                cell,
                action,
            }),
        }
    }

    /// One learning step: [`visit`](Self::visit) every feature of `v` whose `phi * scale`
    /// is `>= min` with `v.action`, then `w[j * n_actions + a] += step * e(j, a)` for every
    /// entry, then `e *= decay`, dropping entries whose magnitude falls below `min`; in one
    /// pass over the entries (module doc).
    pub fn step(&mut self, v: Visit<'_>, weights: &mut [f64], step: f64, decay: f64, min: f64) {
        assert!(v.action < self.n_actions, "action out of range");
        self.check_table(weights);
        self.new_generation();
        let g = self.generation;
        let mut repeated = false;
        for (k, (&j, &p)) in v.idx.iter().zip(v.phi).enumerate() {
            if p * v.scale >= min {
                let m = &mut self.mark[j as usize];
                repeated |= m[0] == g;
                *m = [g, k as u32];
            }
        }
        if repeated {
            // A feature listed twice (no feature map does it): visit one by one.
            for (&j, &p) in v.idx.iter().zip(v.phi) {
                let p = p * v.scale;
                if p >= min {
                    self.visit(j, v.action, p, v.kind);
                }
            }
            self.apply_and_decay(weights, step, decay, min);
            return;
        }
        let (mark, phi, scale, kind, na) =
            (&mut self.mark[..], v.phi, v.scale, v.kind, self.n_actions);
        let refresh = |cell: u32, e: f64| {
            // An entry of the visited action: its feature's mark, if visited.
            let m = &mut mark[((cell - v.action) / na) as usize];
            if m[0] != g {
                return e;
            }
            m[0] = CONSUMED;
            let p = phi[m[1] as usize] * scale;
            match kind {
                TraceKind::Accumulating => e + p,
                TraceKind::Replacing => p,
            }
        };
        let pass = Pass { step, decay, min };
        pass.run(&mut self.entries, weights, v.action, refresh);
        for (&j, &p) in v.idx.iter().zip(v.phi) {
            if self.mark[j as usize][0] != g {
                continue;
            }
            let p = p * v.scale;
            let cell = j * na + v.action;
            weights[cell as usize] += step * p;
            let value = p * decay;
            if value.abs() >= min {
                self.entries.push(Entry {
                    value,
                    cell,
                    action: v.action,
                });
            }
        }
    }

    /// `w[j * n_actions + a] += step * e(j, a)` for every entry, then `e *= decay`, dropping
    /// entries whose magnitude falls below `min`.
    pub fn apply_and_decay(&mut self, weights: &mut [f64], step: f64, decay: f64, min: f64) {
        self.check_table(weights);
        let pass = Pass { step, decay, min };
        pass.run(&mut self.entries, weights, NO_ACTION, |_, e| e);
    }

    /// Rebuilds traces from `(feature, action, value)` triples (snapshot restore); `None` if an
    /// index is out of range or a pair repeats.
    pub fn from_triples(
        n_features: usize,
        n_actions: usize,
        triples: &[(u32, u32, f64)],
    ) -> Option<Self> {
        let mut t = Self::new(n_features, n_actions);
        let mut cells: Vec<u32> = Vec::with_capacity(triples.len());
        for &(f, a, v) in triples {
            if f as usize >= n_features || a as usize >= n_actions || !v.is_finite() {
                return None;
            }
            let cell = t.cell(f, a);
            cells.push(cell);
            t.entries.push(Entry {
                value: v,
                cell,
                action: a,
            });
        }
        cells.sort_unstable();
        if cells.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
        Some(t)
    }
}

/// An action no entry has (actions are below the `u32` table size): a pass that refreshes
/// nothing.
const NO_ACTION: u32 = u32::MAX;

/// The constants of one pass over the entries.
#[derive(Clone, Copy)]
struct Pass {
    step: f64,
    decay: f64,
    min: f64,
}

impl Pass {
    /// For each entry: `e = refresh(cell, e)` when its action is `visited`, then
    /// `w[cell] += step * e`, `e *= decay`, and the entry kept (in order) while
    /// `|e| >= min`. A plain loop that compacts in place: `retain_mut` would not inline the
    /// body (it has two call sites), which cost a third of the step.
    #[inline(always)]
    fn run(
        self,
        entries: &mut Vec<Entry>,
        weights: &mut [f64],
        visited: u32,
        mut refresh: impl FnMut(u32, f64) -> f64,
    ) {
        let es = &mut entries[..];
        let mut kept = 0;
        for i in 0..es.len() {
            let Entry {
                mut value,
                cell,
                action,
            } = es[i];
            if action == visited {
                value = refresh(cell, value);
            }
            // SAFETY: every entry's cell is below `n_features * n_actions` (`Traces::cell`
            // checks it, and the entries `step` appends have a marked feature and an action
            // it checked), and `run`'s callers assert `weights` has that many values.
            unsafe { *weights.get_unchecked_mut(cell as usize) += self.step * value };
            value *= self.decay;
            // SAFETY: `kept <= i < es.len()` (kept grows by at most one per entry), so this
            // is in bounds: in place, or moved down over a dropped entry.
            unsafe {
                *es.get_unchecked_mut(kept) = Entry {
                    value,
                    cell,
                    action,
                }
            };
            kept += usize::from(value.abs() >= self.min);
        }
        entries.truncate(kept);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visit_merges_and_decay_prunes() {
        let mut t = Traces::new(4, 3);
        t.visit(1, 0, 0.5, TraceKind::Accumulating);
        t.visit(1, 2, 0.25, TraceKind::Accumulating);
        t.visit(1, 0, 0.5, TraceKind::Accumulating);
        t.visit(3, 0, 1e-3, TraceKind::Accumulating);
        assert_eq!(t.len(), 3);
        assert_eq!(t.triples().next().unwrap().2, 1.0);
        t.visit(1, 0, 0.3, TraceKind::Replacing);
        assert_eq!(t.triples().next().unwrap().2, 0.3);
        let mut w = vec![0.0; 4 * 3];
        t.apply_and_decay(&mut w, 2.0, 0.5, 1e-3);
        assert_eq!(w[3], 0.6);
        assert_eq!(w[5], 0.5);
        assert_eq!(w[9], 2e-3);
        // 1e-3 * 0.5 < 1e-3: pruned; the others halved.
        assert_eq!(t.len(), 2);
        // Chains rebuilt: visiting again merges instead of appending.
        t.visit(1, 2, 1.0, TraceKind::Accumulating);
        assert_eq!(t.len(), 2);
        assert_eq!(t.triples().find(|e| e.1 == 2).unwrap().2, 1.125);
        t.clear();
        assert!(t.is_empty());
        t.visit(1, 2, 1.0, TraceKind::Accumulating);
        assert_eq!(t.len(), 1);
    }

    #[test]
    fn traces_never_go_subnormal() {
        let mut t = Traces::new(1, 1);
        let mut w = vec![0.0];
        t.visit(0, 0, 1.0, TraceKind::Accumulating);
        for _ in 0..10_000 {
            t.apply_and_decay(&mut w, 1e-3, 0.5, 1e-12);
            assert!(t.triples().all(|e| e.2.is_normal()));
        }
        assert!(t.is_empty());
    }

    /// The one-pass step against visiting one feature at a time and then applying: the
    /// same entries in the same order and the same weights, bit for bit, over random steps of
    /// both kinds (a feature listed twice takes the slow path, also checked).
    #[test]
    fn step_equals_visit_then_apply() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (nf, na) = (40, 5);
        for kind in [TraceKind::Accumulating, TraceKind::Replacing] {
            let (mut fast, mut slow) = (Traces::new(nf, na), Traces::new(nf, na));
            let (mut wf, mut ws) = (vec![0.0; nf * na], vec![0.0; nf * na]);
            for t in 0..2000 {
                let mut idx: Vec<u32> = (0..rng.gen_range(0..12))
                    .map(|_| rng.gen_range(0..nf as u32))
                    .collect();
                if t % 50 != 0 {
                    idx.sort_unstable();
                    idx.dedup();
                }
                let phi: Vec<f64> = idx.iter().map(|_| rng.gen_range(0.0..0.5)).collect();
                let v = Visit {
                    idx: &idx,
                    phi: &phi,
                    scale: 1.7,
                    action: rng.gen_range(0..na as u32),
                    kind,
                };
                let step = rng.gen_range(-1.0..1.0);
                fast.step(v, &mut wf, step, 0.8, 1e-3);
                for (&j, &p) in idx.iter().zip(&phi) {
                    if p * 1.7 >= 1e-3 {
                        slow.visit(j, v.action, p * 1.7, kind);
                    }
                }
                slow.apply_and_decay(&mut ws, step, 0.8, 1e-3);
                assert_eq!(fast, slow, "step {t}");
                assert!(wf.iter().zip(&ws).all(|(a, b)| a.to_bits() == b.to_bits()));
            }
        }
    }
}
