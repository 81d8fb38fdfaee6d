//! Synthesis time and memory against grid size, basis size and state count, and on the HSSV
//! problem itself (docs/synthesis.md 6 and 7.5).
//!
//! `cargo bench -p hssv-synth --bench synthesis -- [--quick] [--filter SUBSTR] [--out DIR]`
//!
//! - `--quick`: only the cheap Wu cases (about 15 s in all);
//! - `--filter SUBSTR`: only the cases whose name contains `SUBSTR` (e.g. `states`, `hssv`);
//! - `--out DIR`: where `synthesis.json` and `synthesis.md` go (default `<target dir>/bench/`;
//!   a relative path is relative to the directory cargo runs the bench in, `synth/`).
//!
//! `cargo bench` passes `--bench` to a `harness = false` binary; it is accepted and ignored.
//!
//! Every case varies one thing against the Wu 1996 example of Appendix A (7 points on
//! [-pi, pi], basis {1, cos, sin} for X and Y, |rho_dot| <= 5, 8 states):
//!
//! - `grid/...`: 7, 13, 25 grid points;
//! - `basis/...`: X and Y bases {1} (rate-unbounded), {1, cos}, {1, cos, sin};
//! - `states/...`: +0, +2, +4 dummy states ([`wu96::with_dummy_states`]);
//! - `hssv/...`: the 13-state HSSV generalized plant at 1, 2, 3 points in V (sigma = 0.03), one
//!   region [60, 100] m/s, the weights, rate bounds and Y basis {1, V} of
//!   `synth/config/default.toml` and its constant X;
//! - `hssv/design`: the whole committed design, `hssv synth`'s default
//!   (`synth/config/envelope.toml`: linearization, every stage at every grid point, the dense
//!   analysis, the baseline comparison when `out/envelope_point/` exists, the time-varying run),
//!   timed end to end as `hssv-synth` runs it (issue 10 item 5: under 120 s on 2 cores). Its
//!   `iterations` and `solve time` are summed over the points' SDP stages.
//!
//! Each case is stage 1 only (no back-off), i.e. one SDP solve, and runs in its own child process
//! (this binary re-executed with the hidden `--case NAME`), so that the peak resident set size it
//! reads from `/proc/self/status` (`VmHWM`) at its end is that case's own. The child prints one
//! `BENCH-RECORD {json}` line; the parent collects them, prints the table and fits the exponent of
//! the time per iteration against the number of decision variables along the state-count axis
//! (docs/synthesis.md 7.5 claims about 3). The cases run one after the other, never in parallel.

use hssv::vehicle::sixdof::PlantParams;
use hssv_synth::design::{
    Config, PlantPoint, blended_basis, design, grid_points, plant_point, xbasis,
};
use hssv_synth::lpvsyn::{Basis, GridPlant, Options, synthesize_uncertified};
use hssv_synth::wu96;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// The marker of the child's result line.
const MARKER: &str = "BENCH-RECORD ";

/// What a case solves.
#[derive(Debug, Clone, Copy)]
enum Spec {
    /// The Wu example: grid points, basis functions (1..=3 of {1, cos, sin}), dummy states.
    Wu {
        points: usize,
        basis: usize,
        dummies: usize,
    },
    /// The HSSV plant at this many V points.
    Hssv { points: usize },
    /// The full default envelope of `config/default.toml` (every grid point, the regions blended
    /// by the joint partition-of-unity basis): the design's own stage 1.
    Envelope,
    /// The whole design of `config/envelope.toml`, as `hssv-synth` runs it.
    Design,
}

/// A benchmark case.
#[derive(Debug, Clone)]
struct Case {
    name: &'static str,
    axis: &'static str,
    spec: Spec,
    /// Part of `--quick`.
    cheap: bool,
}

