//! The `evolve` binary end to end: files, determinism across threads, resume after a kill,
//! and bad input refused with exit code 2 before anything is written.

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The binary under test: this crate's, or the one `TWOLINK_EVOLVE_BIN` names (to show
/// that a test fails on another build).
fn binary() -> String {
    std::env::var("TWOLINK_EVOLVE_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_evolve").into())
}

fn command() -> Command {
    let mut c = Command::new(binary());
    c.stdin(Stdio::null());
    c
}

fn evolve(args: &[&str]) -> Output {
    command().args(args).output().expect("the binary runs")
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
    let mut child = command()
        .args(args)
        .args(["--out", path(&killed), "--threads", "1"])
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
fn a_full_folder_is_refused_naming_resume_only_for_a_run_it_can_continue() {
    let tmp = tempfile::tempdir().unwrap();
    let mine = tmp.path().join("mine");
    fs::create_dir(&mine).unwrap();
    fs::write(mine.join("keep.txt"), "mine").unwrap();
    let m = path(&mine);
    for args in [
        vec!["--generations", "1", "--out", m],
        vec!["landscape", "--out", m],
        vec!["compare", "--trials", "1", "--out", m],
        vec!["eval", "--genome", "0007845", "--trials", "1", "--out", m],
    ] {
        let err = refused(&args, "not empty");
        assert!(!err.contains("--resume"), "evolve {args:?}: {err}");
    }
    let run = tmp.path().join("run");
    let r = path(&run);
    ok(&[
        "--generations",
        "1",
        "--population",
        "2",
        "--trials",
        "1",
        "--out",
        r,
        "-q",
    ]);
    let err = refused(&["--generations", "1", "--out", r], "not empty");
    assert!(err.contains(&format!("--resume {r}")), "{err}");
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
        "from 1 to 10000000",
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

    let file = tmp.path().join("a-file");
    fs::write(&file, "mine").unwrap();
    for o in [path(&file), path(&file.join("below"))] {
        refused_once(
            &["--generations", "1", "--out", o],
            "is a file, not a folder",
        );
        refused_once(&["compare", "--out", o], "is a file, not a folder");
    }
    assert_eq!(fs::read_to_string(&file).unwrap(), "mine");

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
        let out = command()
            .args(["compare", "--trials", "3", "--json"])
            .current_dir(tmp.path())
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

/// Runs `evolve args` under a 3 GB address-space cap and a deadline of `secs` seconds (a
/// build that reads `/dev/zero` or allocates by a huge count stops instead of taking the
/// machine); returns the exit code (None if killed) and what it said.
fn capped(args: &[&str], secs: u64) -> (Option<i32>, String) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 3000000; exec \"$0\" \"$@\"")
        .arg(binary())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(secs) {
            child.kill().unwrap();
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// [`capped`] must exit 2 and say `needle`.
/// Runs `evolve args`, which must refuse them (exit 2) with `needle` in its error; returns
/// the error.
fn refused_capped(args: &[&str], needle: &str) -> String {
    let (code, err) = capped(args, 20);
    assert_eq!(code, Some(2), "evolve {args:?}: {err}");
    assert!(
        err.contains(needle),
        "evolve {args:?}: `{needle}` not in {err}"
    );
    assert!(!err.contains("panicked"), "evolve {args:?}: {err}");
    err
}

/// Every file of a run folder, by name (the wall-time column of generations.csv and the
/// `seconds` of the checkpoint's history aside).
fn folder(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().into_string().unwrap();
            let mut bytes = fs::read(e.path()).unwrap();
            if name == "generations.csv" {
                bytes = generations_without_time(dir).into_bytes();
            } else if name == "checkpoint.json" {
                let mut cp: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                for row in cp["history"].as_array_mut().unwrap() {
                    row["seconds"] = 0.into();
                }
                bytes = cp.to_string().into_bytes();
            }
            (name, bytes)
        })
        .collect();
    files.sort();
    files
}

