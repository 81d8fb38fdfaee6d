//! The fixed-step master and `hssv cosim`, against the C fixture FMU (first-order lag x with
//! input u, feedthrough y = k·u).

#[path = "fixtures/cosim_support.rs"]
mod support;

use clap::{CommandFactory, Parser};
use hssv::cosim::cli::{self, CosimArgs};
use hssv::cosim::input::InputTable;
use hssv::cosim::master::{Connection, Experiment, Master, Order};
use hssv::cosim::{CosimError, Fmu, InstanceOptions, LogLevel};

fn quiet() -> InstanceOptions {
    InstanceOptions {
        log_level: LogLevel::Off,
        ..InstanceOptions::default()
    }
}

fn experiment(stop_time: f64, step: f64, order: Order) -> Experiment {
    Experiment {
        start_time: 0.0,
        stop_time,
        step,
        order,
        tolerance: None,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn start_values_of_every_type_are_applied() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let mut m = Master::new(vec![fmu.instantiate("plant", &quiet()).unwrap()]).unwrap();
    m.set_start("plant.x0", "3").unwrap();
    m.set_start("k", "2").unwrap(); // a single instance needs no prefix
    m.set_start("offset", "5").unwrap();
    m.set_start("negate", "true").unwrap();
    m.set_start("u", "0.5").unwrap(); // an input: set in initialization mode
    m.set_start("label", "a 100% string").unwrap();
    let r = m.run(&experiment(0.3, 0.1, Order::GaussSeidel)).unwrap();
    let rec = &r.recording;
    assert_eq!(rec.columns, ["time", "x", "y", "steps", "positive"]);
    assert_eq!(rec.row(0), [0.0, 3.0, -1.0, 5.0, 1.0]);
    assert_eq!(rec.rows(), 4);
    assert_eq!(rec.column("steps").unwrap(), [5.0, 6.0, 7.0, 8.0]);

    for (name, value, expected) in [
        ("nope", "1", "'nope' is not a variable of 'plant'"),
        ("k", "two", "'two' is not a Real"),
        ("offset", "1.5", "not an Integer"),
        ("negate", "yes", "not a Boolean"),
        ("time", "1", "the independent variable"),
    ] {
        let err = m.set_start(name, value).unwrap_err().to_string();
        assert!(err.contains(expected), "{name}={value}: {err}");
    }
}

#[test]
fn csv_inputs_are_interpolated_and_applied_at_the_start_of_each_step_like_fmpy() {
    let fx = support::build(&[]);
    let csv = fx.tmp.path().join("in.csv");
    // A ramp u = t with a jump to 3 at t = 1 (two rows with the same time).
    std::fs::write(&csv, "\"time\",\"u\"\n0,0\n1,1\n1,3\n2,3\n").unwrap();
    let fmu = Fmu::load(&fx.root).unwrap();
    let mut m = Master::new(vec![fmu.instantiate("m", &quiet()).unwrap()]).unwrap();
    m.set_inputs(InputTable::from_csv(&csv).unwrap()).unwrap();
    m.set_start("x0", "0").unwrap();
    let h = 0.25;
    let r = m.run(&experiment(2.0, h, Order::GaussSeidel)).unwrap();
    let t = r.recording.column("time").unwrap();
    let y = r.recording.column("y").unwrap();
    let x = r.recording.column("x").unwrap();
    assert_eq!(t.len(), 9);
    let u = |t: f64| if t < 1.0 { t } else { 3.0 };
    // Row 0: u(0) set in initialization mode. Row k+1: y holds u(t_k) (one step late, as fmpy:
    // Feedthrough with a ramp gives y(0.5) = 0.25 at interval 0.25, docs/fmi.md 3.1).
    assert_eq!(y[0], 0.0);
    assert_eq!(y[2], 0.25);
    let a = (-h).exp();
    let mut xr = 0.0;
    for k in 0..8 {
        assert!(close(y[k + 1], u(t[k])), "y at {} = {}", t[k + 1], y[k + 1]);
        xr = u(t[k]) + (xr - u(t[k])) * a;
        assert!(close(x[k + 1], xr), "x at {}", t[k + 1]);
    }

    let bad = fx.tmp.path().join("bad.csv");
    std::fs::write(&bad, "time,w\n0,1\n").unwrap();
    let mut m = Master::new(vec![fmu.instantiate("m2", &quiet()).unwrap()]).unwrap();
    let err = m
        .set_inputs(InputTable::from_csv(&bad).unwrap())
        .unwrap_err()
        .to_string();
    assert!(err.contains("'w' matches no input (inputs: u)"), "{err}");
}

/// Two lags in a loop: a.u = b.y, b.u = a.x, b.k = -1, so a sees negative feedback of its own
/// state. With a = exp(-h/τ) and the input held over a step:
/// - Gauss-Seidel (a then b): a's input at step n is b.y = k·x_n, so x_{n+1} = r·x_n with
///   r = k + (1 - k)·a, i.e. x_n = rⁿ (the continuous loop gives e^{-2t}).
/// - Jacobi: a's input at step n is b's output after step n-1, computed from a.x one step
///   earlier still; connected inputs are 0 in step 0, so v_0 = v_1 = 0, v_n = k·x_{n-1}.
#[test]
fn two_fmu_loop_gauss_seidel_and_jacobi_match_their_analytic_recurrences() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let (h, stop, k) = (0.01, 1.0, -1.0);
    let a = f64::exp(-h);
    let run = |order| {
        let mut m = Master::new(vec![
            fmu.instantiate("a", &quiet()).unwrap(),
            fmu.instantiate("b", &quiet()).unwrap(),
        ])
        .unwrap();
        m.connect(&"b.y -> a.u".parse::<Connection>().unwrap())
            .unwrap();
        m.connect(&"b.u=a.x".parse::<Connection>().unwrap())
            .unwrap(); // direction by causality
        m.set_start("b.k", "-1").unwrap();
        m.run(&experiment(stop, h, order)).unwrap()
    };

    let gs = run(Order::GaussSeidel);
    assert_eq!(
        gs.recording.columns,
        [
            "time",
            "a.x",
            "a.y",
            "a.steps",
            "a.positive",
            "b.x",
            "b.y",
            "b.steps",
            "b.positive"
        ]
    );
    let x = gs.recording.column("a.x").unwrap();
    let y = gs.recording.column("b.y").unwrap();
    assert_eq!(x.len(), 101);
    let r = k + (1.0 - k) * a;
    for (n, (&xn, &yn)) in x.iter().zip(&y).enumerate() {
        assert!(close(xn, r.powi(n as i32)), "GS x_{n} = {xn}");
        assert!(close(yn, k * xn), "GS y_{n}");
    }
    assert!(
        (x[100] - (-2.0f64).exp()).abs() < 2e-3,
        "close to the continuous loop"
    );

    let jac = run(Order::Jacobi);
    let x = jac.recording.column("a.x").unwrap();
    let y = jac.recording.column("b.y").unwrap();
    let mut xr = vec![1.0];
    for n in 0..100 {
        let v = if n >= 2 { k * xr[n - 1] } else { 0.0 };
        xr.push(a * xr[n] + (1.0 - a) * v);
    }
    for n in 0..=100 {
        assert!(close(x[n], xr[n]), "Jacobi x_{n} = {} vs {}", x[n], xr[n]);
        let yr = if n >= 2 { k * xr[n - 1] } else { 0.0 };
        assert!(close(y[n], yr), "Jacobi y_{n}");
    }
    // The extra delay of Jacobi is visible (1.4e-5 at t = 1 for h = 0.01).
    let gs_end = gs.recording.column("a.x").unwrap()[100];
    assert!((x[100] - gs_end).abs() > 1e-5, "{} vs {gs_end}", x[100]);

    // Jacobi from initialization (libcosim's and Ecos's order): the links are set from the
    // initial outputs, so in step 0 a sees b.y = k·x_0 instead of 0; afterwards as Jacobi.
    let ji = run(Order::JacobiInit);
    let x = ji.recording.column("a.x").unwrap();
    let y = ji.recording.column("b.y").unwrap();
    let mut xr = vec![1.0];
    for n in 0..100 {
        let v = if n >= 1 { k * xr[n - 1] } else { k * xr[0] };
        xr.push(a * xr[n] + (1.0 - a) * v);
    }
    for n in 0..=100 {
        assert!(
            close(x[n], xr[n]),
            "Jacobi-init x_{n} = {} vs {}",
            x[n],
            xr[n]
        );
        let yr = if n >= 1 { k * xr[n - 1] } else { k * xr[0] };
        assert!(close(y[n], yr), "Jacobi-init y_{n} = {} vs {yr}", y[n]);
    }
}

