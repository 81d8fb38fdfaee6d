//! Multilinear interpolation on a rectilinear grid (docs/interfaces.md 5): where a scheduling point
//! sits (its cell, after clamping it to the gridded box) and the weights of the cell's corners.
//!
//! The one definition of it: the controller runtime ([`super::runtime`]) blends its tables with
//! it, and the synthesis (`hssv-synth`) interpolates its grid controllers and plants with it, so
//! the synthesis's checks evaluate the controller as the FMU does.
//!
//! The points are stored row-major: the first parameter outermost, the last innermost. A point
//! clamped to the box is never extrapolated. On an interior grid line the cell above it is used
//! (the last cell at the upper edge), where the lower corners carry the whole weight: the value is
//! the same from either side, and so are the weights that are not zero.

/// Most scheduling parameters a grid has (fixed-size arrays keep the runtime's step
/// allocation-light).
pub const MAX_PARAMS: usize = 4;

/// Where a scheduling point sits in a [`Grid`]: the cell, the fractions inside it, and which
/// parameters were clamped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub(super) np: usize,
    /// Per parameter: the index of the cell's lower breakpoint.
    pub(super) lo: [usize; MAX_PARAMS],
    /// Per parameter: the fraction of the cell below the point, in [0, 1].
    pub(super) t: [f64; MAX_PARAMS],
    /// Per parameter: 1 / the cell's width (0 for a parameter with a single breakpoint).
    pub(super) inv_dx: [f64; MAX_PARAMS],
    /// Whether parameter j was outside the grid and clamped.
    pub clamped: [bool; MAX_PARAMS],
    /// The clamped scheduling values.
    pub rho: [f64; MAX_PARAMS],
}

impl Cell {
    /// The multilinear weight of corner `bits` (bit j set: the upper breakpoint of parameter j),
    /// or its derivative with respect to parameter `d`.
    #[inline]
    pub fn weight(&self, bits: u32, d: Option<usize>) -> f64 {
        let mut w = 1.0;
        for j in 0..self.np {
            let up = (bits >> j) & 1 == 1;
            w *= match (Some(j) == d, up) {
                (false, true) => self.t[j],
                (false, false) => 1.0 - self.t[j],
                (true, true) => self.inv_dx[j],
                (true, false) => -self.inv_dx[j],
            };
        }
        w
    }
}

/// Why [`Grid::new`] refuses its breakpoints.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GridError {
    /// Not 1 to [`MAX_PARAMS`] parameters.
    #[error("{0} scheduling parameters; a grid has 1 to {MAX_PARAMS}")]
    ParameterCount(usize),
    /// The breakpoints of parameter `0` are empty, non-finite or not strictly increasing.
    #[error("breakpoints of parameter {0} must be finite and strictly increasing")]
    Breakpoints(usize),
}

/// The breakpoints of a rectilinear grid, 1 to [`MAX_PARAMS`] parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    breakpoints: Vec<Vec<f64>>,
    strides: [usize; MAX_PARAMS],
}

impl Grid {
    /// A grid over one breakpoint list per parameter; each must be non-empty, finite and strictly
    /// increasing.
    pub fn new(breakpoints: Vec<Vec<f64>>) -> Result<Grid, GridError> {
        let np = breakpoints.len();
        if !(1..=MAX_PARAMS).contains(&np) {
            return Err(GridError::ParameterCount(np));
        }
        for (j, bp) in breakpoints.iter().enumerate() {
            if bp.is_empty()
                || bp.windows(2).any(|w| w[0] >= w[1])
                || bp.iter().any(|x| !x.is_finite())
            {
                return Err(GridError::Breakpoints(j));
            }
        }
        let mut strides = [0; MAX_PARAMS];
        let mut acc = 1;
        for j in (0..np).rev() {
            strides[j] = acc;
            acc *= breakpoints[j].len();
        }
        Ok(Grid {
            breakpoints,
            strides,
        })
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.breakpoints.len()
    }

    /// The breakpoints, one list per parameter.
    pub fn breakpoints(&self) -> &[Vec<f64>] {
        &self.breakpoints
    }

    /// Number of grid points.
    pub fn n_points(&self) -> usize {
        self.breakpoints.iter().map(Vec::len).product()
    }

    /// Locates `rho` (its first [`Grid::n_params`] entries) in the grid, clamping it to the box.
    #[inline]
    pub fn locate(&self, rho: &[f64]) -> Cell {
        let mut c = Cell {
            np: self.breakpoints.len(),
            lo: [0; MAX_PARAMS],
            t: [0.0; MAX_PARAMS],
            inv_dx: [0.0; MAX_PARAMS],
            clamped: [false; MAX_PARAMS],
            rho: [0.0; MAX_PARAMS],
        };
        for (j, bp) in self.breakpoints.iter().enumerate() {
            let (first, last) = (bp[0], bp[bp.len() - 1]);
            let r = rho[j].clamp(first, last);
            c.clamped[j] = rho[j] < first || rho[j] > last;
            c.rho[j] = r;
            if bp.len() == 1 {
                continue;
            }
            // The cell [b_lo, b_lo+1) holding r; the last cell at the upper edge.
            let lo = bp
                .partition_point(|&b| b <= r)
                .saturating_sub(1)
                .min(bp.len() - 2);
            let dx = bp[lo + 1] - bp[lo];
            c.lo[j] = lo;
            c.t[j] = (r - bp[lo]) / dx;
            c.inv_dx[j] = 1.0 / dx;
        }
        c
    }