fn same_folder(a: &Path, b: &Path) {
    let (x, y) = (folder(a), folder(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&x), names(&y), "{} and {}", a.display(), b.display());
    for ((name, p), (_, q)) in x.iter().zip(&y) {
        assert!(
            p == q,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

const TINY: [&str; 8] = [
    "--generations",
    "3",
    "--population",
    "6",
    "--trials",
    "20",
    "--seed",
    "7",
];

#[test]
fn a_kill_after_the_last_checkpoint_is_repaired_by_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, killed) = (tmp.path().join("whole"), tmp.path().join("killed"));
    ok(&[&TINY[..], &["-q", "--out", path(&whole)]].concat());
    ok(&[&TINY[..], &["-q", "--out", path(&killed)]].concat());
    // The folder as a kill right after the last checkpoint's rename leaves it: the table one
    // row short and no final file yet.
    let csv = fs::read_to_string(killed.join("generations.csv")).unwrap();
    let short: Vec<&str> = csv.lines().collect();
    fs::write(
        killed.join("generations.csv"),
        short[..short.len() - 1].join("\n") + "\n",
    )
    .unwrap();
    for f in ["best.json", "response.csv", "response.png", "fitness.png"] {
        fs::remove_file(killed.join(f)).unwrap();
    }
    ok(&["--resume", path(&killed), "-q"]);
    same_folder(&whole, &killed);
}

#[test]
fn stale_temporaries_are_removed_on_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, run) = (tmp.path().join("whole"), tmp.path().join("run"));
    ok(&[&TINY[..], &["-q", "--out", path(&whole)]].concat());
    ok(&[&TINY[..], &["-q", "--out", path(&run)]].concat());
    // What writers killed before their renames leave, by this version and the one before.
    for name in [
        ".fitness.png.tmp",
        ".checkpoint.json.tmp",
        ".tmp-99999-3-fitness.png",
    ] {
        fs::write(run.join(name), b"half a fi").unwrap();
    }
    // The user's own files and folders of like names are not the writers'.
    fs::write(run.join(".notes.tmp"), b"mine").unwrap();
    fs::create_dir(run.join(".tmp-1-2-mine")).unwrap();
    ok(&["--resume", path(&run), "-q"]);
    assert_eq!(fs::read(run.join(".notes.tmp")).unwrap(), b"mine");
    assert!(run.join(".tmp-1-2-mine").is_dir());
    fs::remove_file(run.join(".notes.tmp")).unwrap();
    fs::remove_dir(run.join(".tmp-1-2-mine")).unwrap();
    same_folder(&whole, &run);
}

#[test]
fn a_run_killed_in_its_first_generation_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, killed) = (tmp.path().join("whole"), tmp.path().join("killed"));
    let args = [
        "--generations",
        "2",
        "--population",
        "16",
        "--trials",
        "1500",
        "--seed",
        "2",
        "--threads",
        "1",
        "-q",
    ];
    ok(&[&args[..], &["--out", path(&whole)]].concat());
    let mut child = command()
        .args(args)
        .args(["--out", path(&killed)])
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !killed.join("config.toml").exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(50));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !killed.join("generations.csv").exists(),
        "the run was not killed in generation 1"
    );
    ok(&["--resume", path(&killed), "-q"]);
    same_folder(&whole, &killed);
}

