//! Sparse eligibility traces: a list of `(feature, action, value)` entries.
//!
//! Entries of one feature are chained through a per-feature head index, so that finding the
//! entry of `(feature, action)` costs a walk over the few actions traced on that feature.
//! Each learning step applies every entry to the weights, decays it by `gamma * lambda`, and
//! drops it once its magnitude falls below `min` (so no value ever becomes subnormal), in one
//! pass that also rebuilds the chains. A head is valid only when its stamp equals the current
//! generation, so starting a new set of chains (each step, or [`Traces::clear`]) is one
//! increment instead of a pass over the old entries.

use serde::{Deserialize, Serialize};

const NONE: u32 = u32::MAX;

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

/// One trace entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceEntry {
    /// Feature index.
    pub feature: u32,
    /// Action index.
    pub action: u32,
    /// Trace value.
    pub value: f64,
    next: u32,
}

/// Sparse eligibility traces of one learner.
///
/// Equality compares the live entries (feature, action, value, in order) only.
#[derive(Clone, Debug)]
pub struct Traces {
    /// Per feature: `[generation stamp, first entry]`.
    head: Vec<[u32; 2]>,
    generation: u32,
    entries: Vec<TraceEntry>,
}

impl PartialEq for Traces {
    fn eq(&self, other: &Self) -> bool {
        self.head.len() == other.head.len()
            && self.entries.len() == other.entries.len()
            && self.entries.iter().zip(&other.entries).all(|(a, b)| {
                (a.feature, a.action, a.value.to_bits()) == (b.feature, b.action, b.value.to_bits())
            })
    }
}

impl Traces {
    /// Empty traces over `n_features` features.
    pub fn new(n_features: usize) -> Self {
        Self {
            head: vec![[0, NONE]; n_features],
            generation: 1,
            entries: Vec::new(),
        }
    }

    /// The live entries.
    pub fn entries(&self) -> &[TraceEntry] {
        &self.entries
    }

    /// Number of live entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no trace is live.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Bytes held (index plus entry capacity).
    pub fn memory_bytes(&self) -> usize {
        self.head.capacity() * std::mem::size_of::<[u32; 2]>()
            + self.entries.capacity() * std::mem::size_of::<TraceEntry>()
    }

    /// Invalidates every head (a new generation).
    fn new_generation(&mut self) {
        if self.generation == u32::MAX {
            self.head.iter_mut().for_each(|h| *h = [0, NONE]);
            self.generation = 0;
        }
        self.generation += 1;
    }

    /// First entry of `feature`'s chain.
    fn first(&self, feature: u32) -> u32 {
        let [g, i] = self.head[feature as usize];
        if g == self.generation {
            i
        } else {
            NONE
        }
    }

    /// Removes every entry.
    pub fn clear(&mut self) {
        self.new_generation();
        self.entries.clear();
    }

    /// Refreshes the trace of `(feature, action)` with `phi` according to `kind`.
    pub fn visit(&mut self, feature: u32, action: u32, phi: f64, kind: TraceKind) {
        let first = self.first(feature);
        let mut i = first;
        while i != NONE {
            let e = &mut self.entries[i as usize];
            if e.action == action {
                match kind {
                    TraceKind::Accumulating => e.value += phi,
                    TraceKind::Replacing => e.value = phi,
                }
                return;
            }
            i = e.next;
        }
        self.head[feature as usize] = [self.generation, self.entries.len() as u32];
        self.entries.push(TraceEntry {
            feature,
            action,
            value: phi,
            next: first,
        });
    }

    /// `w[j * n_actions + a] += step * e(j, a)` for every entry, then `e *= decay`, dropping
    /// entries whose magnitude falls below `min`.
    pub fn apply_and_decay(
        &mut self,
        weights: &mut [f64],
        n_actions: usize,
        step: f64,
        decay: f64,
        min: f64,
    ) {
        self.new_generation();
        let generation = self.generation;
        let mut kept = 0;
        for i in 0..self.entries.len() {
            let mut e = self.entries[i];
            weights[e.feature as usize * n_actions + e.action as usize] += step * e.value;
            e.value *= decay;
            if e.value.abs() >= min {
                let h = &mut self.head[e.feature as usize];
                e.next = if h[0] == generation { h[1] } else { NONE };
                *h = [generation, kept as u32];
                self.entries[kept] = e;
                kept += 1;
            }
        }
        self.entries.truncate(kept);
    }

    /// Rebuilds traces from `(feature, action, value)` triples (snapshot restore); `None` if an
    /// index is out of range or a pair repeats.
    pub fn from_triples(
        n_features: usize,
        n_actions: usize,
        triples: &[(u32, u32, f64)],
    ) -> Option<Self> {
        let mut t = Self::new(n_features);
        for &(f, a, v) in triples {
            if f as usize >= n_features || a as usize >= n_actions || !v.is_finite() {
                return None;
            }
            let before = t.len();
            t.visit(f, a, v, TraceKind::Replacing);
            if t.len() == before {
                return None;
            }
        }
        Some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visit_merges_and_decay_prunes() {
        let mut t = Traces::new(4);
        t.visit(1, 0, 0.5, TraceKind::Accumulating);
        t.visit(1, 2, 0.25, TraceKind::Accumulating);
        t.visit(1, 0, 0.5, TraceKind::Accumulating);
        t.visit(3, 0, 1e-3, TraceKind::Accumulating);
        assert_eq!(t.len(), 3);
        assert_eq!(t.entries()[0].value, 1.0);
        t.visit(1, 0, 0.3, TraceKind::Replacing);
        assert_eq!(t.entries()[0].value, 0.3);
        let mut w = vec![0.0; 4 * 3];
        t.apply_and_decay(&mut w, 3, 2.0, 0.5, 1e-3);
        assert_eq!(w[3], 0.6);
        assert_eq!(w[5], 0.5);
        assert_eq!(w[9], 2e-3);
        // 1e-3 * 0.5 < 1e-3: pruned; the others halved.
        assert_eq!(t.len(), 2);
        // Chains rebuilt: visiting again merges instead of appending.
        t.visit(1, 2, 1.0, TraceKind::Accumulating);
        assert_eq!(t.len(), 2);
        assert_eq!(
            t.entries().iter().find(|e| e.action == 2).unwrap().value,
            1.125
        );
        t.clear();
        assert!(t.is_empty());
        t.visit(1, 2, 1.0, TraceKind::Accumulating);
        assert_eq!(t.len(), 1);
    }

    #[test]
    fn traces_never_go_subnormal() {
        let mut t = Traces::new(1);
        let mut w = vec![0.0];
        t.visit(0, 0, 1.0, TraceKind::Accumulating);
        for _ in 0..10_000 {
            t.apply_and_decay(&mut w, 1, 1e-3, 0.5, 1e-12);
            assert!(t.entries().iter().all(|e| e.value.is_normal()));
        }
        assert!(t.is_empty());
    }
}
