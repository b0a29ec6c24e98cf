//! The `evolve` binary end to end: files, determinism across threads, resume after a kill,
//! and bad input refused with exit code 2 before anything is written.

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn evolve(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_evolve"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) -> Output {
    let out = evolve(args);
    assert!(
        out.status.success(),
        "evolve {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn path(dir: &Path) -> &str {
    dir.to_str().unwrap()
}

/// generations.csv without its wall-time column.
fn generations_without_time(dir: &Path) -> String {
    fs::read_to_string(dir.join("generations.csv"))
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_owned() + "\n")
        .collect()
}

fn same_results(a: &Path, b: &Path) {
    assert_eq!(generations_without_time(a), generations_without_time(b));
    for f in ["best.json", "response.csv", "config.toml"] {
        assert_eq!(
            fs::read(a.join(f)).unwrap(),
            fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

const SMALL: [&str; 8] = [
    "--generations",
    "4",
    "--population",
    "12",
    "--trials",
    "30",
    "--seed",
    "5",
];

#[test]
fn a_run_writes_every_file_and_does_not_depend_on_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    ok(&[&SMALL[..], &["--threads", "1", "-q", "--out", path(&one)]].concat());
    ok(&[&SMALL[..], &["--threads", "2", "-q", "--out", path(&two)]].concat());
    for f in [
        "generations.csv",
        "best.json",
        "response.csv",
        "fitness.png",
        "response.png",
        "config.toml",
        "checkpoint.json",
    ] {
        assert!(one.join(f).is_file(), "{f} missing");
    }
    same_results(&one, &two);
    let csv = fs::read_to_string(one.join("generations.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "generation",
        "mean_fitness",
        "best_fitness",
        "min_fitness",
        "best_genome",
        "learners",
        "unique_genomes",
        "evaluations",
        "seconds",
    ] {
        assert!(header.split(',').any(|c| c == col), "column {col}");
    }
    assert_eq!(csv.lines().count(), 5);
    let best: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(one.join("best.json")).unwrap()).unwrap();
    for key in [
        "genome",
        "fitness",
        "successes",
        "failures",
        "timeouts",
        "phenotype",
    ] {
        assert!(best.get(key).is_some(), "best.json lacks {key}");
    }
    assert_eq!(best["genome"].as_array().unwrap().len(), 7);
    for key in ["q1_q2", "dq1_dq2", "tau1_tau2", "c1", "c2", "k1", "k2"] {
        assert!(
            best["phenotype"].get(key).is_some(),
            "phenotype lacks {key}"
        );
    }
    let response = fs::read_to_string(one.join("response.csv")).unwrap();
    assert!(response.starts_with("t,q1,q2,dq1,dq2,tau1,tau2\n0,"));
    // The written config runs again as it is and gives the same run.
    let again = tmp.path().join("again");
    let cfg = one.join("config.toml");
    ok(&["--config", path(&cfg), "-q", "--out", path(&again)]);
    same_results(&one, &again);
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_result() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, killed) = (tmp.path().join("whole"), tmp.path().join("killed"));
    let args = [
        "--generations",
        "8",
        "--population",
        "30",
        "--trials",
        "400",
        "--seed",
        "3",
        "-q",
    ];
    ok(&[&args[..], &["--out", path(&whole)]].concat());
    let mut child = Command::new(env!("CARGO_BIN_EXE_evolve"))
        .args(args)
        .args(["--out", path(&killed), "--threads", "1"])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        let rows = fs::read_to_string(killed.join("generations.csv"))
            .map(|s| s.lines().count())
            .unwrap_or(0);
        if rows >= 3 || start.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = fs::read_to_string(killed.join("generations.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(
        done < 8,
        "the run was not interrupted ({done} generations done)"
    );
    assert!(!killed.join("best.json").exists());
    ok(&["--resume", path(&killed), "-q"]);
    same_results(&whole, &killed);
    // Resuming a finished run only rewrites its final files, with the same content.
    ok(&["--resume", path(&killed), "-q"]);
    same_results(&whole, &killed);
}

/// Runs `evolve args`, checks that it exits with code 2 and says `needle`; returns what it
/// said.
fn refused(args: &[&str], needle: &str) -> String {
    let out = evolve(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "evolve {args:?}: {err}");
    assert!(
        err.contains(needle),
        "evolve {args:?}: `{needle}` not in {err}"
    );
    err
}

/// [`refused`], with the cause said once (an error chain can repeat it).
fn refused_once(args: &[&str], cause: &str) {
    let err = refused(args, cause);
    assert_eq!(err.matches(cause).count(), 1, "evolve {args:?}: {err}");
}

#[test]
fn bad_input_is_refused_with_code_2_and_nothing_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = path(&out);
    refused(&["--population", "0", "--out", o], "population");
    refused(&["--trials", "0", "--out", o], "trials");
    refused(&["--trials", "ten", "--out", o], "ten");
    refused(&["--mutation", "1.5", "--out", o], "mutation");
    refused(&["--elitism", "200", "--out", o], "elitism");
    refused(&["--integrator", "leapfrog", "--out", o], "leapfrog");
    refused(&["--bogus"], "--bogus");
    refused(&["--seed", "-1", "--out", o], "whole number");
    refused(&["--threads", "2.5", "--out", o], "whole number");
    refused(
        &["--trials", "99999999999", "--out", o],
        "at most 4294967295",
    );
    assert!(!out.exists(), "nothing may be written on bad input");

    let cfg = tmp.path().join("bad.toml");
    fs::write(&cfg, "[ga]\npopulation = 10\ncolour = 3\n").unwrap();
    refused(&["--config", path(&cfg), "--out", o], "colour");
    fs::write(&cfg, "[ga\n").unwrap();
    refused(&["--config", path(&cfg), "--out", o], "bad.toml");
    refused_once(
        &["--config", "/nonexistent/x.toml", "--out", o],
        "No such file or directory",
    );
    assert!(!out.exists());

    fs::create_dir(&out).unwrap();
    fs::write(out.join("keep.txt"), "mine").unwrap();
    refused_once(&["--generations", "1", "--out", o], "not empty");
    assert_eq!(fs::read_to_string(out.join("keep.txt")).unwrap(), "mine");
    assert_eq!(fs::read_dir(&out).unwrap().count(), 1);

    refused(
        &["--resume", path(&tmp.path().join("none"))],
        "checkpoint.json",
    );
    fs::write(out.join("checkpoint.json"), "{ not json").unwrap();
    refused(&["--resume", o], "checkpoint");

    for g in [
        "0,0,0,7,8,4",
        "0,0,2,7,8,4,5",
        "a,b,c,d,e,f,g",
        "00078451",
        "",
    ] {
        refused(&["eval", "--genome", g], "genome");
    }
    refused(&["eval", "--genome", "0007845", "--trials", "0"], "trials");
    refused(
        &["eval", "--genome", "0007845", "--seed", "-3"],
        "whole number",
    );
    refused(&["compare", "--window", "0", "--out", o], "window");
}

#[test]
fn eval_reports_a_genome_as_json() {
    let out = ok(&["eval", "--genome", "0,0,0,7,8,4,5", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["genome"], serde_json::json!([0, 0, 0, 7, 8, 4, 5]));
    assert_eq!(v["fitness"], 2_000_000);
    assert_eq!(v["successes"], 20_000);
    assert_eq!(v["failures"], 0);
    assert_eq!(v["timeouts"], 0);
    assert_eq!(v["steps"], 2_800);
    assert!(v["seconds"].as_f64().unwrap() >= 0.0);
    let learner = ok(&[
        "eval", "--genome", "1117845", "--trials", "50", "--seed", "4", "--json",
    ]);
    let again = ok(&[
        "eval", "--genome", "1117845", "--trials", "50", "--seed", "4", "--json",
    ]);
    let strip = |o: &Output| {
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v.as_object_mut().unwrap().remove("seconds");
        v
    };
    assert_eq!(strip(&learner), strip(&again));
}

#[test]
fn compare_writes_the_curve_and_the_response() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("cmp");
    let out = ok(&[
        "compare",
        "--trials",
        "300",
        "--window",
        "100",
        "--seed",
        "2",
        "--json",
        "--out",
        path(&dir),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "fitness",
        "successes",
        "failures",
        "timeouts",
        "steps",
        "seconds",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    let csv = fs::read_to_string(dir.join("success_rate.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "trials_end,success_rate");
    assert_eq!(lines.len(), 4);
    assert!(lines[3].starts_with("300,"));
    for f in [
        "success_rate.png",
        "response.csv",
        "response.png",
        "summary.json",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
}

#[test]
fn runs_started_in_the_same_second_get_their_own_default_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let run = || {
        let out = Command::new(env!("CARGO_BIN_EXE_evolve"))
            .args(["compare", "--trials", "3", "--json"])
            .current_dir(tmp.path())
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    for _ in 0..3 {
        run();
    }
    let names: Vec<_> = fs::read_dir(tmp.path().join("runs")).unwrap().collect();
    assert_eq!(names.len(), 3);
}

#[test]
fn every_command_has_help() {
    for args in [&["--help"][..], &["eval", "--help"], &["compare", "--help"]] {
        let out = ok(args);
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}