/// Starts `n` copies of `evolve` at once, each with its own seed and `args`; returns their
/// exit codes and what they said.
fn concurrently(n: u64, args: &[&str], cwd: &Path) -> Vec<(Option<i32>, String)> {
    let children: Vec<_> = (0..n)
        .map(|i| {
            command()
                .args(args)
                .args(["--seed", &i.to_string()])
                .current_dir(cwd)
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    children
        .into_iter()
        .map(|c| {
            let out = c.wait_with_output().unwrap();
            (
                out.status.code(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            )
        })
        .collect()
}

fn config_seed(dir: &Path) -> i64 {
    let cfg: toml::Table = fs::read_to_string(dir.join("config.toml"))
        .unwrap()
        .parse()
        .unwrap();
    cfg["seed"].as_integer().unwrap()
}

#[test]
fn two_runs_never_share_a_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("shared");
    let small = [
        "--generations",
        "2",
        "--population",
        "6",
        "--trials",
        "20",
        "-q",
    ];
    for _ in 0..3 {
        let _ = fs::remove_dir_all(&out);
        let done = concurrently(
            4,
            &[&small[..], &["--out", path(&out)]].concat(),
            tmp.path(),
        );
        let winners: Vec<usize> = (0..4).filter(|&i| done[i].0 == Some(0)).collect();
        assert_eq!(winners.len(), 1, "one writer, the others refused: {done:?}");
        for (code, err) in &done {
            assert!(
                *code == Some(0) || (*code == Some(2) && !err.contains("panicked")),
                "{done:?}"
            );
        }
        // The folder is the winner's run alone: its settings and its results.
        assert_eq!(config_seed(&out), winners[0] as i64);
        let cp: serde_json::Value =
            serde_json::from_slice(&fs::read(out.join("checkpoint.json")).unwrap()).unwrap();
        assert_eq!(cp["settings"]["seed"], winners[0]);
    }
    // Default names taken in the same second: a folder each.
    let done = concurrently(4, &small, tmp.path());
    assert!(done.iter().all(|(c, _)| *c == Some(0)), "{done:?}");
    let mut seeds: Vec<i64> = fs::read_dir(tmp.path().join("runs"))
        .unwrap()
        .map(|e| config_seed(&e.unwrap().path()))
        .collect();
    seeds.sort_unstable();
    assert_eq!(seeds, [0, 1, 2, 3]);
}

#[test]
fn a_folder_being_written_refuses_a_second_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, run) = (tmp.path().join("whole"), tmp.path().join("run"));
    let args = [
        "--generations",
        "3",
        "--population",
        "12",
        "--trials",
        "600",
        "--seed",
        "4",
        "-q",
    ];
    ok(&[&args[..], &["--out", path(&whole)]].concat());
    let mut first = command()
        .args(args)
        .args(["--threads", "1", "--out", path(&run)])
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !run.join("config.toml").exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    // A resume of the folder while its run is writing it: refused, nothing written.
    let second = evolve(&["--resume", path(&run), "-q"]);
    let err = String::from_utf8_lossy(&second.stderr);
    let still_running = first.try_wait().unwrap().is_none();
    assert!(first.wait().unwrap().success());
    assert!(
        still_running,
        "the first run ended before the second started"
    );
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(err.contains("in use by another evolve run"), "{err}");
    same_folder(&whole, &run);
}

#[test]
fn huge_counts_are_refused_with_their_bound() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = path(&out);
    let one = ["--generations", "1", "--out", o];
    for n in ["18446744073709551615", "4294967296", "1048577"] {
        refused_capped(
            &[&one[..], &["--population", n, "--trials", "1"]].concat(),
            "a whole number from 1 to 1048576",
        );
    }
    refused_capped(
        &[&one[..], &["--population", "1", "--threads", "100000"]].concat(),
        "from 0 to 1024",
    );
    refused_capped(
        &["landscape", "--threads", "100000", "--out", o],
        "from 0 to 1024",
    );
    for n in ["4294967295", "10000001"] {
        refused_capped(
            &[&one[..], &["--population", "1", "--trials", n]].concat(),
            "a whole number from 1 to 10000000",
        );
        refused_capped(&["eval", "--genome", "1117845", "--trials", n], "10000000");
        refused_capped(&["compare", "--trials", n, "--out", o], "10000000");
    }
    assert!(!out.exists(), "nothing may be written on bad input");
}

