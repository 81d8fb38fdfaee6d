//! The bounded CI run of the call-sequence fuzzer (issue 13 item 5): spawns the `hssv-fuzz` binary
//! in its own process, so that a crash, an abort or a hang inside an FMU is a finding of this test
//! rather than the end of the test harness. A few seconds of sequences against every packaged FMU
//! under `target/fmu/` (`cargo run --release -p fmu-build` first); the README gives the command for
//! long runs.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_bounded_fuzzing_run_finds_nothing() {
    let fmus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    assert!(
        fmus.join("HssvPlant.fmu").is_file(),
        "{} has no FMUs: run `cargo run --release -p fmu-build` first",
        fmus.display()
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_hssv-fuzz"))
        .args(["--seed", "13", "--sequences", "400", "--hang-seconds", "30"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn hssv-fuzz");
    // The fuzzer's watchdog aborts on a hung call; this is the outer bound on the whole run.
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for hssv-fuzz") {
            break s;
        }
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            panic!("hssv-fuzz did not finish within 300 s (a hang)");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let out = child.wait_with_output().expect("hssv-fuzz output");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    assert!(
        status.success(),
        "hssv-fuzz failed ({status}); a crash or abort has no exit code:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("no finding"), "{stdout}\n{stderr}");
}
