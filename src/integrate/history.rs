//! The stored past of a vector signal, for delay (cavity memory) models.

use serde::{Deserialize, Serialize};
use std::cell::Cell;

/// The past of a vector signal of fixed width, sampled at (possibly non-uniform) times with its time
/// derivative, and interpolated with cubic Hermite polynomials (Kirschner 2006 recommends Hermite
/// history interpolation for supercavity delay equations; docs/model.md 1.6).
///
/// Before the first sample the signal is extrapolated linearly with a given pre-history slope
/// (`0` for the benchmark's constant initial history, the initial velocity for a straight past path).
/// After the last sample it is extrapolated with the last derivative (only reached when a delay is
/// shorter than an integration step, which the models refuse).
///
/// Samples older than `keep` seconds before the newest one are dropped, except one, so that every time
/// in `[newest - keep, newest]` stays interpolable. The buffer is part of the model state: it is
/// cloned, serialized and restored with it.
///
/// Storage: contiguous vectors with the dropped samples compacted away in bulk once they make up
/// half of the buffer (amortized O(1) per sample, and plain slice indexing in the lookups, which a
/// ring buffer's wrap-around made a tenth of the plant's right-hand side; issue 11).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct History {
    width: usize,
    keep: f64,
    /// Samples before `head` are dropped.
    head: usize,
    t: Vec<f64>,
    /// Values, `width` per sample, flattened.
    x: Vec<f64>,
    /// Time derivatives, `width` per sample, flattened.
    dx: Vec<f64>,
    pre_slope: Vec<f64>,
    /// The index [`History::upper_index`] returned last (a hint, checked before use; relative to
    /// `head`, so stale after a pruning, which the check catches).
    #[serde(skip)]
    hint: Cell<usize>,
}

impl PartialEq for History {
    /// Equal stored samples (where the dropped ones sit in memory does not matter).
    fn eq(&self, o: &Self) -> bool {
        let w = self.width;
        self.width == o.width
            && self.keep == o.keep
            && self.t[self.head..] == o.t[o.head..]
            && self.x[self.head * w..] == o.x[o.head * w..]
            && self.dx[self.head * w..] == o.dx[o.head * w..]
            && self.pre_slope == o.pre_slope
    }
}

impl History {
    /// A history that starts with one sample `(t0, x0, dx0)`, keeps at least `keep` seconds, and is
    /// extended before `t0` with slope `pre_slope`.
    pub fn new(t0: f64, x0: &[f64], dx0: &[f64], pre_slope: &[f64], keep: f64) -> Self {
        let width = x0.len();
        assert!(dx0.len() == width && pre_slope.len() == width);
        History {
            width,
            keep,
            head: 0,
            t: vec![t0],
            x: x0.to_vec(),
            dx: dx0.to_vec(),
            pre_slope: pre_slope.to_vec(),
            hint: Cell::new(0),
        }
    }

    /// The stored samples' times.
    fn times(&self) -> &[f64] {
        &self.t[self.head..]
    }

    /// Number of channels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of stored samples.
    pub fn len(&self) -> usize {
        self.t.len() - self.head
    }

    /// Always false: a history holds at least its initial sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Time of the newest sample.
    pub fn newest_time(&self) -> f64 {
        *self.t.last().expect("a history always holds a sample")
    }

    /// Appends a sample of all `W` channels (`W` must be the width). A sample at the time of the
    /// newest one replaces it; an older one is a bug.
    // Inlined, with the width a constant, so that the caller's arrays are copied as such, not
    // through two calls of memcpy.
    #[inline]
    pub fn push<const W: usize>(&mut self, t: f64, x: &[f64; W], dx: &[f64; W]) {
        assert_eq!(W, self.width, "push to a history of width {}", self.width);
        let newest = self.newest_time();
        assert!(t >= newest, "history samples must be pushed in time order");
        if t == newest {
            let n = self.x.len();
            self.x[n - W..].copy_from_slice(x);
            self.dx[n - W..].copy_from_slice(dx);
        } else {
            self.t.push(t);
            self.x.extend_from_slice(x);
            self.dx.extend_from_slice(dx);
        }
        // Drop samples while the second-oldest is still older than the horizon.
        let horizon = t - self.keep;
        while self.t.len() - self.head > 2 && self.t[self.head + 1] <= horizon {
            self.head += 1;
        }
        // Compact once the dropped samples are half the buffer (keeps the capacity: after the
        // first span no push allocates).
        if self.head > 0 && 2 * self.head >= self.t.len() {
            self.compact();
        }
    }