#[test]
fn connections_by_name_and_their_errors() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let inst = |n: &str| fmu.instantiate(n, &quiet()).unwrap();
    let mut m = Master::new(vec![inst("a"), inst("b")]).unwrap();
    assert!(
        m.connect_by_name().unwrap().is_empty(),
        "no output is called u"
    );
    for (c, expected) in [
        ("a.u -> b.u", "joins an output to an input"),
        ("a.x -> a.u", "same instance"),
        ("a.steps -> b.u", "equal type"),
        ("c.x -> b.u", "no instance called 'c'"),
        ("a.q -> b.u", "has no variable 'q'"),
    ] {
        let err = m.connect(&c.parse().unwrap()).unwrap_err().to_string();
        assert!(err.contains(expected), "{c}: {err}");
    }
    m.connect(&"a.x -> b.u".parse().unwrap()).unwrap();
    let err = m
        .connect(&"a.y -> b.u".parse().unwrap())
        .unwrap_err()
        .to_string();
    assert!(err.contains("already fed by a.x"), "{err}");
    assert!(matches!(
        Master::new(vec![inst("a"), inst("a")]),
        Err(CosimError::Config(_))
    ));
}

#[test]
fn a_discarded_step_stops_the_run_at_the_last_successful_time() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let mut m = Master::new(vec![fmu.instantiate("plant", &quiet()).unwrap()]).unwrap();
    m.set_start("discard_after", "0.35").unwrap();
    let r = m.run(&experiment(1.0, 0.1, Order::GaussSeidel)).unwrap();
    let d = r.discarded.expect("discarded");
    assert_eq!(d.instance, "plant");
    assert!(close(d.step_start, 0.3));
    assert!(close(d.last_successful_time.unwrap(), 0.3));
    assert!(
        d.messages[0].message.contains("discard_after = 0.35"),
        "{:?}",
        d.messages
    );
    assert_eq!(r.recording.rows(), 4, "rows at 0, 0.1, 0.2, 0.3");
    assert_eq!(r.timing.steps, 3);

    // After a reset the same master runs again, the start values applied anew.
    m.reset().unwrap();
    m.set_start("discard_after", "10").unwrap();
    let again = m.run(&experiment(1.0, 0.1, Order::GaussSeidel)).unwrap();
    assert!(again.discarded.is_none());
    assert_eq!(again.recording.rows(), 11);
    assert_eq!(
        again.recording.row(3),
        r.recording.row(3),
        "same trajectory up to the discard"
    );
}

