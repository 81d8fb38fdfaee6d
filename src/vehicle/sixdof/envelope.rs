//! The flyable envelope: where the zero-incidence trim leaves the actuators room to manoeuvre.
//!
//! The benchmark geometry needs most of its elevator to trim at low speed and low cavitation
//! number (the fins are barely immersed: 28 % of the span at sigma = 0.02): at 60 m/s,
//! sigma = 0.020 the trim takes 96 % of `delta_max`, at 70 m/s 70 %. No controller tracks a rate
//! step there, because the step's own deflection does not fit. The flyable envelope is therefore
//! defined by trim authority: a point (V, sigma) is flyable when every trim deflection (cavitator
//! and fins) is at most [`TRIM_AUTHORITY_FRACTION`] of `delta_max`. The trim deflections fall
//! monotonically with sigma at every speed (deeper immersion, more fin lift per radian), so the
//! envelope is `sigma >= sigma_min(V)` inside the design box, found by bisection.

use super::PlantError;
use super::cavity::{self, CavityMode};
use super::params::PlantParams;
use super::plant::{MAX_INCIDENCE, Vehicle, rigid_rhs, transom_query};
use super::trim::{NewtonEnd, TRIM_TOLERANCE, newton2, trim};
use serde::{Deserialize, Serialize};

/// Largest share of `delta_max` a trim deflection may take for the point to be flyable (-).
/// RECONSTRUCTED (project choice): 40 % of the travel is left for the manoeuvre and the loop; a
/// q step of 0.1 rad/s needs about 0.12 rad more elevator at (70, 0.0225), where the trim takes
/// 0.195 of 0.35 rad.
pub const TRIM_AUTHORITY_FRACTION: f64 = 0.6;

/// Largest |trim deflection| over the six channels, as a fraction of `delta_max` (-).
pub fn trim_authority(params: &PlantParams, speed: f64, sigma: f64) -> Result<f64, PlantError> {
    let tr = trim(params, speed, sigma)?;
    let d = tr.inputs.deflections();
    let largest = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Ok(largest / params.delta_max)
}

/// A quasi-steady pull-up: the deflections that hold a body pitch rate with the incidence where
/// they are smallest, short of planing ([`pull_up`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PullUp {
    /// Largest |deflection| (cavitator pitch, elevator) over `delta_max` at the best incidence
    /// (-); above 1 no incidence short of planing lets the actuators hold the rate.
    pub authority: f64,
    /// The incidence at which that is reached \[rad\] (angle of attack, same sign as `q`).
    pub alpha: f64,
    /// The incidence at which the transom reaches the cavity wall \[rad\] (the end of the search).
    pub alpha_wall: f64,
    /// Cavitator pitch deflection at `alpha` \[rad\].
    pub delta_c_pitch: f64,
    /// Elevator `delta_f1 = -delta_f3` at `alpha` \[rad\].
    pub delta_e: f64,
    /// The same pull-up held with the transom planing on the cavity wall, at best over the
    /// incidences from the wall to twice it (`None` where no steady solution was found there).
    pub on_the_wall: Option<WallRide>,
}

/// A steady pull-up with the transom planing on the cavity wall: the planing force carries part
/// of the normal force ([`pull_up`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WallRide {
    /// Largest |deflection| (cavitator pitch, elevator) over `delta_max` at `alpha` (-).
    pub authority: f64,
    /// The incidence at which that is reached \[rad\] (past the wall: `|alpha| > alpha_wall`).
    pub alpha: f64,
    /// The transom's planing immersion there \[m\] (> 0).
    pub immersion: f64,
    /// Cavitator pitch deflection at `alpha` \[rad\].
    pub delta_c_pitch: f64,
    /// Elevator `delta_f1 = -delta_f3` at `alpha` \[rad\].
    pub delta_e: f64,
}

/// Incidences searched between 0 and the cavity wall by [`pull_up`].
pub const PULL_UP_INCIDENCES: usize = 48;

