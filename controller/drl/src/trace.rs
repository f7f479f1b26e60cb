//! Sparse eligibility traces: a list of `(feature, action, value)` entries.
//!
//! One learning step ([`Traces::step`]) visits the state's features with the action taken,
//! applies every entry to the weights, decays it by `gamma * lambda` and drops it once its
//! magnitude falls below `min` (so no value ever becomes subnormal), all in one pass over
//! the entries. An entry holds its weight's index `j * n_actions + a` (the pass adds to it
//! without recomputing it) and its action. The visited features are first marked in a
//! per-feature table with their position in the visit ([`Marks`], built once a step for all
//! the learners that see the same state); an entry of the visited action looks its feature
//! up there, takes the increment and flags the position as taken, and the positions not
//! taken after the pass get new entries at the end. Each entry's arithmetic is exactly the
//! visit-then-apply order (`e += phi`, `w += step * e`, `e *= decay`), each weight gets one
//! addition, and the entries keep their order (old ones first, new ones in the state's
//! feature order), so the pass changes only the work, not the numbers.

use serde::{Deserialize, Serialize};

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
    /// The index of the weight, `feature * n_actions + action`, in the low half and the
    /// action in the high half: one load and one store move both.
    key: u64,
}

impl Entry {
    fn new(value: f64, cell: u32, action: u32) -> Self {
        Self {
            value,
            key: u64::from(cell) | u64::from(action) << 32,
        }
    }

    fn cell(self) -> u32 {
        self.key as u32
    }

    fn action(self) -> u32 {
        (self.key >> 32) as u32
    }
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

/// The features of one visit, marked once: the learners that see the same state with the
/// same activation scale and `min` (DRL's three agents) share one set of marks per step.
///
/// Holds the visited features whose increment `phi * scale` is `>= min`, in the state's
/// order, with their increments, and a per-feature table `[generation stamp, position]`. A
/// mark is valid only when its stamp equals the current generation, so a new set of marks
/// is one increment.
#[derive(Clone, Debug)]
pub struct Marks {
    n_features: usize,
    /// Empty until the first [`set`](Self::set): a learner that always takes another's
    /// marks never holds a table.
    mark: Vec<[u32; 2]>,
    generation: u32,
    /// The marked features and their increments: the first `len` of `idx` and `inc`.
    idx: Vec<u32>,
    inc: Vec<f64>,
    len: usize,
    /// A feature listed twice (no feature map does it): the traces then visit one by one.
    repeated: bool,
    scale: f64,
    min: f64,
}

impl Marks {
    /// Marks over `n_features` features, none set.
    pub fn new(n_features: usize) -> Self {
        Self {
            n_features,
            mark: Vec::new(),
            generation: NEVER + 1,
            idx: Vec::new(),
            inc: Vec::new(),
            len: 0,
            repeated: false,
            scale: f64::NAN,
            min: f64::NAN,
        }
    }

    /// Marks the features of `idx` (with activations `phi`) whose `phi * scale >= min`;
    /// panics if a feature is out of range.
    pub fn set(&mut self, idx: &[u32], phi: &[f64], scale: f64, min: f64) {
        if self.mark.len() != self.n_features {
            self.mark = vec![[NEVER, 0]; self.n_features];
        }
        if self.generation == u32::MAX {
            self.mark.iter_mut().for_each(|m| *m = [NEVER, 0]);
            self.generation = NEVER;
        }
        self.generation += 1;
        let g = self.generation;
        let n = idx.len().min(phi.len());
        if self.idx.len() < n {
            self.idx.resize(n, 0);
            self.inc.resize(n, 0.0);
        }
        // Slices and a conditional move rather than pushes and a branch on whether a core
        // is kept (a coin toss near the ball's rim); measured the same as the pushes.
        let (mark, out_idx, out_inc) = (&mut self.mark[..], &mut self.idx[..n], &mut self.inc[..n]);
        let (mut len, mut repeated) = (0, false);
        for (&j, &p) in idx.iter().zip(phi) {
            let p = p * scale;
            let keep = p >= min;
            let m = &mut mark[j as usize];
            repeated |= keep & (m[0] == g);
            *m = if keep { [g, len as u32] } else { *m };
            out_idx[len] = j;
            out_inc[len] = p;
            len += usize::from(keep);
        }
        (self.len, self.repeated, self.scale, self.min) = (len, repeated, scale, min);
    }

    /// The marked features and their increments, in the state's order.
    fn visited(&self) -> (&[u32], &[f64]) {
        (&self.idx[..self.len], &self.inc[..self.len])
    }

