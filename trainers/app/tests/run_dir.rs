//! A run folder holds one run: it refuses to be written with another run's state, which
//! would leave a checkpoint its own `config.toml` refuses, or a shorter history.

use std::path::Path;

use twolink_trainers::{Evolution, EvolveSettings, GaConfig, LearnConfig};
use twolink_ve_app::run_dir::{RunDir, RunError};

fn small(seed: u64, population: usize) -> EvolveSettings {
    EvolveSettings {
        seed,
        ga: GaConfig {
            population,
            generations: 4,
            ..GaConfig::default()
        },
        learning: LearnConfig {
            trials: 5,
            ..LearnConfig::default()
        },
    }
}

/// Every file of the folder, by name, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect();
    out.sort();
    out
}

fn refused(result: Result<impl std::fmt::Debug, RunError>, needle: &str) {
    let e = result.expect_err("another run's state was written");
    assert!(matches!(e, RunError::OtherRun { .. }), "{e:?}");
    assert!(e.to_string().contains(needle), "{e}");
}

#[test]
fn a_folder_refuses_another_runs_state_and_keeps_its_own() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let mut mine = Evolution::new(small(0, 4), 1).unwrap();
    let run = RunDir::create(&dir, mine.settings()).unwrap();
    for _ in 0..2 {
        mine.step().unwrap();
        run.save_generation(&mine).unwrap();
    }
    let before = files(&dir);

    // Other settings: the checkpoint would contradict config.toml.
    let mut other = Evolution::new(small(1, 6), 1).unwrap();
    other.step().unwrap();
    refused(
        run.save_generation(&other),
        "`ga.population` = 6 where the folder's run has 4",
    );
    refused(
        run.finish(&other),
        "`ga.population` = 6 where the folder's run has 4",
    );
    refused(
        run.repair(&other),
        "`ga.population` = 6 where the folder's run has 4",
    );
    // The same settings, fewer generations: saving would lose the folder's generations.
    let mut behind = Evolution::new(small(0, 4), 1).unwrap();
    behind.step().unwrap();
    refused(run.save_generation(&behind), "2 generations");
    // A clone of the folder (as the Python run loop holds) knows what was saved.
    refused(run.clone().save_generation(&behind), "2 generations");
    assert_eq!(files(&dir), before);

    // The folder's own run goes on, and resumes as before.
    mine.step().unwrap();
    run.save_generation(&mine).unwrap();
    run.save_generation(&mine).unwrap();
    drop(run);
    let (again, evo) = RunDir::resume(&dir, 1).unwrap();
    assert_eq!(evo.ga().generation(), 4);
    refused(again.save_generation(&behind), "3 generations");
}
