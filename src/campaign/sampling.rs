//! Seeded samplers for the Monte Carlo part of a campaign: independent draws, Latin hypercube and
//! Sobol, in the unit cube, and the maps from the unit cube to the parameter distributions.
//!
//! Reproducibility: every random stream is a ChaCha8 generator ([`rand_chacha`], whose output is
//! fixed by its algorithm, unlike `rand`'s `StdRng`) seeded from the campaign seed and a stream
//! number by [`stream`]: independent draws use one stream per sample (sample `i` is the same
//! whatever the number of samples or jobs), the Latin hypercube one stream for its
//! permutations and offsets. The Sobol sequence is deterministic (no scrambling); its direction
//! numbers are those of Joe and Kuo ("new-joe-kuo-6.21201", dimensions 2 to 12, the primitive
//! polynomials and initial m values as published on their page: S. Joe, F. Y. Kuo, "Constructing
//! Sobol sequences with better two-dimensional projections", SIAM J. Sci. Comput. 30 (2008)),
//! generated in the Gray-code order of Antonov and Saleev.

use super::SamplingError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A ChaCha8 generator for stream `stream` of the campaign seed `seed`: the seed goes in the key,
/// the stream number in ChaCha's stream field, so the streams never overlap.
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// `n` independent uniform points in `[0, 1)^dim`; point `i` comes from stream `i` of `seed`.
pub fn independent(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            let mut r = stream(seed, i as u64);
            (0..dim).map(|_| r.r#gen::<f64>()).collect()
        })
        .collect()
}

/// A Latin hypercube of `n` points in `[0, 1)^dim`: along every dimension each of the `n`
/// strata `[k/n, (k+1)/n)` holds exactly one point (at a uniform offset within it), the strata
/// paired across dimensions by independent random permutations (Fisher-Yates).
pub fn latin_hypercube(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut r = stream(seed, u64::MAX);
    let mut points = vec![vec![0.0; dim]; n];
    for d in 0..dim {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = r.gen_range(0..=i);
            perm.swap(i, j);
        }
        for (i, p) in points.iter_mut().enumerate() {
            p[d] = (perm[i] as f64 + r.r#gen::<f64>()) / n as f64;
        }
    }
    points
}

/// Joe-Kuo direction-number data for dimensions 2..: (degree s, polynomial coefficients a,
/// initial m_1..m_s).
const JOE_KUO: [(u32, u32, &[u32]); 11] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
];

/// The largest dimension [`sobol`] supports.
pub const SOBOL_MAX_DIM: usize = JOE_KUO.len() + 1;

const BITS: usize = 32;

/// Direction numbers `v_k = m_k 2^(32-k)` of one dimension (`d` counted from 0).
fn directions(d: usize) -> [u32; BITS] {
    let mut v = [0u32; BITS];
    if d == 0 {
        for (k, x) in v.iter_mut().enumerate() {
            *x = 1u32 << (BITS - 1 - k);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[d - 1];
    let s = s as usize;
    for k in 0..s.min(BITS) {
        v[k] = m[k] << (BITS - 1 - k);
    }
    for k in s..BITS {
        let mut x = v[k - s] ^ (v[k - s] >> s);
        for j in 1..s {
            if (a >> (s - 1 - j)) & 1 == 1 {
                x ^= v[k - j];
            }
        }
        v[k] = x;
    }
    v
}

/// The first `n` points of the `dim`-dimensional Sobol sequence, starting with the origin
/// (point 0) as the sequence is defined; `dim` at most [`SOBOL_MAX_DIM`].
pub fn sobol(n: usize, dim: usize) -> Result<Vec<Vec<f64>>, SamplingError> {
    if dim > SOBOL_MAX_DIM {
        return Err(SamplingError::Dimensions {
            dim,
            max: SOBOL_MAX_DIM,
        });
    }
    if n as u64 > 1u64 << BITS {
        return Err(SamplingError::Points { bits: BITS });
    }
    let v: Vec<[u32; BITS]> = (0..dim).map(directions).collect();
    let mut x = vec![0u32; dim];
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        out.push(
            x.iter()
                .map(|&b| b as f64 / 2f64.powi(BITS as i32))
                .collect(),
        );
        // Gray code: the next point flips the direction number of the lowest zero bit of i.
        let c = (!i).trailing_zeros() as usize;
        if c < BITS {
            for d in 0..dim {
                x[d] ^= v[d][c];
            }
        }
    }
    Ok(out)
}

/// The standard normal distribution function, through erfc in the Abramowitz-Stegun form 7.1.26
/// (absolute error below 1.5e-7: enough to place truncation bounds of samples).
pub fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erfc = poly * (-z * z).exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

/// The standard normal quantile (inverse of [`normal_cdf`]) by P. J. Acklam's rational
/// approximation (relative error below 1.2e-9) for `p` in (0, 1).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}