/// How much of `delta_max` a steady pull-up at body pitch rate `q` \[rad/s\] needs at
/// `(speed, sigma)`, at best over the incidences that keep the transom off the cavity wall.
///
/// To hold `q` the vehicle must turn its velocity with its body: a normal force of
/// `m (g + V q)` at `theta = 0`, split between the cavitator and the fins by the pitch-moment
/// balance. The deflections alone give that force at zero incidence only when the trim
/// leaves room for a factor `(g + V q)/g`; incidence adds lift at the cavitator and the fins
/// (and, as the transom sinks toward the wall, fin immersion), but past the wall the transom
/// planes. So this solves `w_dot = q_dot = 0` for (cavitator pitch, elevator) at
/// [`PULL_UP_INCIDENCES`] + 1 incidences from 0 to the wall, and returns the smallest largest
/// deflection. Quasi-steady, with the memory-free tube cavity (docs/interfaces.md 3): in a pull-up
/// the memory cavity follows the nose's curved path and sits farther from the transom, so the wall
/// comes at a smaller incidence and the true need is at least this. A transient can still borrow
/// a little from a growing incidence (`w_dot > 0`) before the wall.
///
/// Past the wall the planing force of the transom (docs/model.md 2.5) adds lift at the tail, where
/// the fins give theirs, so the elevator it relieves can be large: [`PullUp::on_the_wall`] is the
/// same search over the incidences from the wall to twice it, with the planing force in the
/// balance. The spec allows planing; whether a controller can settle on the wall is another
/// question (a stiff one-sided contact), which this does not answer.
///
/// Errors as [`trim`], and `trim` when the pitch equations have no solution at some incidence.
pub fn pull_up(params: &PlantParams, speed: f64, sigma: f64, q: f64) -> Result<PullUp, PlantError> {
    let pitch = PitchPlane::new(params, speed, sigma, q)?;
    let wall = pitch.wall()?;
    let mut y = [pitch.trim[0], pitch.trim[1]];
    let mut best: Option<PullUp> = None;
    for k in 0..=PULL_UP_INCIDENCES {
        let alpha = wall * k as f64 / PULL_UP_INCIDENCES as f64;
        // Newton from the previous incidence's solution.
        y = pitch.solve(alpha, y)?;
        let authority = y[0].abs().max(y[1].abs()) / params.delta_max;
        if best.is_none_or(|b| authority < b.authority) {
            best = Some(PullUp {
                authority,
                alpha,
                alpha_wall: wall,
                delta_c_pitch: y[0],
                delta_e: y[1],
                on_the_wall: None,
            });
        }
    }
    let mut best = best.ok_or_else(|| PlantError::new("trim", "pull-up: no incidence searched"))?;
    best.on_the_wall = pitch.on_the_wall(params, wall, y);
    Ok(best)
}

/// The steady pull-up of [`pull_up`] at one incidence `alpha` \[rad\] (same sign as `q`; past the
/// cavity wall the planing force is in the balance): the rigid state (`theta = 0`,
/// `u = V cos alpha`, `w = V sin alpha`, the rate `q`), the deflections `(delta_c_pitch,
/// delta_e)` \[rad\] and the planing immersion \[m\] (negative: clear of the wall). For the
/// analysis of the loop at that point ([`super::linearize_about`]). Newton continued from the
/// trim over 16 incidences up to `alpha`.
///
/// Errors as [`pull_up`].
pub fn pull_up_at(
    params: &PlantParams,
    speed: f64,
    sigma: f64,
    q: f64,
    alpha: f64,
) -> Result<([f64; 12], [f64; 2], f64), PlantError> {
    let pitch = PitchPlane::new(params, speed, sigma, q)?;
    let mut y = pitch.trim;
    const STEPS: usize = 16;
    for k in 1..=STEPS {
        y = pitch.solve(alpha * k as f64 / STEPS as f64, y)?;
    }
    let immersion = pitch.eval(alpha, y)?.1;
    Ok((pitch.state(alpha), y, immersion))
}

/// The pitch plane of a steady pull-up at `(speed, sigma)` and body pitch rate `q`, for
/// [`pull_up`]: `theta = 0`, `u = V cos alpha`, `w = V sin alpha`, the tube cavity.
struct PitchPlane {
    vehicle: Vehicle,
    speed: f64,
    sigma: f64,
    q: f64,
    thrust: f64,
    /// The zero-incidence level trim's (cavitator pitch, elevator) \[rad\].
    trim: [f64; 2],
}