#[test]
fn csv_output_has_fmpys_layout() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let mut m = Master::new(vec![fmu.instantiate("p", &quiet()).unwrap()]).unwrap();
    let r = m.run(&experiment(0.2, 0.1, Order::GaussSeidel)).unwrap();
    let out = fx.tmp.path().join("out.csv");
    r.recording.write_csv(&out).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "\"time\",\"x\",\"y\",\"steps\",\"positive\"");
    assert_eq!(lines[1], "0,1,0,0,1");
    let x1: f64 = lines[2].split(',').nth(1).unwrap().parse().unwrap();
    assert_eq!(x1, (-0.1f64).exp(), "numbers round-trip exactly");
    assert_eq!(lines.len(), 4, "header and rows at 0, 0.1, 0.2");
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: CosimArgs,
}

fn parse(args: &[&str]) -> CosimArgs {
    Cli::try_parse_from(std::iter::once("cosim").chain(args.iter().copied()))
        .unwrap()
        .args
}

#[test]
fn the_command_runs_two_named_fmus_from_the_command_line() {
    let fx = support::build(&[]);
    let root = fx.root.to_str().unwrap();
    let out = fx.tmp.path().join("results.csv");
    let csv = fx.tmp.path().join("in.csv");
    std::fs::write(&csv, "time,a.u\n0,1\n1,1\n").unwrap();
    let args = parse(&[
        &format!("a={root}"),
        &format!("b={root}"),
        "--stop-time",
        "0.5",
        "--step",
        "0.1",
        "--start",
        "b.k=3",
        "--connect",
        "a.x=b.u",
        "--input",
        csv.to_str().unwrap(),
        "--order",
        "jacobi",
        "--output",
        out.to_str().unwrap(),
        "--log-level",
        "off",
    ]);
    let s = cli::run(args).unwrap();
    assert_eq!(s.rows, 6);
    assert_eq!(s.timing.steps, 5);
    assert_eq!(s.experiment.order, Order::Jacobi);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("\"time\",\"a.x\",\"a.y\",\"a.steps\",\"a.positive\",\"b.x\""),
        "{text}"
    );

    // Defaults from the DefaultExperiment (stop 1, step 0.1), instance named by modelIdentifier.
    let s = cli::run(parse(&[
        root,
        "--output",
        out.to_str().unwrap(),
        "--log-level",
        "off",
        "--start",
        "c_feedthrough.k=2",
    ]))
    .unwrap();
    assert_eq!(
        (s.experiment.stop_time, s.experiment.step, s.rows),
        (1.0, 0.1, 11)
    );
}