    /// True when these marks were set with this `scale` and `min` (bit for bit).
    pub fn fit(&self, scale: f64, min: f64) -> bool {
        self.scale.to_bits() == scale.to_bits() && self.min.to_bits() == min.to_bits()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.mark.capacity() * std::mem::size_of::<[u32; 2]>()
            + self.idx.capacity() * 4
            + self.inc.capacity() * 8
    }
}

/// A stamp no generation takes (generations start at 1).
const NEVER: u32 = 0;

/// Sparse eligibility traces of one learner.
///
/// Equality compares the shape and the live entries (feature, action, value, in order) only.
#[derive(Clone, Debug)]
pub struct Traces {
    n_features: u32,
    n_actions: u32,
    entries: Vec<Entry>,
    /// The marks of this learner's own visits ([`step`](Self::step)).
    marks: Marks,
    /// Per position of a visit's marks: set once an entry took its increment.
    refreshed: Vec<u64>,
}

impl PartialEq for Traces {
    fn eq(&self, other: &Self) -> bool {
        self.n_features == other.n_features
            && self.n_actions == other.n_actions
            && self.entries.len() == other.entries.len()
            && self
                .entries
                .iter()
                .zip(&other.entries)
                .all(|(a, b)| (a.key, a.value.to_bits()) == (b.key, b.value.to_bits()))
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
            n_features: n_features as u32,
            n_actions: n_actions as u32,
            entries: Vec::new(),
            marks: Marks::new(n_features),
            refreshed: Vec::new(),
        }
    }

    /// The live entries as `(feature, action, value)`, in order.
    pub fn triples(&self) -> impl Iterator<Item = (u32, u32, f64)> + '_ {
        let na = self.n_actions;
        self.entries
            .iter()
            .map(move |e| ((e.cell() - e.action()) / na, e.action(), e.value))
    }

    /// Number of live entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no trace is live.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The marks of the latest [`step`](Self::step), for a learner visiting the same state.
    pub fn marks(&self) -> &Marks {
        &self.marks
    }

    /// Bytes held (marks plus entry capacity).
    pub fn memory_bytes(&self) -> usize {
        self.marks.memory_bytes()
            + self.refreshed.capacity() * 8
            + self.entries.capacity() * std::mem::size_of::<Entry>()
    }

    /// Removes every entry.
    pub fn clear(&mut self) {
        self.entries.clear();
    }

    /// Panics unless `weights` holds the whole table (what the pass relies on).
    fn check_table(&self, weights: &[f64]) {
        assert!(
            weights.len() >= self.n_features as usize * self.n_actions as usize,
            "weight table too short"
        );
    }

    /// The weight index of `(feature, action)`; panics when either is out of range.
    fn cell(&self, feature: u32, action: u32) -> u32 {
        assert!(feature < self.n_features && action < self.n_actions);
        feature * self.n_actions + action
    }

    /// Refreshes the trace of `(feature, action)` with `phi` according to `kind` (a linear
    /// search: for tests and snapshot restore; a learning step uses [`step`](Self::step)).
    pub fn visit(&mut self, feature: u32, action: u32, phi: f64, kind: TraceKind) {
        let cell = self.cell(feature, action);
        match self.entries.iter_mut().find(|e| e.cell() == cell) {
            Some(e) => match kind {
                TraceKind::Accumulating => e.value += phi,
                TraceKind::Replacing => e.value = phi,
            },
            None => self.entries.push(Entry::new(phi, cell, action)),
        }
    }

    /// One learning step: [`visit`](Self::visit) every feature of `v` whose `phi * scale`
    /// is `>= min` with `v.action`, then `w[j * n_actions + a] += step * e(j, a)` for every
    /// entry, then `e *= decay`, dropping entries whose magnitude falls below `min`; in one
    /// pass over the entries (module doc).
    pub fn step(&mut self, v: Visit<'_>, weights: &mut [f64], step: f64, decay: f64, min: f64) {
        let mut marks = std::mem::replace(&mut self.marks, Marks::new(0));
        marks.set(v.idx, v.phi, v.scale, min);
        self.step_marked(&marks, v.action, v.kind, weights, step, decay);
        self.marks = marks;
    }

    /// [`step`](Self::step) with the visit already marked (by this learner's or another's
    /// [`marks`](Self::marks)) with the `scale` and `min` this step would use; panics if the
    /// marks are over another number of features.
    pub fn step_marked(
        &mut self,
        marks: &Marks,
        action: u32,
        kind: TraceKind,
        weights: &mut [f64],
        step: f64,
        decay: f64,
    ) {
        assert!(action < self.n_actions, "action out of range");
        assert_eq!(
            marks.n_features, self.n_features as usize,
            "marks of another table"
        );
        self.check_table(weights);
        let min = marks.min;
        let (idx, inc) = marks.visited();
        if marks.repeated {
            for (&j, &p) in idx.iter().zip(inc) {
                self.visit(j, action, p, kind);
            }
            self.apply_and_decay(weights, step, decay, min);
            return;
        }
        let words = idx.len().div_ceil(64);
        self.refreshed.clear();
        self.refreshed.resize(words, 0);
        let (refreshed, na, g) = (&mut self.refreshed[..], self.n_actions, marks.generation);
        let per_row = Multiple::new(na);
        let refresh = |cell: u32, e: f64| {
            // An entry of the visited action: its feature's mark, if visited.
            let m = marks.mark[per_row.quotient(cell - action) as usize];
            if m[0] != g {
                return e;
            }
            let k = m[1] as usize;
            refreshed[k / 64] |= 1 << (k % 64);
            let p = inc[k];
            match kind {
                TraceKind::Accumulating => e + p,
                TraceKind::Replacing => p,
            }
        };
        let pass = Pass { step, decay, min };
        pass.run(&mut self.entries, weights, action, refresh);
        // The visited features no entry held, in the state's order.
        for (w, &taken) in self.refreshed.iter().enumerate() {
            let mut left = !taken;
            if w + 1 == words && idx.len() % 64 != 0 {
                left &= (1 << (idx.len() % 64)) - 1;
            }
            while left != 0 {
                let k = w * 64 + left.trailing_zeros() as usize;
                left &= left - 1;
                let p = inc[k];
                let cell = idx[k] * na + action;
                weights[cell as usize] += step * p;
                let value = p * decay;
                if value.abs() >= min {
                    self.entries.push(Entry::new(value, cell, action));
                }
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
            t.entries.push(Entry::new(v, cell, a));
        }
        cells.sort_unstable();
        if cells.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
        Some(t)
    }
}

