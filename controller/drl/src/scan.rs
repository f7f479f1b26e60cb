//! Scans over Q: the first maximum, the number of its ties, and the k-th tie.
//!
//! Each keeps the plain scalar scan's meaning exactly (`best` moves only on a strictly
//! greater value, so a NaN is never chosen over an earlier value and a NaN first element
//! stays the answer) but looks at eight values at a time: a block with no value above the
//! running maximum is settled by counting its ties (a compare and an add per lane, which the
//! compiler vectorises), and only a block holding a new maximum is walked one value at a
//! time. Q over many actions is mostly below its maximum, or, early on, flat: both are the
//! fast case.

const BLOCK: usize = 8;

/// How many of `c` are `> top` and how many `== top` (branch-free, vectorised).
#[inline(always)]
fn counts(c: &[f64; BLOCK], top: f64) -> (usize, usize) {
    let (mut gt, mut eq) = (0, 0);
    for &v in c {
        gt += usize::from(v > top);
        eq += usize::from(v == top);
    }
    (gt, eq)
}

/// The running state of a scan: maximum, its first index, its ties.
struct Top {
    top: f64,
    best: usize,
    ties: usize,
}

impl Top {
    /// The scalar step: a strictly greater value moves the maximum, an equal one is a tie.
    #[inline(always)]
    fn see(&mut self, i: usize, v: f64) {
        if v > self.top {
            (self.top, self.best, self.ties) = (v, i, 1);
        } else if v == self.top {
            self.ties += 1;
        }
    }
}

/// The first maximum of `q` and how many values equal it (`(0, 1)` for an empty `q`).
pub fn top_ties(q: &[f64]) -> (usize, usize) {
    let Some(&first) = q.first() else {
        return (0, 1);
    };
    let mut t = Top {
        top: first,
        best: 0,
        ties: 1,
    };
    let mut blocks = q[1..].chunks_exact(BLOCK);
    let mut i = 1;
    for c in &mut blocks {
        let c: &[f64; BLOCK] = c.try_into().expect("exact chunk");
        let (gt, eq) = counts(c, t.top);
        if gt == 0 {
            t.ties += eq;
        } else {
            for (l, &v) in c.iter().enumerate() {
                t.see(i + l, v);
            }
        }
        i += BLOCK;
    }
    for (l, &v) in blocks.remainder().iter().enumerate() {
        t.see(i + l, v);
    }
    (t.best, t.ties)
}

/// Index of the largest value, ties broken towards the lowest index (deterministic).
pub fn argmax(q: &[f64]) -> usize {
    top_ties(q).0
}

/// Index of the `k`-th (from 0) value equal to `q[best]` at or after `best`; `best` if
/// there are not that many.
pub fn nth_tie(q: &[f64], best: usize, k: usize) -> usize {
    let Some(&top) = q.get(best) else {
        return best;
    };
    let mut k = k;
    let tail = &q[best..];
    let mut blocks = tail.chunks_exact(BLOCK);
    let mut i = best;
    for c in &mut blocks {
        let c: &[f64; BLOCK] = c.try_into().expect("exact chunk");
        let (_, eq) = counts(c, top);
        if k < eq {
            return i + position(c, top, k);
        }
        k -= eq;
        i += BLOCK;
    }
    let r = blocks.remainder();
    match r.iter().filter(|&&v| v == top).count() {
        n if k < n => i + position(r, top, k),
        _ => best,
    }
}

/// Position in `c` of its `k`-th value equal to `top` (there is one).
fn position(c: &[f64], top: f64, k: usize) -> usize {
    c.iter()
        .enumerate()
        .filter(|(_, &v)| v == top)
        .nth(k)
        .map_or(0, |(l, _)| l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The scalar scans these replace, as they were.
    fn reference(q: &[f64], k: usize) -> (usize, usize, usize) {
        let (mut best, mut ties) = (0, 1);
        for (i, &v) in q.iter().enumerate().skip(1) {
            if v > q[best] {
                (best, ties) = (i, 1);
            } else if v == q[best] {
                ties += 1;
            }
        }
        let nth = match q.get(best) {
            Some(&top) => q
                .iter()
                .enumerate()
                .filter(|(_, &v)| v == top)
                .nth(k)
                .map_or(best, |(i, _)| i),
            None => best,
        };
        (best, ties, nth)
    }

    /// Random Q of every length up to 40 drawn from a few values (many ties), with NaNs,
    /// signed zeros and infinities: the same first maximum, tie count and k-th tie as the
    /// scalar scans.
    #[test]
    fn block_scans_equal_the_scalar_scans() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let values = [0.0, -0.0, 1.0, -1.0, 2.5, f64::NAN, f64::INFINITY, -3.0];
        for _ in 0..20_000 {
            let n = rng.gen_range(0..40);
            let pool = rng.gen_range(1..=values.len());
            let q: Vec<f64> = (0..n).map(|_| values[rng.gen_range(0..pool)]).collect();
            let k = rng.gen_range(0..n.max(1) + 2);
            let (best, ties, nth) = reference(&q, k);
            assert_eq!(top_ties(&q), (best, ties), "{q:?}");
            assert_eq!(nth_tie(&q, best, k), nth, "{q:?} k {k}");
        }
    }
}