fn cases() -> Vec<Case> {
    let wu = |name, axis, points, basis, dummies, cheap| Case {
        name,
        axis,
        spec: Spec::Wu {
            points,
            basis,
            dummies,
        },
        cheap,
    };
    let hssv = |name, points| Case {
        name,
        axis: "hssv",
        spec: Spec::Hssv { points },
        cheap: false,
    };
    vec![
        wu("grid/wu-7pt", "grid", 7, 3, 0, true),
        wu("grid/wu-13pt", "grid", 13, 3, 0, true),
        wu("grid/wu-25pt", "grid", 25, 3, 0, false),
        wu("basis/wu-1", "basis", 7, 1, 0, true),
        wu("basis/wu-1cos", "basis", 7, 2, 0, true),
        wu("basis/wu-1cossin", "basis", 7, 3, 0, true),
        wu("states/wu+0", "states", 7, 3, 0, true),
        wu("states/wu+2", "states", 7, 3, 2, true),
        wu("states/wu+4", "states", 7, 3, 4, false),
        hssv("hssv/1pt", 1),
        hssv("hssv/2pt", 2),
        hssv("hssv/3pt", 3),
        Case {
            name: "hssv/envelope",
            axis: "envelope",
            spec: Spec::Envelope,
            cheap: false,
        },
        Case {
            name: "hssv/design",
            axis: "design",
            spec: Spec::Design,
            cheap: false,
        },
    ]
}

/// The figures of one solved case.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Figures {
    /// State dimension.
    states: usize,
    /// Grid points.
    grid_points: usize,
    /// Names of the X basis.
    x_basis: Vec<String>,
    /// Names of the Y basis.
    y_basis: Vec<String>,
    /// Scalar decision variables.
    variables: usize,
    /// PSD cones.
    psd_cones: usize,
    /// Cone rows.
    rows: usize,
    /// Largest LMI.
    max_block: usize,
    /// Interior-point iterations.
    iterations: u32,
    /// clarabel's solve time \[s\].
    solve_time_s: f64,
    /// clarabel setup + solve \[s\].
    stage_wall_s: f64,
    /// The whole `synthesize` call: balancing, normalization, LMI assembly, setup, solve and the
    /// a-posteriori check \[s\].
    synth_wall_s: f64,
    /// gamma*.
    gamma_star: f64,
    /// clarabel's status (informative only).
    status: String,
    /// The a-posteriori LMI check.
    check_passed: bool,
    /// Its worst normalized eigenvalue.
    worst_lmi_eig_normalized: f64,
    /// The LMI of that eigenvalue.
    worst_lmi: String,
}

/// One case's record, as the child prints it.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Record {
    name: String,
    axis: String,
    /// Human-readable description.
    problem: String,
    /// The figures (absent when the synthesis failed).
    figures: Option<Figures>,
    /// Why the synthesis failed.
    error: Option<String>,
    /// Building the plants \[s\] (HSSV: linearization at every point).
    plant_s: f64,
    /// `VmHWM` just before `synthesize` \[KiB\].
    rss_before_kib: u64,
    /// `VmHWM` at the end: the case's peak resident set size \[KiB\].
    peak_rss_kib: u64,
    /// 1-minute load average when the case started.
    load_1min: f64,
}

fn vm_hwm_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        })
        .unwrap_or(0)
}

fn load_1min() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(f64::NAN)
}

fn wu_basis(k: usize) -> Basis {
    let mut b = wu96::basis();
    b.names.truncate(k);
    b.funcs.truncate(k);
    b
}

/// What a case's record stores as its `error`: any failure, as its message.
type CaseError = Box<dyn std::error::Error>;