#[test]
fn files_that_are_not_regular_or_too_large_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = path(&out);
    refused_capped(&["--config", "/dev/zero", "--out", o], "not a regular file");
    let fifo = tmp.path().join("fifo.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    refused_capped(&["--config", path(&fifo), "--out", o], "not a regular file");
    let big = tmp.path().join("big.toml");
    fs::write(&big, vec![b'#'; (1 << 20) + 1]).unwrap();
    refused_capped(&["--config", path(&big), "--out", o], "1048576 bytes");
    assert!(!out.exists());
    // A run folder whose checkpoint is a link to /dev/zero.
    let run = tmp.path().join("linked");
    ok(&[&TINY[..], &["-q", "--out", path(&run)]].concat());
    fs::remove_file(run.join("checkpoint.json")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", run.join("checkpoint.json")).unwrap();
    refused_capped(&["--resume", path(&run)], "not a regular file");
}

#[test]
fn the_config_parser_refuses_what_it_does_not_know() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = path(&out);
    let cfg = tmp.path().join("c.toml");
    let one = ["--generations", "1", "--population", "1", "--trials", "1"];
    let cases = [
        (
            "[learning.start]\nq1 = 0.1\nq3 = 0.2\n",
            "learning.start.q3",
        ),
        ("[learning]\ncolour = 1\n", "learning.colour"),
        ("[ga]\npopulation = 2\n[ga.extra]\nx = 1\n", "ga.extra"),
        (
            "ga = [3, 1, 0.5, 0.5, 1, \"zzz\"]\n",
            "`ga` must be a table",
        ),
        ("ga = [3, 1, 0.5, 0.5, 1]\n", "`ga` must be a table"),
        (
            "[learning]\nstart = [0.1, 0.1, 0.0, 0.0, 9.0]\n",
            "`learning.start` must be a table",
        ),
        (
            "[learning.start]\nq1 = 0.8\nq2 = 0.1\ndq1 = 0.0\ndq2 = 0.0\n",
            "q1",
        ),
        (
            "[learning.start]\nq1 = 0.1\nq2 = 0.1\ndq1 = 0.0\ndq2 = -0.95\n",
            "dq2",
        ),
    ];
    for (text, needle) in cases {
        fs::write(&cfg, text).unwrap();
        refused_capped(
            &[&one[..], &["--config", path(&cfg), "--out", o]].concat(),
            needle,
        );
    }
    fs::write(
        &cfg,
        "[learning.start]\nq1 = 0.1\nq2 = 0.7\ndq1 = 0.0\ndq2 = 0.0\n",
    )
    .unwrap();
    refused_capped(&["--config", path(&cfg), "--out", o], "allowed box");
    assert!(!out.exists());
}

#[test]
fn a_config_value_of_the_wrong_type_is_refused_in_words() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let cfg = tmp.path().join("c.toml");
    let cases = [
        (
            "[ga]\npopulation = -1\n",
            "`-1`, expected a whole number, 0 or more",
        ),
        (
            "[learning]\nmax_steps = 4294967296\n",
            "of at most 4294967295",
        ),
        (
            "[learning]\ntrials = 1.5\n",
            "`1.5`, expected a whole number",
        ),
        ("[learning]\nalpha = \"half\"\n", "expected a number"),
        // Keys the parser reads through the task's settings: it points at the section's
        // header, so the message names the key.
        (
            "[learning]\nalpha = 0.5\nmax_steps = 4294967296\n",
            "of at most 4294967295 (the value of `learning.max_steps`)",
        ),
        (
            "[learning]\ndt = \"a\"\n",
            "expected a number (the value of `learning.dt`)",
        ),
        (
            "[learning.start]\nq1 = \"a\"\n",
            "expected a number (the value of `learning.start`)",
        ),
    ];
    for (text, needle) in cases {
        fs::write(&cfg, text).unwrap();
        let err = refused_capped(&["--config", path(&cfg), "--out", path(&out)], needle);
        // Not the type's range where the setting has its own (population: 1 to 1048576).
        assert!(!err.contains("18446744073709551615"), "{err}");
        for rust in ["usize", "u32", "u64", "f64"] {
            assert!(!err.contains(&format!("expected {rust}")), "{err}");
        }
    }
    assert!(!out.exists());
}

#[test]
fn the_papers_run_folder_resumes_to_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let paper =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks/results/evolve_paper_seed0");
    let copy = tmp.path().join("paper");
    fs::create_dir(&copy).unwrap();
    for e in fs::read_dir(&paper).unwrap() {
        let e = e.unwrap();
        fs::copy(e.path(), copy.join(e.file_name())).unwrap();
    }
    ok(&["--resume", path(&copy), "-q"]);
    for e in fs::read_dir(&paper).unwrap() {
        let name = e.unwrap().file_name();
        assert!(
            fs::read(paper.join(&name)).unwrap() == fs::read(copy.join(&name)).unwrap(),
            "{name:?} changed"
        );
    }
    assert_eq!(
        fs::read_dir(&paper).unwrap().count(),
        fs::read_dir(&copy).unwrap().count()
    );
}

/// `evolve args` killed (SIGKILL) at its `at`-th file write point by the writer's test hook;
/// returns whether the kill happened (false: the command ended first, having fewer points).
fn killed_at(args: &[&str], at: usize) -> bool {
    use std::os::unix::process::ExitStatusExt;
    let out = command()
        .args(args)
        .env("TWOLINK_VE_TEST_KILL_AT", at.to_string())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.signal() {
        Some(9) => true,
        _ => {
            assert!(out.status.success(), "evolve {args:?}: {err}");
            false
        }
    }
}