/// Division of exact multiples of `d` by a multiply: `x = j d` with `x < 2^32` gives
/// `x * ceil(2^32 / d) = j 2^32 + j r` with `r < d`, and `j r < j d < 2^32`, so the top
/// half is `j`. A `div` would cost the refresh of an entry several times more.
#[derive(Clone, Copy)]
struct Multiple(u64);

impl Multiple {
    fn new(d: u32) -> Self {
        Self((1u64 << 32).div_ceil(u64::from(d)))
    }

    /// `x / d` for `x` a multiple of `d` (below `2^32`; `x * ceil(2^32 / d) < 2^64`).
    #[inline(always)]
    fn quotient(self, x: u32) -> u32 {
        ((u64::from(x) * self.0) >> 32) as u32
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
            let Entry { mut value, key } = es[i];
            let cell = key as u32;
            if (key >> 32) as u32 == visited {
                value = refresh(cell, value);
            }
            // SAFETY: every entry's cell is below `n_features * n_actions` (`Traces::cell`
            // checks it, and the entries `step` appends have a marked feature and an action
            // it checked), and `run`'s callers assert `weights` has that many values.
            unsafe { *weights.get_unchecked_mut(cell as usize) += self.step * value };
            value *= self.decay;
            // SAFETY: `kept <= i < es.len()` (kept grows by at most one per entry), so this
            // is in bounds: in place, or moved down over a dropped entry.
            unsafe { *es.get_unchecked_mut(kept) = Entry { value, key } };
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

    /// Up to `len` random features below `nf` with activations below `phi_max`; distinct
    /// and in order unless `repeats` (then a feature may be listed twice).
    fn random_visit(
        rng: &mut impl rand::Rng,
        nf: usize,
        len: usize,
        repeats: bool,
        phi_max: f64,
    ) -> (Vec<u32>, Vec<f64>) {
        let mut idx: Vec<u32> = (0..rng.gen_range(0..len))
            .map(|_| rng.gen_range(0..nf as u32))
            .collect();
        if !repeats {
            idx.sort_unstable();
            idx.dedup();
        }
        let phi = idx.iter().map(|_| rng.gen_range(0.0..phi_max)).collect();
        (idx, phi)
    }

    /// Learners that see the same state step with one learner's marks as they would with
    /// their own: the same entries and weights, bit for bit, for both kinds and for a
    /// feature listed twice.
    #[test]
    fn shared_marks_step_as_own_marks() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (nf, na) = (300, 7);
        for kind in [TraceKind::Accumulating, TraceKind::Replacing] {
            let mut own: Vec<Traces> = (0..3).map(|_| Traces::new(nf, na)).collect();
            let mut shared = own.clone();
            let mut w_own = vec![vec![0.0; nf * na]; 3];
            let mut w_shared = w_own.clone();
            for t in 0..1500 {
                let (idx, phi) = random_visit(&mut rng, nf, 90, t % 40 == 0, 0.01);
                for m in 0..3 {
                    let action = rng.gen_range(0..na as u32);
                    let step = rng.gen_range(-1.0..1.0);
                    let v = Visit {
                        idx: &idx,
                        phi: &phi,
                        scale: 0.9,
                        action,
                        kind,
                    };
                    own[m].step(v, &mut w_own[m], step, 0.7, 1e-3);
                    if m == 0 {
                        shared[0].step(v, &mut w_shared[0], step, 0.7, 1e-3);
                    } else {
                        let (head, tail) = shared.split_at_mut(m);
                        let marks = head[0].marks();
                        assert!(marks.fit(0.9, 1e-3) && !marks.fit(1.0, 1e-3));
                        tail[0].step_marked(marks, action, kind, &mut w_shared[m], step, 0.7);
                    }
                    assert_eq!(own[m], shared[m], "step {t}, learner {m}");
                    let same = w_own[m].iter().zip(&w_shared[m]);
                    assert!(same.clone().all(|(a, b)| a.to_bits() == b.to_bits()));
                }
            }
            assert!(own.iter().all(|t| !t.is_empty()));
        }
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
                let (idx, phi) = random_visit(&mut rng, nf, 12, t % 50 == 0, 0.5);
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