    /// Removes the dropped samples from the front of the buffers (rare: once per half buffer).
    #[inline(never)]
    fn compact(&mut self) {
        let w = self.width;
        self.t.drain(..self.head);
        self.x.drain(..self.head * w);
        self.dx.drain(..self.head * w);
        self.head = 0;
    }

    /// The index `j` (in `1..len`) of the first sample later than `t`, for `t` strictly inside the
    /// stored span. Samples are nearly uniform in time (internal steps, with one clipped step per
    /// communication step), so the index is first guessed from the span and then walked to; only
    /// when that takes more than a few steps does a binary search take over. This keeps a delay
    /// lookup O(1) where a plain binary search over a 24 ms history at 1e-5 s cost most of a step.
    /// Before the guess, the interval of the previous lookup is tried: the lookups of one
    /// right-hand side, and of the stages of one step, fall in the same interval or the next.
    fn upper_index(&self, t: f64) -> usize {
        let ts = self.times();
        let n = ts.len();
        let hint = self.hint.get();
        for j in [hint, hint + 1] {
            if j >= 1 && j < n && ts[j - 1] <= t && t < ts[j] {
                self.hint.set(j);
                return j;
            }
        }
        let j = self.search(t);
        self.hint.set(j);
        j
    }

    /// [`History::upper_index`] without the hint.
    fn search(&self, t: f64) -> usize {
        const MAX_WALK: usize = 8;
        let ts = self.times();
        let n = ts.len();
        let (first, last) = (ts[0], ts[n - 1]);
        let guess = ((t - first) / (last - first) * (n - 1) as f64) as usize;
        let mut j = guess.clamp(1, n - 1);
        for _ in 0..MAX_WALK {
            if ts[j - 1] > t {
                j -= 1;
            } else if ts[j] <= t {
                j += 1;
            } else {
                return j;
            }
            if j == 0 || j >= n {
                break;
            }
        }
        ts.partition_point(|&ti| ti <= t)
    }

    /// Where `t` falls: before the first sample, after the last, or inside interval `i..i+1`.
    /// Valid until the next push.
    // Always inlined: the plant's right-hand side reads the cavity memory through these,
    // compiled with its own instruction set (`Plant::evaluate_avx2`).
    #[inline(always)]
    pub fn segment(&self, t: f64) -> Segment {
        let ts = self.times();
        let n = ts.len();
        let first = ts[0];
        if t <= first {
            return Segment::Before(t - first);
        }
        let last = ts[n - 1];
        if t >= last {
            return Segment::After(n - 1, t - last);
        }
        let j = self.upper_index(t);
        let i = j - 1;
        let h = ts[j] - ts[i];
        let s = (t - ts[i]) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        // The cubic Hermite basis h00, h10, h01, h11.
        let basis = [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ];
        Segment::Inside { i, s, h, basis }
    }

    /// Channel `k` on segment `seg` and, if `slope`, the time derivative of the interpolant there.
    #[inline(always)]
    fn channel(&self, seg: &Segment, k: usize, slope: bool) -> (f64, f64) {
        let w = self.width;
        let (xs, dxs) = (&self.x[self.head * w..], &self.dx[self.head * w..]);
        match *seg {
            Segment::Before(dt) => (xs[k] + dt * self.pre_slope[k], self.pre_slope[k]),
            Segment::After(l, dt) => (xs[l * w + k] + dt * dxs[l * w + k], dxs[l * w + k]),
            Segment::Inside { i, s, h, basis } => {
                let (x0, x1) = (xs[i * w + k], xs[(i + 1) * w + k]);
                let (d0, d1) = (dxs[i * w + k], dxs[(i + 1) * w + k]);
                // A channel constant over the interval is returned exactly (no round-off of the
                // basis functions' sum), so a held input read back from the past is bit for bit.
                if x0 == x1 && d0 == 0.0 && d1 == 0.0 {
                    return (x0, 0.0);
                }
                let [h00, h10, h01, h11] = basis;
                let x = h00 * x0 + h10 * h * d0 + h01 * x1 + h11 * h * d1;
                if !slope {
                    return (x, 0.0);
                }
                let s2 = s * s;
                let g00 = 6.0 * (s2 - s);
                let g10 = 3.0 * s2 - 4.0 * s + 1.0;
                let g11 = 3.0 * s2 - 2.0 * s;
                (x, g00 * (x0 - x1) / h + g10 * d0 + g11 * d1)
            }
        }
    }