/// Continues a killed run: `--resume`, or, for a folder killed before its first file was in
/// place (nothing to resume from), the same command again; with `kill`, killed at that write
/// point of its own (returns whether it was).
fn recover(new_run: &[&str], dir: &Path, kill: Option<usize>) -> bool {
    let resume = ["--resume", path(dir), "-q"];
    let mut c = command();
    c.args(resume);
    if let Some(at) = kill {
        c.env("TWOLINK_VE_TEST_KILL_AT", at.to_string());
    }
    let out = c.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(2) && err.contains("before it wrote any file") {
        return match kill {
            Some(at) => killed_at(new_run, at),
            None => {
                ok(new_run);
                false
            }
        };
    }
    use std::os::unix::process::ExitStatusExt;
    if kill.is_some() && out.status.signal() == Some(9) {
        return true;
    }
    assert!(out.status.success(), "resume of {}: {err}", dir.display());
    false
}

#[test]
fn a_kill_at_any_write_resumes_to_the_uninterrupted_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    ok(&[&TINY[..], &["-q", "--out", path(&whole)]].concat());
    // Files written: config.toml and the first checkpoint; checkpoint.json,
    // generations.csv, genes.csv and genes.png per generation; at the end best.json,
    // response.csv, response.png, response.gif, fitness.png and the genes files once more.
    // Each has two points (temporary half written; renamed into place).
    let expected = 2 * (2 + 4 * 3 + 7);
    let mut points = 0;
    for at in 1.. {
        let dir = tmp.path().join(format!("kill{at}"));
        let new_run = [&TINY[..], &["-q", "--out", path(&dir)]].concat();
        if !killed_at(&new_run, at) {
            same_folder(&whole, &dir);
            break;
        }
        points = at;
        recover(&new_run, &dir, None);
        same_folder(&whole, &dir);
        // Killed again at the first write of its recovery, then recovered once more (at
        // every other point, to keep the test short).
        if at % 2 == 0 {
            continue;
        }
        let again = tmp.path().join(format!("twice{at}"));
        let new_run = [&TINY[..], &["-q", "--out", path(&again)]].concat();
        assert!(killed_at(&new_run, at));
        recover(&new_run, &again, Some(1));
        recover(&new_run, &again, None);
        same_folder(&whole, &again);
    }
    assert_eq!(points, expected, "write points of the run");
}

#[test]
fn a_run_of_an_earlier_version_resumes_to_the_same_files() {
    // A finished TINY run written by the evolve of commit 3df0a53 (its text files).
    let tmp = tempfile::tempdir().unwrap();
    let old = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/run_of_3df0a53");
    let (run, fresh) = (tmp.path().join("old"), tmp.path().join("fresh"));
    fs::create_dir(&run).unwrap();
    for e in fs::read_dir(&old).unwrap() {
        let e = e.unwrap();
        fs::copy(e.path(), run.join(e.file_name())).unwrap();
    }
    ok(&["--resume", path(&run), "-q"]);
    for e in fs::read_dir(&old).unwrap() {
        let name = e.unwrap().file_name();
        assert!(
            fs::read(old.join(&name)).unwrap() == fs::read(run.join(&name)).unwrap(),
            "{name:?} changed"
        );
    }
    // And this version's run of the same settings is the same run.
    ok(&[&TINY[..], &["-q", "--out", path(&fresh)]].concat());
    same_folder(&fresh, &run);
}

#[test]
fn resume_refuses_a_checkpoint_edited_against_its_config() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    ok(&[&TINY[..], &["-q", "--out", path(&run)]].concat());
    let original = fs::read(run.join("checkpoint.json")).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let cases: [(Edit, &str); 6] = [
        (|cp| cp["settings"]["seed"] = 8.into(), "`settings.seed`"),
        (
            |cp| cp["settings"]["learning"]["trials"] = 40.into(),
            "`settings.learning.trials`",
        ),
        (
            |cp| cp["settings"]["learning"]["dt"] = 0.002.into(),
            "`settings.learning.dt`",
        ),
        (
            |cp| cp["settings"]["ga"]["generations"] = 4.into(),
            "`settings.ga.generations`",
        ),
        (
            |cp| {
                cp["settings"].as_object_mut().unwrap().remove("learning");
            },
            "missing key `settings.learning`",
        ),
        (
            |cp| cp["known"][0][1]["fitness"] = i64::MAX.into(),
            "`known[0]`",
        ),
    ];
    for (edit, needle) in cases {
        let mut cp: serde_json::Value = serde_json::from_slice(&original).unwrap();
        edit(&mut cp);
        fs::write(run.join("checkpoint.json"), cp.to_string()).unwrap();
        let before = folder(&run);
        refused(&["--resume", path(&run), "-q"], needle);
        assert!(folder(&run) == before, "{needle}: the folder was written");
    }
}