impl PitchPlane {
    fn new(params: &PlantParams, speed: f64, sigma: f64, q: f64) -> Result<Self, PlantError> {
        let tr = trim(params, speed, sigma)?;
        Ok(PitchPlane {
            vehicle: Vehicle::new(params.clone())?,
            speed,
            sigma,
            q,
            thrust: tr.inputs.thrust,
            trim: [tr.inputs.delta_c_pitch, tr.inputs.delta_f[0]],
        })
    }

    /// `(w_dot, q_dot)` and the planing immersion (negative: the transom clears the wall) at
    /// incidence `alpha` with deflections `y = (delta_c_pitch, delta_e)`.
    fn eval(&self, alpha: f64, y: [f64; 2]) -> Result<([f64; 2], f64), PlantError> {
        let v = &self.vehicle;
        let x = self.state(alpha);
        let query = transom_query(v, 0.0, &x, 0.0, self.sigma);
        let section = cavity::section(v.params(), CavityMode::Tube, &query)?;
        let defl = [y[0], 0.0, y[1], 0.0, -y[1], 0.0];
        let e = rigid_rhs(v, &x, &defl, self.thrust, self.sigma, &section)?;
        Ok(([e.rigid_dot[2], e.rigid_dot[4]], e.planing.immersion))
    }

    /// The rigid state at incidence `alpha`: `theta = 0`, `u = V cos alpha`, `w = V sin alpha`,
    /// the rate `q`.
    fn state(&self, alpha: f64) -> [f64; 12] {
        let mut x = [0.0; 12];
        x[0] = self.speed * alpha.cos();
        x[2] = self.speed * alpha.sin();
        x[4] = self.q;
        x
    }

    /// The incidence (sign of `q`) at which the transom reaches the cavity wall, to 1e-7 rad
    /// (bisection on the planing immersion), at most [`MAX_INCIDENCE`].
    fn wall(&self) -> Result<f64, PlantError> {
        let clear =
            |alpha: f64| -> Result<bool, PlantError> { Ok(self.eval(alpha, [0.0; 2])?.1 < 0.0) };
        let end = if self.q < 0.0 {
            -MAX_INCIDENCE
        } else {
            MAX_INCIDENCE
        };
        if !clear(0.0)? {
            return Ok(0.0);
        }
        if clear(end)? {
            return Ok(end);
        }
        bisect(0.0, end, 1e-7, clear)
    }

    /// `w_dot = q_dot = 0` for `(delta_c_pitch, delta_e)` at incidence `alpha`, from `y`
    /// ([`newton2`], as the trim).
    fn solve(&self, alpha: f64, y: [f64; 2]) -> Result<[f64; 2], PlantError> {
        match newton2(|y| Ok(self.eval(alpha, y)?.0), y, TRIM_TOLERANCE)? {
            (y, NewtonEnd::Converged) => Ok(y),
            _ => Err(PlantError::new(
                "trim",
                format!(
                    "pull-up at V = {}, sigma = {}, q = {} rad/s: no steady solution at alpha = {alpha:.5} rad",
                    self.speed, self.sigma, self.q
                ),
            )),
        }
    }
}

impl PitchPlane {
    /// The best steady pull-up over [`PULL_UP_INCIDENCES`] + 1 incidences from past the `wall`
    /// to twice it (at most [`MAX_INCIDENCE`]), Newton continued from `y`, the solution at the
    /// wall; `None` when Newton fails at one of them (the search stops there).
    fn on_the_wall(&self, params: &PlantParams, wall: f64, mut y: [f64; 2]) -> Option<WallRide> {
        let end = (2.0 * wall).clamp(-MAX_INCIDENCE, MAX_INCIDENCE);
        let mut best: Option<WallRide> = None;
        for k in 1..=PULL_UP_INCIDENCES {
            let alpha = wall + (end - wall) * k as f64 / PULL_UP_INCIDENCES as f64;
            y = self.solve(alpha, y).ok()?;
            let immersion = self.eval(alpha, y).ok()?.1;
            let authority = y[0].abs().max(y[1].abs()) / params.delta_max;
            if immersion > 0.0 && best.is_none_or(|b| authority < b.authority) {
                best = Some(WallRide {
                    authority,
                    alpha,
                    immersion,
                    delta_c_pitch: y[0],
                    delta_e: y[1],
                });
            }
        }
        best
    }
}