/// The grid and options of a case, with a description.
fn problem(spec: Spec) -> Result<(GridPlant, Options, String), CaseError> {
    match spec {
        Spec::Wu {
            points,
            basis,
            dummies,
        } => {
            let mut grid = wu96::grid(points);
            for p in &mut grid.plants {
                *p = wu96::with_dummy_states(p, dummies);
            }
            let b = wu_basis(basis);
            let desc = format!(
                "Wu 1996, {points} points, basis {{{}}}, |rho_dot| <= 5, {} states",
                b.names.join(", "),
                8 + dummies
            );
            Ok((grid, Options::new(b.clone(), b, &[5.0]), desc))
        }
        Spec::Design => Err("the design case runs `design`, not one synthesis".into()),
        Spec::Envelope => {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/default.toml");
            let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
            let cfg = Config::from_toml(&text)?;
            let params = PlantParams::default();
            let pts: Vec<PlantPoint> = grid_points(&cfg.scheduling.v, &cfg.scheduling.sigma)
                .iter()
                .map(|&(v, s)| plant_point(&params, &cfg.weights, v, s))
                .collect::<Result<_, _>>()?;
            let regions = &cfg.regions.v;
            let grid = GridPlant {
                points: pts.iter().map(|p| p.rho.clone()).collect(),
                plants: pts.iter().map(|p| p.gp.clone()).collect(),
            };
            let (xb, yb) = (xbasis(&cfg, regions)?, blended_basis(&cfg, regions)?);
            let desc = format!(
                "HSSV default envelope: V {:?} x sigma {:?}, regions {regions:?}, X {{{}}}, Y {{{}}}",
                cfg.scheduling.v,
                cfg.scheduling.sigma,
                xb.names.join(", "),
                yb.names.join(", ")
            );
            Ok((
                grid,
                Options::new(xb, yb, &cfg.scheduling.rate_bounds),
                desc,
            ))
        }
        Spec::Hssv { points } => {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/default.toml");
            let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
            let cfg = Config::from_toml(&text)?;
            let vs: &[f64] = match points {
                1 => &[80.0],
                2 => &[60.0, 100.0],
                3 => &[60.0, 80.0, 100.0],
                _ => return Err(format!("no HSSV case with {points} points").into()),
            };
            let sigma = 0.03;
            let params = PlantParams::default();
            let pts: Vec<PlantPoint> = vs
                .iter()
                .map(|&v| plant_point(&params, &cfg.weights, v, sigma))
                .collect::<Result<_, _>>()?;
            let region = [[60.0, 100.0]];
            let grid = GridPlant {
                points: pts.iter().map(|p| p.rho.clone()).collect(),
                plants: pts.iter().map(|p| p.gp.clone()).collect(),
            };
            let (xb, yb) = (xbasis(&cfg, &region)?, blended_basis(&cfg, &region)?);
            let desc = format!(
                "HSSV, V = {vs:?} m/s, sigma = {sigma}, region [60, 100], X {{{}}}, Y {{{}}}, rates {:?}",
                xb.names.join(", "),
                yb.names.join(", "),
                cfg.scheduling.rate_bounds
            );
            Ok((
                grid,
                Options::new(xb, yb, &cfg.scheduling.rate_bounds),
                desc,
            ))
        }
    }
}

/// The child: one case, one record on stdout.
fn run_case(case: &Case) -> Record {
    hssv_synth::lmi::single_thread_blas();
    let load = load_1min();
    let t0 = Instant::now();
    let mut rec = Record {
        name: case.name.into(),
        axis: case.axis.into(),
        problem: String::new(),
        figures: None,
        error: None,
        plant_s: 0.0,
        rss_before_kib: 0,
        peak_rss_kib: 0,
        load_1min: load,
    };
    if let Spec::Design = case.spec {
        design_case(&mut rec);
        rec.peak_rss_kib = vm_hwm_kib();
        return rec;
    }
    match problem(case.spec) {
        Err(e) => rec.error = Some(e.to_string()),
        Ok((grid, mut opt, desc)) => {
            rec.problem = desc;
            rec.plant_s = t0.elapsed().as_secs_f64();
            opt.backoff = None;
            opt.verbose = std::env::var_os("HSSV_SYNTH_VERBOSE").is_some();
            rec.rss_before_kib = vm_hwm_kib();
            let t1 = Instant::now();
            let res = synthesize_uncertified(&grid, &opt);
            let synth_wall_s = t1.elapsed().as_secs_f64();
            match res {
                Err(e) => rec.error = Some(e.to_string()),
                Ok(s) => {
                    rec.figures = Some(Figures {
                        states: grid.plants[0].n(),
                        grid_points: grid.points.len(),
                        x_basis: opt.xbasis.names.clone(),
                        y_basis: opt.ybasis.names.clone(),
                        variables: s.size.variables,
                        psd_cones: s.size.psd_cones,
                        rows: s.size.rows,
                        max_block: s.size.max_block,
                        iterations: s.stage1.iterations,
                        solve_time_s: s.stage1.solve_time,
                        stage_wall_s: s.stage1.wall_time,
                        synth_wall_s,
                        gamma_star: s.gamma_star,
                        status: s.stage1.status.clone(),
                        check_passed: s.stage1.check_passed,
                        worst_lmi_eig_normalized: s.stage1.worst_lmi_eig_normalized,
                        worst_lmi: s.stage1.worst_lmi.clone(),
                    })
                }
            }
        }
    }
    rec.peak_rss_kib = vm_hwm_kib();
    rec
}