#[test]
fn resume_refuses_a_config_cut_short() {
    // The run wrote every setting: a config.toml without some was cut or edited, and is
    // not read as the defaults (which the checkpoint would then seem to contradict).
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    ok(&[&TINY[..], &["-q", "--out", path(&run)]].concat());
    let config = fs::read_to_string(run.join("config.toml")).unwrap();
    let cut = &config[..config.find("[ga]").unwrap()];
    fs::write(run.join("config.toml"), cut).unwrap();
    let before = folder(&run);
    let err = refused(&["--resume", path(&run), "-q"], "missing key `ga`");
    assert!(!err.contains("config.toml says"), "{err}");
    assert!(folder(&run) == before, "the folder was written");
}

#[test]
fn a_flag_states_one_range_whatever_the_bad_value() {
    // A value the parser cannot store (`-1`, one too large for its type) and one it can but
    // the run refuses (`0`, one above the cap) get the same range: the user is never told a
    // range and then refused inside it.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = path(&out);
    let huge = "99999999999999999999";
    for (flag, values, range) in [
        (
            "--population",
            &["-1", "0", "1048577", huge][..],
            "from 1 to 1048576",
        ),
        ("--generations", &["-1", "0", huge][..], "from 1 to "),
        (
            "--trials",
            &["-1", "0", "10000001", "4294967296"][..],
            "from 1 to 10000000",
        ),
        ("--threads", &["-1", "1025", huge][..], "from 0 to 1024"),
    ] {
        for v in values {
            refused(&[flag, v, "--out", o], range);
        }
    }
    for v in ["-1", "1025", huge] {
        refused(&["landscape", "--threads", v, "--out", o], "from 0 to 1024");
    }
    for v in ["-1", "0", "10000001", "4294967296"] {
        refused(
            &["eval", "--genome", "1117845", "--trials", v],
            "from 1 to 10000000",
        );
        refused(
            &["compare", "--trials", v, "--out", o],
            "from 1 to 10000000",
        );
    }
    for v in ["-1", "0", huge] {
        refused(&["compare", "--window", v, "--out", o], "from 1 to ");
    }
    assert!(!out.exists(), "nothing may be written on bad input");
}