/// Bisection of a bracket whose end `good` passes `test` and whose end `bad` does not, until the
/// two are within `tol`: the last point that passed. Both ends move toward each other, whichever
/// side of `bad` `good` lies on.
fn bisect(
    mut good: f64,
    mut bad: f64,
    tol: f64,
    test: impl Fn(f64) -> Result<bool, PlantError>,
) -> Result<f64, PlantError> {
    while (good - bad).abs() > tol {
        let mid = 0.5 * (good + bad);
        if test(mid)? {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Ok(good)
}

/// The flyable envelope over a speed grid: the smallest flyable sigma per speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The trim-authority fraction that defines it (-).
    pub trim_authority_fraction: f64,
    /// Speeds (m/s), strictly increasing.
    #[serde(rename = "V")]
    pub speeds: Vec<f64>,
    /// The smallest flyable sigma at each speed (-); between speeds linear. `null` where no
    /// sigma of the box is flyable.
    pub sigma_min: Vec<Option<f64>>,
    /// The largest sigma the envelope considers (the design box's upper edge) (-).
    pub sigma_max: f64,
}

impl Envelope {
    /// The envelope at `speeds` over sigma in `[sigma_lo, sigma_hi]`, `sigma_min` to 1e-6.
    pub fn compute(
        params: &PlantParams,
        speeds: &[f64],
        sigma_lo: f64,
        sigma_hi: f64,
        fraction: f64,
    ) -> Result<Envelope, PlantError> {
        let mut sigma_min = Vec::with_capacity(speeds.len());
        for &v in speeds {
            let ok = |s: f64| -> Result<bool, PlantError> {
                Ok(trim_authority(params, v, s)? <= fraction)
            };
            let found = if ok(sigma_lo)? {
                Some(sigma_lo)
            } else if !ok(sigma_hi)? {
                None
            } else {
                Some(bisect(sigma_hi, sigma_lo, 1e-6, ok)?)
            };
            sigma_min.push(found);
        }
        Ok(Envelope {
            trim_authority_fraction: fraction,
            speeds: speeds.to_vec(),
            sigma_min,
            sigma_max: sigma_hi,
        })
    }

    /// The smallest flyable sigma at speed `v` (linear between the tabulated speeds; `None`
    /// outside the speed range or where a neighbouring speed has none).
    pub fn sigma_min_at(&self, v: f64) -> Option<f64> {
        let n = self.speeds.len();
        if n == 0 || !(self.speeds[0]..=self.speeds[n - 1]).contains(&v) {
            return None;
        }
        let k = self
            .speeds
            .partition_point(|&s| s <= v)
            .clamp(1, n.max(2) - 1);
        if n == 1 {
            return self.sigma_min[0];
        }
        let (a, b) = (self.sigma_min[k - 1]?, self.sigma_min[k]?);
        let t = (v - self.speeds[k - 1]) / (self.speeds[k] - self.speeds[k - 1]);
        Some(a + t * (b - a))
    }

    /// Whether (V, sigma) lies in the flyable envelope (with a 1e-9 tolerance on sigma).
    pub fn contains(&self, v: f64, sigma: f64) -> bool {
        self.sigma_min_at(v)
            .is_some_and(|s| sigma >= s - 1e-9 && sigma <= self.sigma_max + 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trim authorities the issue and the README quote, recomputed: 96 % at (60, 0.020),
    /// 70 % at (70, 0.020), and the points the envelope campaign flies on either side of the
    /// 60 % boundary.
    #[test]
    fn trim_authority_matches_the_quoted_figures_and_bounds_the_envelope() {
        let p = PlantParams::default();
        let a = |v, s| trim_authority(&p, v, s).unwrap();
        assert!((a(60.0, 0.020) - 0.955).abs() < 0.01, "{}", a(60.0, 0.020));
        assert!((a(70.0, 0.020) - 0.70).abs() < 0.01, "{}", a(70.0, 0.020));
        let env = Envelope::compute(&p, &[60.0, 70.0, 80.0, 100.0], 0.020, 0.035, 0.6).unwrap();
        // At 80 and 100 m/s every sigma of the box is flyable.
        assert_eq!(env.sigma_min[2], Some(0.020));
        assert_eq!(env.sigma_min[3], Some(0.020));
        // At 60 m/s the boundary lies between 0.025 (63 %) and 0.0275 (52 %).
        let s60 = env.sigma_min[0].unwrap();
        assert!(s60 > 0.025 && s60 < 0.0275, "{s60}");
        assert!((a(60.0, s60) - 0.6).abs() < 1e-3);
        assert!(env.contains(60.0, 0.0275) && !env.contains(60.0, 0.025));
        assert!(env.contains(90.0, 0.020) && !env.contains(110.0, 0.03));
    }

    /// Without a rate and an incidence the pull-up's equations are the trim's: the same
    /// deflections (the tube and the frozen cavity coincide in straight flight).
    #[test]
    fn the_pull_up_at_rest_is_the_trim() {
        let p = PlantParams::default();
        for (v, s) in [(60.0, 0.0275), (100.0, 0.020), (75.0, 0.035)] {
            let pitch = PitchPlane::new(&p, v, s, 0.0).unwrap();
            let y = pitch.solve(0.0, [0.0, 0.0]).unwrap();
            assert!((y[0] - pitch.trim[0]).abs() < 1e-8 && (y[1] - pitch.trim[1]).abs() < 1e-8);
        }
    }

    /// The figures of the robustness analysis (README "The controller", issue 10): a +0.1 rad/s
    /// pull-up at (60, 0.0275) needs 59 % of delta_max for the nominal plant, with the transom at
    /// the wall (29 mrad), against 52 % to trim; the heaviest plant of the +-20 % campaign with the
    /// weakest fins (plant 126: mass_scale 1.186, fin_effectiveness 0.460, C_x0 0.663) needs 106 %,
    /// i.e. it can hold the step only by planing. The wall is where the planing immersion changes
    /// sign, and the need falls with incidence up to it.
    #[test]
    fn a_pull_up_needs_the_quoted_authority_at_the_cavity_wall() {
        let p = PlantParams::default();
        let nominal = pull_up(&p, 60.0, 0.0275, 0.1).unwrap();
        assert!((nominal.authority - 0.594).abs() < 0.005, "{nominal:?}");
        assert!((nominal.alpha_wall - 0.029).abs() < 0.001, "{nominal:?}");
        assert_eq!(nominal.alpha, nominal.alpha_wall);
        let heavy = PlantParams {
            mass_scale: 1.186,
            inertia_scale: 0.948,
            fin_effectiveness: 0.460,
            c_x0: 0.663,
            ..p.clone()
        };
        let h = pull_up(&heavy, 60.0, 0.0275, 0.1).unwrap();
        assert!((h.authority - 1.06).abs() < 0.01, "{h:?}");
        let pitch = PitchPlane::new(&heavy, 60.0, 0.0275, 0.1).unwrap();
        assert!(pitch.eval(h.alpha_wall, [0.0; 2]).unwrap().1 < 0.0);
        assert!(pitch.eval(h.alpha_wall + 1e-6, [0.0; 2]).unwrap().1 > 0.0);
        // More lift is needed than to trim: the (g + V q)/g of the normal force, less what the
        // incidence gives.
        let at_zero = pitch.solve(0.0, pitch.trim).unwrap();
        let ratio = at_zero[1] / pitch.trim[1];
        assert!(ratio > 1.4 && ratio < (9.81 + 6.0) / 9.81 + 0.05, "{ratio}");
    }

    /// The pull-up at one incidence is a steady state of the pitch equations, clear of the wall
    /// and past it; and linearized there with the tube (quasi-steady) cavity, the planing's pitch
    /// moment answers the cavitator's incidence `(w - q x_c)/V` (the tube follows the
    /// cavitator's velocity `w - q x_c`): its derivative in q is `-x_c` times its derivative in w,
    /// `x_c = x_g` the cavitator's distance ahead of the c.g. Across the wall `M_w` grows about
    /// seventyfold (-4.4 to -302 1/(m s) at (60, 0.0275), 1 mrad either side): the stiff contact
    /// the loop meets there.
    #[test]
    fn the_planing_moment_on_the_wall_answers_the_cavitators_incidence() {
        use crate::vehicle::sixdof::{LinearCavity, PlantInputs, linearize_about, trim};
        let p = PlantParams::default();
        let (v, s, q) = (60.0, 0.0275, 0.1);
        let wall = pull_up(&p, v, s, q).unwrap().alpha_wall;
        let tr = trim(&p, v, s).unwrap();
        let pitch = PitchPlane::new(&p, v, s, q).unwrap();
        let m = |alpha: f64| {
            let (x, y, immersion) = pull_up_at(&p, v, s, q, alpha).unwrap();
            let (res, imm) = pitch.eval(alpha, y).unwrap();
            assert!(res[0].abs() < 1e-6 && res[1].abs() < 1e-6, "{res:?}");
            assert_eq!(imm, immersion);
            let inputs = PlantInputs {
                delta_c_pitch: y[0],
                delta_f: [y[1], 0.0, -y[1], 0.0],
                ..tr.inputs
            };
            let lin = linearize_about(&p, &x, &inputs, LinearCavity::QuasiSteady).unwrap();
            let a = lin.a_matrix();
            let (iq, iw) = (lin.state_index("q").unwrap(), lin.state_index("w").unwrap());
            (a[(iq, iw)], a[(iq, iq)], immersion)
        };
        let (mw0, mq0, clear) = m(wall - 1e-3);
        let (mw1, mq1, planing) = m(wall + 1e-3);
        assert!(clear < 0.0 && planing > 0.0);
        let x_c = p.derive().unwrap().x_g;
        let ratio = (mq1 - mq0) / (mw1 - mw0);
        assert!((ratio + x_c).abs() < 0.01 * x_c, "{ratio} vs -{x_c}");
        assert!((mw1 - mw0).abs() > 50.0 * mw0.abs(), "{mw0} -> {mw1}");
    }

    /// Past the wall the planing force carries the tail's share of the normal force, so the same
    /// plants hold the pull-up with little deflection: the nominal plant with 15 % of delta_max
    /// (elevator near 0, 1.8 mrad past the wall, 3.3 mm immersion), plant 126 with 27 % (5.3 mm).
    /// The steady state the robustness misses lack is therefore not beyond the actuators; it is
    /// on the wall (README "The controller", issue 10).
    #[test]
    fn a_pull_up_on_the_cavity_wall_needs_little_deflection() {
        let p = PlantParams::default();
        let heavy = PlantParams {
            mass_scale: 1.186,
            inertia_scale: 0.948,
            fin_effectiveness: 0.460,
            c_x0: 0.663,
            ..p.clone()
        };
        for (params, authority, immersion) in [(&p, 0.149, 0.0033), (&heavy, 0.269, 0.0053)] {
            let pu = pull_up(params, 60.0, 0.0275, 0.1).unwrap();
            let ride = pu.on_the_wall.unwrap();
            assert!((ride.authority - authority).abs() < 0.005, "{ride:?}");
            assert!((ride.immersion - immersion).abs() < 0.0003, "{ride:?}");
            assert!(ride.alpha > pu.alpha_wall && ride.alpha < 2.0 * pu.alpha_wall);
            assert!(ride.delta_e.abs() < 0.5 * pu.delta_e.abs(), "{pu:?}");
            // It is a steady state: the pitch equations hold there, with the transom planing.
            let pitch = PitchPlane::new(params, 60.0, 0.0275, 0.1).unwrap();
            let (res, imm) = pitch
                .eval(ride.alpha, [ride.delta_c_pitch, ride.delta_e])
                .unwrap();
            assert!(res[0].abs() < 1e-6 && res[1].abs() < 1e-6, "{res:?}");
            assert_eq!(imm, ride.immersion);
        }
    }
}