    /// The interpolated value at time `t`, written to `out` (length `width`).
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        // Channel by channel as in `channel`, over slices of the samples involved.
        let w = self.width;
        let (xs, dxs) = (&self.x[self.head * w..], &self.dx[self.head * w..]);
        let (i, h, basis) = match self.segment(t) {
            Segment::Before(dt) => {
                for ((o, x), d) in out.iter_mut().zip(&xs[..w]).zip(&self.pre_slope) {
                    *o = x + dt * d;
                }
                return;
            }
            Segment::After(l, dt) => {
                let (x, d) = (&xs[l * w..(l + 1) * w], &dxs[l * w..(l + 1) * w]);
                for ((o, x), d) in out.iter_mut().zip(x).zip(d) {
                    *o = x + dt * d;
                }
                return;
            }
            Segment::Inside { i, h, basis, .. } => (i, h, basis),
        };
        let (x0, x1) = (&xs[i * w..(i + 1) * w], &xs[(i + 1) * w..(i + 2) * w]);
        let (d0, d1) = (&dxs[i * w..(i + 1) * w], &dxs[(i + 1) * w..(i + 2) * w]);
        let [h00, h10, h01, h11] = basis;
        for (k, o) in out.iter_mut().enumerate().take(w) {
            *o = if x0[k] == x1[k] && d0[k] == 0.0 && d1[k] == 0.0 {
                x0[k]
            } else {
                h00 * x0[k] + h10 * h * d0[k] + h01 * x1[k] + h11 * h * d1[k]
            };
        }
    }

    /// [`History::eval`] of all `W` channels (`W` must be the width) into an array: the lookup of
    /// a caller that knows the width, unrolled.
    #[inline]
    pub fn eval_array<const W: usize>(&self, t: f64) -> [f64; W] {
        self.array_at(&self.segment(t))
    }

    /// [`History::eval_array`] at a time already located ([`History::segment`]): for a caller
    /// that read one channel there first ([`History::channel_at`]).
    // Always inlined: the plant's right-hand side reads the cavity memory through these,
    // compiled with its own instruction set (`Plant::evaluate_avx2`).
    #[inline(always)]
    pub fn array_at<const W: usize>(&self, seg: &Segment) -> [f64; W] {
        assert_eq!(
            W, self.width,
            "eval_array of a history of width {}",
            self.width
        );
        let mut out = [0.0; W];
        let (xs, dxs) = (&self.x[self.head * W..], &self.dx[self.head * W..]);
        match *seg {
            Segment::Before(dt) => {
                let d: &[f64; W] = self.pre_slope[..W].try_into().expect("width W");
                let x: &[f64; W] = xs[..W].try_into().expect("width W");
                for k in 0..W {
                    out[k] = x[k] + dt * d[k];
                }
            }
            Segment::After(l, dt) => {
                let x: &[f64; W] = xs[l * W..(l + 1) * W].try_into().expect("width W");
                let d: &[f64; W] = dxs[l * W..(l + 1) * W].try_into().expect("width W");
                for k in 0..W {
                    out[k] = x[k] + dt * d[k];
                }
            }
            Segment::Inside { i, h, basis, .. } => {
                let x0: &[f64; W] = xs[i * W..(i + 1) * W].try_into().expect("width W");
                let x1: &[f64; W] = xs[(i + 1) * W..(i + 2) * W].try_into().expect("width W");
                let d0: &[f64; W] = dxs[i * W..(i + 1) * W].try_into().expect("width W");
                let d1: &[f64; W] = dxs[(i + 1) * W..(i + 2) * W].try_into().expect("width W");
                let [h00, h10, h01, h11] = basis;
                for k in 0..W {
                    out[k] = if x0[k] == x1[k] && d0[k] == 0.0 && d1[k] == 0.0 {
                        x0[k]
                    } else {
                        h00 * x0[k] + h10 * h * d0[k] + h01 * x1[k] + h11 * h * d1[k]
                    };
                }
            }
        }
        out
    }

    /// Channel `k` of [`History::eval`] at time `t` (the same value, bit for bit) and the time
    /// derivative of the interpolant there (before the first sample the pre-history slope, after
    /// the last the last derivative): one channel's cost, for root finding on it. Panics when
    /// `k >= width`.
    pub fn eval_channel(&self, t: f64, k: usize) -> (f64, f64) {
        self.channel_at(&self.segment(t), k)
    }

    /// [`History::eval_channel`] at a time already located ([`History::segment`]).
    // Always inlined: the plant's right-hand side reads the cavity memory through these,
    // compiled with its own instruction set (`Plant::evaluate_avx2`).
    #[inline(always)]
    pub fn channel_at(&self, seg: &Segment, k: usize) -> (f64, f64) {
        self.channel(seg, k, true)
    }
}