#[test]
fn a_full_disk_at_any_write_is_an_error_or_a_whole_folder() {
    // The system's own fault injection: strace makes the N-th write(2) of a run fail with
    // ENOSPC, for every N in turn. The run either stops with the error said and resumes to
    // the uninterrupted folder, or finishes with every file whole: a write whose error is
    // dropped leaves a damaged file behind a successful exit.
    let strace = Command::new("strace").arg("-V").output();
    if !strace.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: no strace on this machine (Debian's strace) for the fault injection");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    ok(&[&TINY[..], &["-q", "--out", path(&whole)]].concat());
    let mut failed = 0;
    for at in 1.. {
        let (dir, trace) = (
            tmp.path().join(format!("full{at}")),
            tmp.path().join("trace"),
        );
        let new_run = [&TINY[..], &["-q", "--out", path(&dir)]].concat();
        let inject = format!("inject=write:error=ENOSPC:when={at}");
        let out = Command::new("strace")
            .args(["-f", "-o", path(&trace), "-e", "trace=write", "-e", &inject])
            .arg(binary())
            .args(&new_run)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        if !fs::read_to_string(&trace).unwrap().contains("(INJECTED)") {
            assert!(out.status.success(), "evolve {new_run:?}: {err}");
            same_folder(&whole, &dir);
            break;
        }
        if out.status.success() {
            same_folder(&whole, &dir);
            continue;
        }
        failed += 1;
        assert!(
            // A full disk is the machine's failure, never bad input: exit code 1.
            out.status.code() == Some(1) && err.contains("No space left on device"),
            "write {at}: {:?} {err}",
            out.status
        );
        recover(&new_run, &dir, None);
        same_folder(&whole, &dir);
    }
    assert!(failed > 20, "only {failed} writes failed the run");
}

#[test]
fn every_command_refuses_a_folder_another_run_is_writing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("busy");
    fs::create_dir(&dir).unwrap();
    // Held by this process, as a run writing the folder holds it.
    let _held = twolink_ve_app::output::lock_dir(&dir).unwrap();
    let commands: [&[&str]; 4] = [
        &["eval", "--genome", "0007845", "--trials", "2", "--out"],
        &["compare", "--trials", "2", "--out"],
        &["landscape", "--threads", "1", "--out"],
        &[
            "--population",
            "2",
            "--generations",
            "1",
            "--trials",
            "2",
            "--out",
        ],
    ];
    for args in commands {
        let out = evolve(&[args, &[path(&dir)]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("in use by another evolve run"),
            "{args:?}: {err}"
        );
        assert!(
            fs::read_dir(&dir).unwrap().next().is_none(),
            "{args:?} wrote"
        );
    }
}

#[test]
fn a_closed_or_full_output_never_panics_and_a_closed_stderr_loses_no_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    // A pipe whose reading end is closed before the binary starts, as `| head -1` closes
    // it after its line: every write into it fails.
    let closed = || {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        writer
    };
    // Progress into it: the run goes on to its end.
    let status = command()
        .args(["--population", "4", "--generations", "3", "--trials", "5"])
        .args(["--threads", "1", "--out", path(&run)])
        .stderr(closed())
        .status()
        .unwrap();
    assert!(status.success());
    assert!(run.join("best.json").is_file());
    // A result into it, or into a full device: exit code 1, said in words.
    let eval = ["eval", "--genome", "0007845", "--trials", "2", "--json"];
    let out = command().args(eval).stdout(closed()).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("writing the result to stdout") && !err.contains("panicked"),
        "{err}"
    );
    if let Ok(full) = fs::File::create("/dev/full") {
        let out = command().args(eval).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_time_step_too_long_for_the_stiffest_body_is_refused_before_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("c.toml");
    fs::write(&config, "[learning]\ndt = 1e19\n").unwrap();
    let out = tmp.path().join("run");
    let o = evolve(&[
        "--config",
        path(&config),
        "--generations",
        "1",
        "--out",
        path(&out),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`dt` = 1e19 s is too long for the body") && err.contains("float32"),
        "{err}"
    );
    assert!(
        err.contains("the stiffest and most damped body the genes can make"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn flags_and_config_files_say_their_ranges_and_quote_little() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = path(&out);
    for (args, said) in [
        (
            vec!["--crossover", ""],
            "expected a probability from 0 to 1, got ``",
        ),
        (
            vec!["--mutation", "0x1"],
            "expected a probability from 0 to 1, got `0x1`",
        ),
        (
            vec!["--seed", "9223372036854775808"],
            "from 0 to 9223372036854775807",
        ),
        (
            vec!["--generations", "18446744073709551615"],
            "from 1 to 9223372036854775807",
        ),
    ] {
        let e = evolve(&[&args[..], &["--out", o]].concat());
        let err = String::from_utf8_lossy(&e.stderr);
        assert_eq!(e.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(said), "{args:?}: {err}");
    }
    // A checkpoint given as the config: one line of hundreds of kilobytes, quoted in part.
    let cp = tmp.path().join("checkpoint.json");
    fs::write(
        &cp,
        format!("{{\"version\":1,\"history\":[{}]}}", "0,".repeat(100_000)),
    )
    .unwrap();
    let seed = tmp.path().join("seed.toml");
    fs::write(&seed, "seed = 9223372036854775808\n").unwrap();
    for (config, said) in [
        (&cp, "expected key"),
        (&seed, "no larger than 9223372036854775807"),
    ] {
        let e = evolve(&["--config", path(config), "--out", o]);
        let err = String::from_utf8_lossy(&e.stderr);
        assert_eq!(e.status.code(), Some(2), "{err}");
        assert!(err.len() < 2_000 && err.contains(said), "{err}");
    }
    assert!(!out.exists());
}