/// `hssv/design`: `hssv_synth::design::design` on `config/envelope.toml`, from the repository root
/// (where the config's baseline path is relative to), timed end to end.
fn design_case(rec: &mut Record) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/envelope.toml");
    let mut problem = String::new();
    let mut rss_before = 0;
    let mut run = || -> Result<Figures, CaseError> {
        std::env::set_current_dir(root).map_err(|e| format!("{root}: {e}"))?;
        let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
        let cfg = Config::from_toml(&text)?;
        problem = format!(
            "the whole design of synth/config/envelope.toml: V {:?} x sigma {:?}, X {}, feedback {}",
            cfg.scheduling.v, cfg.scheduling.sigma, cfg.lyapunov.x, cfg.lyapunov.feedback
        );
        rss_before = vm_hwm_kib();
        let t1 = Instant::now();
        let (data, report) = design(&cfg, &PlantParams::default(), &mut |_| {})?;
        let wall = t1.elapsed().as_secs_f64();
        let j = &report.joint;
        let stages = &j.stages;
        Ok(Figures {
            // The generalized plant's state count, which the replica controller keeps.
            states: data.n_states(),
            grid_points: j.grid_points,
            x_basis: j.x_basis.clone(),
            y_basis: j.y_basis.clone(),
            variables: j.size.variables,
            psd_cones: j.size.psd_cones,
            rows: j.size.rows,
            max_block: j.size.max_block,
            iterations: stages.iter().map(|s| s.iterations).sum(),
            solve_time_s: stages.iter().map(|s| s.solve_time).sum(),
            stage_wall_s: stages.iter().map(|s| s.wall_time).sum(),
            synth_wall_s: wall,
            gamma_star: j.gamma_star,
            status: format!("{} stages", stages.len()),
            check_passed: stages.iter().any(|s| s.check_passed),
            worst_lmi_eig_normalized: report.dense_lmi_check.1,
            worst_lmi: report.dense_lmi_check.2.clone(),
        })
    };
    let result = run();
    (rec.problem, rec.rss_before_kib) = (problem, rss_before);
    match result {
        Ok(f) => rec.figures = Some(f),
        Err(e) => rec.error = Some(e.to_string()),
    }
}

/// The parent: runs a case in a child process.
fn spawn(exe: &Path, case: &Case) -> Result<Record, String> {
    let out = Command::new(exe)
        .args(["--case", case.name])
        .stdin(Stdio::null())
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("{}: {e}", exe.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix(MARKER))
        .ok_or_else(|| {
            format!(
                "case {} printed no record (exit {}): {text}",
                case.name, out.status
            )
        })?;
    serde_json::from_str(line).map_err(|e| format!("case {}: {e}: {line}", case.name))
}

/// Least-squares slope of `ln y` against `ln x`.
fn loglog_slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 2 {
        return None;
    }
    let l: Vec<(f64, f64)> = pts.iter().map(|(x, y)| (x.ln(), y.ln())).collect();
    let m = l.len() as f64;
    let (mx, my) = (
        l.iter().map(|p| p.0).sum::<f64>() / m,
        l.iter().map(|p| p.1).sum::<f64>() / m,
    );
    let sxx: f64 = l.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = l.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// A fitted exponent along one axis.
#[derive(Debug, Clone, Serialize)]
struct Fit {
    axis: String,
    x: String,
    y: String,
    points: Vec<(f64, f64)>,
    slope: Option<f64>,
}