#[test]
fn the_command_reports_user_errors_without_panicking() {
    let fx = support::build(&[]);
    let root = fx.root.to_str().unwrap();
    let out = fx.tmp.path().join("r.csv");
    let out = out.to_str().unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["/no/such.fmu".into()], "/no/such.fmu"),
        (
            vec![root.into(), root.into()],
            "both be called 'c_feedthrough'",
        ),
        (
            vec![root.into(), "--start".into(), "k".into()],
            "not of the form name=value",
        ),
        (vec![root.into(), "--step".into(), "0".into()], "positive"),
        (
            vec![root.into(), "--stop-time".into(), "-1".into()],
            "after the start time",
        ),
        (
            vec![
                format!("a={root}"),
                format!("b={root}"),
                "--connect".into(),
                "a.x".into(),
            ],
            "a.x=b.y",
        ),
        (
            vec![root.into(), "--input".into(), "/no/in.csv".into()],
            "/no/in.csv",
        ),
    ];
    for (args, expected) in cases {
        let mut all: Vec<&str> = args.iter().map(String::as_str).collect();
        all.extend(["--output", out, "--log-level", "off"]);
        let err = cli::run(parse(&all)).unwrap_err().to_string();
        assert!(err.contains(expected), "{all:?}: {err}");
    }
}

#[test]
fn help_explains_every_flag() {
    let help = Cli::command()
        .name("hssv cosim")
        .render_long_help()
        .to_string();
    if std::env::var_os("SHOW_HELP").is_some() {
        println!("{help}");
    }
    for flag in [
        "--stop-time",
        "--step",
        "--start <NAME=VALUE>",
        "--input",
        "--connect <A.X=B.Y>",
        "--order",
        "gauss-seidel",
        "jacobi",
        "--output",
        "--log-level",
        "[NAME=]FMU",
    ] {
        assert!(help.contains(flag), "help lacks {flag}:\n{help}");
    }
}

/// The master's own cost per step (best of 5 runs of 200 000 steps each, since the machine is
/// shared). Run with `cargo test --test cosim_master overhead -- --ignored --nocapture`.
#[test]
#[ignore = "timing measurement, run explicitly"]
fn overhead() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    for (label, names) in [("1 FMU", vec!["a"]), ("2 FMUs in a loop", vec!["a", "b"])] {
        for order in [Order::GaussSeidel, Order::Jacobi] {
            let (mut total, mut in_step, mut overhead) = (f64::MAX, f64::MAX, f64::MAX);
            for _ in 0..5 {
                let instances = names
                    .iter()
                    .map(|n| fmu.instantiate(n, &quiet()).unwrap())
                    .collect();
                let mut m = Master::new(instances).unwrap();
                if names.len() == 2 {
                    m.connect(&"b.y -> a.u".parse().unwrap()).unwrap();
                    m.connect(&"a.x -> b.u".parse().unwrap()).unwrap();
                }
                let t = m.run(&experiment(200.0, 1e-3, order)).unwrap().timing;
                assert_eq!(t.steps, 200_000);
                total = total.min(t.per_step_ns());
                in_step = in_step.min(t.in_do_step.as_nanos() as f64 / t.steps as f64);
                overhead = overhead.min(t.overhead_per_step_ns());
            }
            println!(
                "{label}, {order:?}: best of 5 x 200000 steps: {total:.0} ns/step total, \
                 {in_step:.0} ns/step in fmi2DoStep, {overhead:.0} ns/step master overhead"
            );
        }
    }
}