    /// Calls `f(flat point index, corner bits)` for every corner of a cell (bit j set: the upper
    /// breakpoint of parameter j), in increasing `bits`.
    #[inline]
    pub fn corners(&self, c: &Cell, mut f: impl FnMut(usize, u32)) {
        let np = self.breakpoints.len();
        'corner: for bits in 0u32..(1 << np) {
            let mut idx = 0;
            for j in 0..np {
                let up = (bits >> j) & 1 == 1;
                if up && c.inv_dx[j] == 0.0 {
                    continue 'corner; // a parameter with a single breakpoint has one corner
                }
                idx += (c.lo[j] + usize::from(up)) * self.strides[j];
            }
            f(idx, bits);
        }
    }

    /// The interpolation weights at `rho` (clamped): `(flat point index, weight)` for every corner
    /// of its cell whose weight is not zero, in the order of [`Grid::corners`]. A value
    /// interpolated as `Σ w · value[index]` in this order is the runtime's to the last bit.
    pub fn weights(&self, rho: &[f64]) -> Vec<(usize, f64)> {
        let c = self.locate(rho);
        let mut out = Vec::with_capacity(1 << self.breakpoints.len());
        self.corners(&c, |idx, bits| {
            let w = c.weight(bits, None);
            if w != 0.0 {
                out.push((idx, w));
            }
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn interp(g: &Grid, values: &[f64], rho: &[f64]) -> f64 {
        g.weights(rho).iter().map(|&(i, w)| w * values[i]).sum()
    }

    #[test]
    fn a_multilinear_function_is_reproduced_and_clamped() {
        let g = Grid::new(vec![vec![60.0, 70.0, 75.0, 90.0], vec![0.02, 0.025, 0.035]]).unwrap();
        assert_eq!((g.n_params(), g.n_points()), (2, 12));
        let f = |v: f64, s: f64| 1.5 - 0.02 * v + 40.0 * s + 0.7 * v * s;
        let values: Vec<f64> = g.breakpoints()[0]
            .iter()
            .flat_map(|&v| g.breakpoints()[1].iter().map(move |&s| f(v, s)))
            .collect();
        for (v, s) in [
            (60.0, 0.02),
            (63.3, 0.021),
            (70.0, 0.03),
            (88.0, 0.035),
            (90.0, 0.02),
        ] {
            let got = interp(&g, &values, &[v, s]);
            assert!((got - f(v, s)).abs() < 1e-12, "({v}, {s}): {got}");
        }
        // Outside the box: the value at the clamped point, and the clamp reported.
        let got = interp(&g, &values, &[95.0, 0.01]);
        assert!((got - f(90.0, 0.02)).abs() < 1e-12);
        let c = g.locate(&[95.0, 0.03]);
        assert_eq!((c.clamped[0], c.clamped[1], c.rho[0]), (true, false, 90.0));
    }

    #[test]
    fn weights_are_positive_sum_to_one_and_a_grid_point_has_one() {
        let g = Grid::new(vec![vec![0.0, 1.0, 3.0], vec![10.0, 20.0]]).unwrap();
        for rho in [[0.3, 12.0], [2.5, 19.0], [1.0, 15.0], [3.0, 20.0]] {
            let w = g.weights(&rho);
            assert!(w.iter().all(|&(_, x)| x > 0.0), "{rho:?}: {w:?}");
            assert!((w.iter().map(|x| x.1).sum::<f64>() - 1.0).abs() < 1e-15);
        }
        // On an interior grid line the cell above is used; the lower corners carry the weight.
        assert_eq!(g.weights(&[1.0, 20.0]), vec![(3, 1.0)]);
        assert_eq!(g.locate(&[1.0, 20.0]).lo[0], 1);
        // Row-major, the first parameter outermost; corners in increasing bits (parameter 0 first).
        let w = g.weights(&[0.5, 15.0]);
        let idx: Vec<usize> = w.iter().map(|x| x.0).collect();
        assert_eq!(idx, vec![0, 2, 1, 3]);
    }

    #[test]
    fn a_single_breakpoint_has_one_corner_and_bad_grids_are_refused() {
        let g = Grid::new(vec![vec![80.0], vec![0.0, 1.0]]).unwrap();
        assert_eq!(g.weights(&[75.0, 0.25]), vec![(0, 0.75), (1, 0.25)]);
        for bad in [
            vec![],
            vec![vec![]],
            vec![vec![1.0, 1.0]],
            vec![vec![0.0, f64::NAN]],
            vec![vec![0.0]; MAX_PARAMS + 1],
        ] {
            assert!(Grid::new(bad.clone()).is_err(), "{bad:?}");
        }
    }
}