fn fit(recs: &[Record], axis: &str, x: &str, fx: fn(&Figures) -> f64) -> Fit {
    let points: Vec<(f64, f64)> = recs
        .iter()
        .filter(|r| r.axis == axis)
        .filter_map(|r| r.figures.as_ref())
        .filter(|f| f.iterations > 0)
        .map(|f| (fx(f), f.solve_time_s / f.iterations as f64))
        .collect();
    Fit {
        axis: axis.into(),
        x: x.into(),
        y: "clarabel solve time per iteration [s]".into(),
        slope: loglog_slope(&points),
        points,
    }
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|v| v.trim_start_matches([' ', '\t', ':']).to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores available")
}

/// `pass`, or `FAIL` with the worst normalized eigenvalue and its LMI.
fn verdict(f: &Figures) -> String {
    if f.check_passed {
        "pass".into()
    } else {
        format!(
            "FAIL ({:+.1e} in {})",
            f.worst_lmi_eig_normalized, f.worst_lmi
        )
    }
}

fn markdown(recs: &[Record], fits: &[Fit], machine: &str, load: (f64, f64), total: f64) -> String {
    let mut s = String::from("# Synthesis benchmark (stage 1 only: one SDP solve per case)\n\n");
    s.push_str(&format!(
        "`cargo bench -p hssv-synth --bench synthesis`; {machine}; 1-minute load average {:.2} at \
         the start, {:.2} at the end; {total:.0} s in all. OpenBLAS on one thread; each case in \
         its own process, one after the other. On a shared machine the times are upper bounds of \
         quiet-machine figures.\n\n",
        load.0, load.1
    ));
    s.push_str(
        "| case | n | points | X / Y basis | vars | PSD cones | rows | max block | iters | solve [s] \
         | per iter [ms] | wall [s] | gamma* | status | check | peak RSS [MiB] | load |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mib = |k: u64| k as f64 / 1024.0;
    for r in recs {
        match &r.figures {
            Some(f) => s.push_str(&format!(
                "| {} | {} | {} | {} / {} | {} | {} | {} | {} | {} | {:.2} | {:.1} | {:.2} | {:.4} \
                 | {} | {} | {:.0} | {:.1} |\n",
                r.name,
                f.states,
                f.grid_points,
                f.x_basis.len(),
                f.y_basis.len(),
                f.variables,
                f.psd_cones,
                f.rows,
                f.max_block,
                f.iterations,
                f.solve_time_s,
                1e3 * f.solve_time_s / f.iterations.max(1) as f64,
                f.synth_wall_s,
                f.gamma_star,
                f.status,
                verdict(f),
                mib(r.peak_rss_kib),
                r.load_1min,
            )),
            None => s.push_str(&format!(
                "| {} | | | | | | | | | | | | | failed: {} | | {:.0} | {:.1} |\n",
                r.name,
                r.error
                    .as_deref()
                    .unwrap_or("?")
                    .replace('|', "/")
                    .replace('\n', " "),
                mib(r.peak_rss_kib),
                r.load_1min,
            )),
        }
    }
    s.push_str(
        "\nn: states; vars: scalar decision variables; wall: the whole `synthesize` call \
         (balancing, normalization, LMI assembly, clarabel setup and solve, a-posteriori check); \
         gamma*: stage-1 optimum; check: the a-posteriori eigenvalue check of every LMI (the \
         status is informative only); peak RSS: the case process's VmHWM (binary and plant \
         included); load: 1-minute load average at the case's start.\n\n## Cases\n\n",
    );
    for r in recs {
        s.push_str(&format!("- `{}`: {}\n", r.name, r.problem));
    }
    s.push_str("\n## Empirical exponents (log-log least squares)\n\n");
    for f in fits {
        s.push_str(&format!(
            "- {} axis, {} against {}: {} over {:?}\n",
            f.axis,
            f.y,
            f.x,
            f.slope.map_or("n/a".into(), |v| format!("**{v:.2}**")),
            f.points
                .iter()
                .map(|(x, y)| format!("({x}, {:.1} ms)", 1e3 * y))
                .collect::<Vec<_>>()
        ));
    }
    s
}

/// `<target dir>/bench`: the executable lives in `<target dir>/<profile>/deps/`.
fn default_out(exe: &Path) -> PathBuf {
    exe.parent()
        .filter(|d| d.file_name().is_some_and(|n| n == "deps"))
        .and_then(Path::parent)
        .and_then(Path::parent)
        .map(|t| t.join("bench"))
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench"))
}

struct Args {
    quick: bool,
    filter: Option<String>,
    out: Option<PathBuf>,
    case: Option<String>,
}

const USAGE: &str = "usage: cargo bench -p hssv-synth --bench synthesis -- \
                     [--quick] [--filter SUBSTR] [--out DIR]";

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        quick: false,
        filter: None,
        out: None,
        case: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |what: &str| it.next().ok_or(format!("{what} needs a value\n{USAGE}"));
        match arg.as_str() {
            "--bench" => {}
            "--quick" => a.quick = true,
            "--filter" => a.filter = Some(value("--filter")?),
            "--out" => a.out = Some(PathBuf::from(value("--out")?)),
            "--case" => a.case = Some(value("--case")?),
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    Ok(a)
}

fn run() -> Result<bool, String> {
    let args = parse_args()?;
    let all = cases();
    if let Some(name) = &args.case {
        let case = all
            .iter()
            .find(|c| c.name == name)
            .ok_or(format!("no case {name:?}"))?;
        let rec = run_case(case);
        println!(
            "{MARKER}{}",
            serde_json::to_string(&rec).map_err(|e| e.to_string())?
        );
        return Ok(true);
    }
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let selected: Vec<&Case> = all
        .iter()
        .filter(|c| !args.quick || c.cheap)
        .filter(|c| {
            args.filter
                .as_ref()
                .is_none_or(|f| c.name.contains(f.as_str()))
        })
        .collect();
    if selected.is_empty() {
        return Err("no case selected".into());
    }
    let machine = machine();
    let load0 = load_1min();
    let t0 = Instant::now();
    let mut recs = Vec::new();
    for (i, case) in selected.iter().enumerate() {
        let t = Instant::now();
        let rec = spawn(&exe, case)?;
        eprintln!(
            "[{}/{}] {:<18} {:6.1} s  {}",
            i + 1,
            selected.len(),
            case.name,
            t.elapsed().as_secs_f64(),
            match (&rec.figures, &rec.error) {
                (Some(f), _) => format!(
                    "gamma* {:.4}, {} vars, {} it, {}, check {}",
                    f.gamma_star,
                    f.variables,
                    f.iterations,
                    f.status,
                    verdict(f)
                ),
                (None, e) => format!("failed: {}", e.as_deref().unwrap_or("?")),
            }
        );
        recs.push(rec);
    }
    let total = t0.elapsed().as_secs_f64();
    let load1 = load_1min();
    let fits = vec![
        fit(&recs, "states", "decision variables", |f| {
            f.variables as f64
        }),
        fit(&recs, "grid", "grid points", |f| f.grid_points as f64),
        fit(&recs, "hssv", "grid points", |f| f.grid_points as f64),
    ];
    let md = markdown(&recs, &fits, &machine, (load0, load1), total);
    println!("\n{md}");
    let out = args.out.unwrap_or_else(|| default_out(&exe));
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let json = serde_json::json!({
        "machine": machine,
        "load_1min_start": load0,
        "load_1min_end": load1,
        "total_s": total,
        "cases": recs,
        "fits": fits,
    });
    let write = |name: &str, text: String| -> Result<(), String> {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
        eprintln!("wrote {}", p.display());
        Ok(())
    };
    write(
        "synthesis.json",
        serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?,
    )?;
    write("synthesis.md", md)?;
    Ok(recs.iter().all(|r| r.error.is_none()))
}

fn main() {
    match run() {
        Ok(true) => {}
        Ok(false) => {
            eprintln!("synthesis bench: some cases failed (see the table)");
            std::process::exit(1);
        }
        Err(e) => {
            eprintln!("synthesis bench: {e}");
            std::process::exit(2);
        }
    }
}
