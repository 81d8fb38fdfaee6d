//! The stored past of a vector signal, for delay (cavity memory) models.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The past of a vector signal of fixed width, sampled at (possibly non-uniform) times with its time
/// derivative, and interpolated with cubic Hermite polynomials (Kirschner 2006 recommends Hermite
/// history interpolation for supercavity delay equations; hssv-model 1.6).
///
/// Before the first sample the signal is extrapolated linearly with a given pre-history slope
/// (`0` for the benchmark's constant initial history, the initial velocity for a straight past path).
/// After the last sample it is extrapolated with the last derivative (only reached when a delay is
/// shorter than an integration step, which the models refuse).
///
/// Samples older than `keep` seconds before the newest one are dropped, except one, so that every time
/// in `[newest - keep, newest]` stays interpolable. The buffer is part of the model state: it is
/// cloned, serialized and restored with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct History {
    width: usize,
    keep: f64,
    t: VecDeque<f64>,
    /// Values, `width` per sample, flattened.
    x: VecDeque<f64>,
    /// Time derivatives, `width` per sample, flattened.
    dx: VecDeque<f64>,
    pre_slope: Vec<f64>,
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
            t: VecDeque::from([t0]),
            x: x0.iter().copied().collect(),
            dx: dx0.iter().copied().collect(),
            pre_slope: pre_slope.to_vec(),
        }
    }

    /// Number of channels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of stored samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Always false: a history holds at least its initial sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Time of the newest sample.
    pub fn newest_time(&self) -> f64 {
        *self.t.back().expect("a history always holds a sample")
    }

    /// Appends a sample. A sample at the time of the newest one replaces it; an older one is a bug.
    pub fn push(&mut self, t: f64, x: &[f64], dx: &[f64]) {
        debug_assert!(x.len() == self.width && dx.len() == self.width);
        let newest = self.newest_time();
        assert!(t >= newest, "history samples must be pushed in time order");
        if t == newest {
            let n = self.x.len();
            for k in 0..self.width {
                self.x[n - self.width + k] = x[k];
                self.dx[n - self.width + k] = dx[k];
            }
        } else {
            self.t.push_back(t);
            self.x.extend(x.iter().copied());
            self.dx.extend(dx.iter().copied());
        }
        // Drop samples while the second-oldest is still older than the horizon.
        let horizon = t - self.keep;
        while self.t.len() > 2 && self.t[1] <= horizon {
            self.t.pop_front();
            self.x.drain(..self.width);
            self.dx.drain(..self.width);
        }
    }

    /// The index `j` (in `1..len`) of the first sample later than `t`, for `t` strictly inside the
    /// stored span. Samples are nearly uniform in time (internal steps, with one clipped step per
    /// communication step), so the index is first guessed from the span and then walked to; only
    /// when that takes more than a few steps does a binary search take over. This keeps a delay
    /// lookup O(1) where a plain binary search over a 24 ms history at 1e-5 s cost most of a step.
    fn upper_index(&self, t: f64) -> usize {
        const MAX_WALK: usize = 8;
        let n = self.t.len();
        let (first, last) = (self.t[0], self.t[n - 1]);
        let guess = ((t - first) / (last - first) * (n - 1) as f64) as usize;
        let mut j = guess.clamp(1, n - 1);
        for _ in 0..MAX_WALK {
            if self.t[j - 1] > t {
                j -= 1;
            } else if self.t[j] <= t {
                j += 1;
            } else {
                return j;
            }
            if j == 0 || j >= n {
                break;
            }
        }
        self.t.partition_point(|&ti| ti <= t)
    }

    /// The interpolated value at time `t`, written to `out` (length `width`).
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let w = self.width;
        let n = self.t.len();
        let first = self.t[0];
        if t <= first {
            for (k, o) in out.iter_mut().enumerate().take(w) {
                *o = self.x[k] + (t - first) * self.pre_slope[k];
            }
            return;
        }
        let last = self.t[n - 1];
        if t >= last {
            for (k, o) in out.iter_mut().enumerate().take(w) {
                *o = self.x[(n - 1) * w + k] + (t - last) * self.dx[(n - 1) * w + k];
            }
            return;
        }
        let j = self.upper_index(t);
        let i = j - 1;
        let (t0, t1) = (self.t[i], self.t[j]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        for (k, o) in out.iter_mut().enumerate().take(w) {
            *o = h00 * self.x[i * w + k]
                + h10 * h * self.dx[i * w + k]
                + h01 * self.x[j * w + k]
                + h11 * h * self.dx[j * w + k];
        }
    }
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
            let want = h.t.partition_point(|&ti| ti <= q);
            assert_eq!(h.upper_index(q), want, "t = {q}");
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