/// Where a time falls in a [`History`] (see [`History::segment`]): the samples around it and
/// the interpolation weights there, for reading several channels at that time.
#[derive(Debug, Clone, Copy)]
pub enum Segment {
    /// Before the first sample, by this much (<= 0) \[s\].
    Before(f64),
    /// After the last sample (index), by this much (>= 0) \[s\].
    After(usize, f64),
    /// Inside the interval from sample `i`.
    Inside {
        /// Index of the interval's first sample.
        i: usize,
        /// Fraction of the interval, in (0, 1).
        s: f64,
        /// Length of the interval \[s\].
        h: f64,
        /// The cubic Hermite basis at `s`: h00, h10, h01, h11.
        basis: [f64; 4],
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_reproduces_cubics_exactly() {
        // x(t) = t^3 - 2t: cubic Hermite interpolation is exact on cubics.
        let f = |t: f64| t * t * t - 2.0 * t;
        let df = |t: f64| 3.0 * t * t - 2.0;
        let mut h = History::new(0.0, &[f(0.0)], &[df(0.0)], &[0.0], 10.0);
        for i in 1..=10 {
            let t = i as f64 * 0.1 + if i % 3 == 0 { 0.013 } else { 0.0 };
            h.push(t, &[f(t)], &[df(t)]);
        }
        let mut out = [0.0];
        for &t in &[0.05, 0.31, 0.777, 0.999] {
            h.eval(t, &mut out);
            assert!((out[0] - f(t)).abs() < 1e-13, "t = {t}");
        }
        // Before the first sample: the pre-history slope (constant history here).
        h.eval(-1.0, &mut out);
        assert_eq!(out[0], f(0.0));
    }

    #[test]
    fn the_index_guess_agrees_with_a_binary_search_on_irregular_samples() {
        let mut h = History::new(0.0, &[0.0], &[1.0], &[1.0], 10.0);
        let mut t = 0.0;
        for i in 1..=500 {
            // Mostly uniform, with clipped steps and a few long gaps.
            t += if i % 10 == 0 {
                3e-6
            } else if i % 97 == 0 {
                5e-3
            } else {
                1e-5
            };
            h.push(t, &[t], &[1.0]);
        }
        let last = h.newest_time();
        for k in 1..2000 {
            let q = last * k as f64 / 2000.0;
            if q <= 0.0 || q >= last {
                continue;
            }
            let want = h.times().partition_point(|&ti| ti <= q);
            assert_eq!(h.upper_index(q), want, "t = {q}");
        }
    }

    #[test]
    fn the_array_and_channel_lookups_agree_with_eval() {
        // Two channels: a cubic (whose Hermite interpolant is exact, slope included) and a held
        // constant; times before, inside and after the samples.
        let f = |t: f64| t * t * t - 2.0 * t;
        let df = |t: f64| 3.0 * t * t - 2.0;
        let mut h = History::new(0.0, &[f(0.0), 4.0], &[df(0.0), 0.0], &[0.5, 0.0], 10.0);
        for i in 1..=10 {
            let t = i as f64 * 0.1;
            h.push(t, &[f(t), 4.0], &[df(t), 0.0]);
        }
        for &t in &[-0.3, 0.0, 0.05, 0.31, 0.5, 0.777, 1.0, 1.2] {
            let mut out = [0.0; 2];
            h.eval(t, &mut out);
            let arr: [f64; 2] = h.eval_array(t);
            assert_eq!(arr.map(f64::to_bits), out.map(f64::to_bits), "t = {t}");
            let (x, dx) = h.eval_channel(t, 0);
            assert_eq!(x.to_bits(), out[0].to_bits(), "t = {t}");
            let want = if t <= 0.0 {
                0.5
            } else if t > 1.0 {
                df(1.0)
            } else {
                df(t)
            };
            assert!(
                (dx - want).abs() < 1e-12,
                "t = {t}: slope {dx}, want {want}"
            );
            assert_eq!(h.eval_channel(t, 1), (4.0, 0.0));
        }
    }

    #[test]
    fn pruning_keeps_the_horizon_interpolable() {
        let mut h = History::new(0.0, &[0.0], &[1.0], &[1.0], 0.05);
        for i in 1..=1000 {
            let t = i as f64 * 1e-3;
            h.push(t, &[t], &[1.0]);
        }
        assert!(
            h.len() < 60,
            "old samples must be dropped, {} kept",
            h.len()
        );
        let mut out = [0.0];
        h.eval(1.0 - 0.05, &mut out);
        assert!((out[0] - 0.95).abs() < 1e-12);
    }
}
