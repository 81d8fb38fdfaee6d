//! The physical domains of the FMUs' inputs, declared as `min`/`max` in `modelDescription.xml` and
//! enforced by the shell on every write (a value outside is refused with fmi2Discard and a message
//! naming the variable and its domain; the variable keeps its value).
//!
//! These are the widest ranges in which the inputs mean something physically, independent of the
//! parameters; narrower, parameter-dependent limits (the cavity clearing the body at the transom,
//! the actuator limit `delta_max`, the controller's gridded envelope) stay the models' own checks.
//! All values are project decisions, not taken from the literature.

/// Largest magnitude of a commanded deflection (rad): a quarter turn. A fin or cavitator at 90
/// degrees is edge-on to the flow; anything beyond is not a deflection. The actuator limit
/// `delta_max` (default 0.35 rad) clamps what is applied.
pub const DEFLECTION_MAX: f64 = std::f64::consts::FRAC_PI_2;

/// Smallest thrust (N): none. The propulsor pushes along body +x; it cannot pull.
pub const THRUST_MIN: f64 = 0.0;
/// Largest thrust (N): 1e5 N, the disk drag at about 450 m/s of the default vehicle
/// (D = 1/2 rho V^2 pi R_n^2 C_x0 (1 + sigma), 2722 N at 75 m/s) and about 4400 m/s^2 on its 22.7 kg:
/// beyond any vehicle of this class, and far from where f64 arithmetic could overflow.
pub const THRUST_MAX: f64 = 1e5;

/// Smallest cavitation number (-): 0.001 (a cavity about 1900 cavitator radii long); sigma = 0 is
/// an infinite cavity, and sigma < 0 has no meaning.
pub const SIGMA_MIN: f64 = 1e-3;
/// Largest cavitation number (-): 0.25, below the 0.2857 at which the Logvinovich profile factor
/// a = 1 - 4.5 sigma/(1 + sigma) of docs/model.md 1.4 vanishes. Whether the cavity clears the body
/// at the transom (sigma below about 0.037 for the default geometry) is the plant's own check at
/// the step, with its own message.
pub const SIGMA_MAX: f64 = 0.25;

/// Smallest speed (m/s): a speed is a magnitude.
pub const SPEED_MIN: f64 = 0.0;
/// Largest speed (m/s): 1500 m/s, the speed of sound in water, beyond which the incompressible
/// force models have no meaning.
pub const SPEED_MAX: f64 = 1500.0;

/// Largest magnitude of an angular rate (rad/s), references and measurements alike: 100 rad/s, about
/// 16 turns per second, beyond any motion of a vehicle of this class (the reference maneuver
/// commands 0.5 rad/s), and small enough that the controller's state cannot overflow. Found by the
/// fuzzer: measured rates of -1e300 rad/s made the controller state NaN.
pub const RATE_MAX: f64 = 100.0;

/// Largest magnitude of a measured angle such as an incidence angle (rad): pi, the range of
/// `atan2` (alpha = atan2(w, u), beta = atan2(v, u) of the plant).
pub const ANGLE_MAX: f64 = std::f64::consts::PI;
