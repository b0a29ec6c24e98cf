//! Whole GA runs: the same seed gives the same run on any number of threads, a resumed run
//! equals an uninterrupted one, and identical genomes are learned once.

use twolink_trainers::{Evolution, EvolveSettings, GaConfig, GenerationRecord, LearnConfig};

fn small() -> EvolveSettings {
    EvolveSettings {
        seed: 17,
        ga: GaConfig {
            population: 24,
            generations: 6,
            ..GaConfig::default()
        },
        learning: LearnConfig {
            trials: 40,
            ..LearnConfig::default()
        },
    }
}

/// Rows without the wall time, the only field allowed to differ.
fn results(h: &[GenerationRecord]) -> Vec<GenerationRecord> {
    h.iter()
        .map(|r| GenerationRecord {
            seconds: 0.0,
            ..r.clone()
        })
        .collect()
}

fn run(settings: EvolveSettings, threads: usize) -> Evolution {
    let mut evo = Evolution::new(settings, threads).unwrap();
    while !evo.finished() {
        evo.step().unwrap();
    }
    evo
}

#[test]
fn the_same_seed_gives_the_same_run_on_one_thread_or_two() {
    let a = run(small(), 1);
    let b = run(small(), 2);
    assert_eq!(results(a.history()), results(b.history()));
    assert_eq!(a.best(), b.best());
    assert_eq!(a.history().len(), 6);
    let other = run(
        EvolveSettings {
            seed: 18,
            ..small()
        },
        2,
    );
    assert_ne!(results(a.history()), results(other.history()));
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    let whole = run(small(), 2);
    let mut first = Evolution::new(small(), 2).unwrap();
    for _ in 0..3 {
        first.step().unwrap();
    }
    // Through the checkpoint's serialised form, as on disk.
    let text = serde_json::to_string(&first.checkpoint()).unwrap();
    drop(first);
    let mut resumed = Evolution::resume(serde_json::from_str(&text).unwrap(), 1).unwrap();
    assert_eq!(resumed.history().len(), 3);
    while !resumed.finished() {
        resumed.step().unwrap();
    }
    assert_eq!(results(whole.history()), results(resumed.history()));
    assert_eq!(whole.best(), resumed.best());
}

#[test]
fn identical_genomes_are_learned_once_per_run() {
    let evo = run(small(), 2);
    let total: usize = evo.history().iter().map(|r| r.evaluations).sum();
    let known = evo.evaluator().known().len();
    assert_eq!(total, known, "each genome evaluated exactly once");
    for r in evo.history() {
        assert!(r.evaluations <= r.stats.unique_genomes);
        assert!(r.learning_runs <= r.evaluations);
        assert!(r.stats.learners <= 24);
    }
}

#[test]
fn fitness_statistics_are_consistent() {
    let evo = run(small(), 2);
    for r in evo.history() {
        let s = &r.stats;
        assert!(s.min_fitness as f64 <= s.mean_fitness && s.mean_fitness <= s.best_fitness as f64);
        let best = evo.evaluator().get(&s.best_genome).unwrap();
        assert_eq!(best.fitness, s.best_fitness);
        // Fitness is 100·(successes − failures) over 40 trials.
        assert!(s.best_fitness.abs() <= 4_000 && s.best_fitness % 100 == 0);
    }
}

#[test]
fn elitism_never_loses_the_best() {
    let settings = EvolveSettings {
        ga: GaConfig {
            elitism: 2,
            ..small().ga
        },
        ..small()
    };
    let evo = run(settings, 2);
    let best: Vec<i64> = evo.history().iter().map(|r| r.stats.best_fitness).collect();
    assert!(best.windows(2).all(|w| w[1] >= w[0]), "{best:?}");
}

#[test]
fn the_shipped_paper_config_is_the_papers_settings() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benchmarks/configs/paper.toml"
    );
    let settings = twolink_ve_app::output::read_settings(std::path::Path::new(path)).unwrap();
    assert_eq!(settings, EvolveSettings::default());
    assert_eq!(settings.ga.population, 100);
    assert_eq!(settings.ga.generations, 100);
    assert_eq!(settings.learning.trials, 20_000);
    assert_eq!(settings.learning.gamma, 0.9999);
}

#[test]
fn fitness_computed_elsewhere_gives_the_same_run() {
    // What a cluster driver does: evaluate the new genomes itself, then hand them over.
    use twolink_trainers::{BatchCost, evaluate_genome};
    let whole = run(small(), 2);
    let s = small();
    let mut outside = Evolution::new(s, 1).unwrap();
    while !outside.finished() {
        let mut genomes = outside.ga().population().to_vec();
        genomes.sort_unstable();
        genomes.dedup();
        genomes.retain(|g| outside.evaluator().get(g).is_none());
        let known: Vec<_> = genomes
            .iter()
            .map(|g| {
                let r = evaluate_genome(g, &s.learning, s.seed, false).unwrap();
                (*g, r.figures)
            })
            .collect();
        let cost = BatchCost {
            evaluations: known.len(),
            learning_runs: known.iter().filter(|(g, _)| g.learns()).count(),
            steps: known.iter().map(|(_, e)| e.steps).sum(),
        };
        outside.step_with(known, cost).unwrap();
    }
    assert_eq!(results(whole.history()), results(outside.history()));
    assert_eq!(whole.best(), outside.best());
}

#[test]
fn ask_and_tell_give_the_same_run_in_any_order() {
    use twolink_trainers::evaluate_genome;
    let whole = run(small(), 2);
    let s = small();
    let mut driven = Evolution::new(s, 1).unwrap();
    while !driven.finished() {
        let asked = driven.ask();
        let mut sorted = asked.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), asked.len(), "each genome asked once");
        assert!(asked.iter().all(|g| driven.evaluator().get(g).is_none()));
        // Results come back in any order, as from a cluster.
        let mut known: Vec<_> = asked
            .iter()
            .map(|g| {
                let r = evaluate_genome(g, &s.learning, s.seed, false).unwrap();
                (*g, r.figures)
            })
            .collect();
        known.reverse();
        let row = driven.tell(known, 1.5).unwrap();
        assert_eq!(row.seconds, 1.5);
    }
    assert_eq!(results(whole.history()), results(driven.history()));
    assert_eq!(whole.best(), driven.best());
}

#[test]
fn tell_refuses_evaluations_that_do_not_fit_the_question() {
    use twolink_trainers::evaluate_genome;
    let s = small();
    let mut evo = Evolution::new(s, 1).unwrap();
    let asked = evo.ask();
    let known: Vec<_> = asked
        .iter()
        .map(|g| {
            let r = evaluate_genome(g, &s.learning, s.seed, false).unwrap();
            (*g, r.figures)
        })
        .collect();
    let missing = evo.tell(known[1..].to_vec(), 0.0).unwrap_err().to_string();
    assert!(
        missing.contains(&format!("without genome {}", asked[0])),
        "{missing}"
    );
    let twice = [known.clone(), known[..1].to_vec()].concat();
    let e = evo.tell(twice, 0.0).unwrap_err().to_string();
    assert!(e.contains("each asked genome once"), "{e}");
    let mut wrong = known.clone();
    wrong[0].1.timeouts += 1;
    let e = evo.tell(wrong, 0.0).unwrap_err().to_string();
    assert!(
        e.contains(&asked[0].to_string()) && e.contains("trials"),
        "{e}"
    );
    // Nothing was consumed by the refusals: the right answer still works.
    assert_eq!(evo.history().len(), 0);
    evo.tell(known.clone(), 0.0).unwrap();
    assert_eq!(evo.history().len(), 1);
    let stale = evo.tell(known, 0.0).unwrap_err().to_string();
    assert!(
        stale.contains("only genomes that ask() returned"),
        "{stale}"
    );
}

#[test]
fn tell_refuses_a_wall_time_or_a_fitness_that_cannot_be() {
    use twolink_trainers::evaluate_genome;
    let s = small();
    let mut evo = Evolution::new(s, 1).unwrap();
    let known: Vec<_> = evo
        .ask()
        .iter()
        .map(|g| {
            let r = evaluate_genome(g, &s.learning, s.seed, false).unwrap();
            (*g, r.figures)
        })
        .collect();
    for seconds in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0] {
        let e = evo.tell(known.clone(), seconds).unwrap_err().to_string();
        assert!(e.contains("`seconds`"), "{seconds}: {e}");
    }
    // Counts that add up, with a fitness other than 100 × (successes − failures).
    let mut wrong = known.clone();
    wrong[0].1.fitness += 100;
    let e = evo.tell(wrong, 0.0).unwrap_err().to_string();
    assert!(e.contains("100 × (successes − failures)"), "{e}");
    assert_eq!(evo.history().len(), 0, "nothing consumed by the refusals");
    let row = evo.tell(known, 0.25).unwrap();
    assert_eq!(row.seconds, 0.25);
    // What was told resumes.
    let text = serde_json::to_string(&evo.checkpoint()).unwrap();
    Evolution::resume(serde_json::from_str(&text).unwrap(), 1).unwrap();
}

/// A checkpoint after 3 generations of [`small`], as JSON.
fn checkpoint_after_three() -> serde_json::Value {
    let mut evo = Evolution::new(small(), 2).unwrap();
    for _ in 0..3 {
        evo.step().unwrap();
    }
    serde_json::to_value(evo.checkpoint()).unwrap()
}

fn resume_error(cp: &serde_json::Value) -> String {
    let text = cp.to_string();
    match twolink_ve_app::output::parse_checkpoint(text.as_bytes()) {
        Err(e) => e,
        Ok(cp) => match Evolution::resume(cp, 1) {
            Err(e) => e.to_string(),
            Ok(mut evo) => {
                // Accepted: it must then at least run on without a panic or a wrap.
                while !evo.finished() {
                    if let Err(e) = evo.step() {
                        return format!("accepted, then: {e}");
                    }
                }
                "accepted".into()
            }
        },
    }
}

#[test]
fn an_edited_checkpoint_is_refused_naming_the_field() {
    let cp = checkpoint_after_three();
    assert_eq!(resume_error(&cp), "accepted");
    type Edit = fn(&mut serde_json::Value);
    let cases: [(Edit, &str); 11] = [
        (|cp| cp["generation"] = 5.into(), "`generation`"),
        (
            |cp| cp["settings"]["ga"]["generations"] = 2.into(),
            "`history`",
        ),
        (
            |cp| cp["settings"]["learning"]["trials"] = 41.into(),
            "`known[0]`",
        ),
        (
            |cp| {
                cp["settings"].as_object_mut().unwrap().remove("learning");
            },
            "`settings.learning`",
        ),
        (
            |cp| cp["known"][0][1]["fitness"] = 1_000_000_000_000_000i64.into(),
            "`known[0]`",
        ),
        (
            |cp| cp["known"][1][1]["fitness"] = i64::MIN.into(),
            "`known[1]`",
        ),
        (
            |cp| cp["known"][1][1]["successes"] = 41.into(),
            "`known[1]`",
        ),
        (
            |cp| {
                let h = cp["history"].as_array_mut().unwrap();
                h.swap(0, 1);
            },
            "`history[0].generation`",
        ),
        (
            |cp| {
                let best = cp["history"][2]["best_fitness"].as_i64().unwrap();
                cp["history"][2]["best_fitness"] = (best - 100).into();
            },
            "`history[2].best_fitness`",
        ),
        (
            |cp| cp["history"][1]["seconds"] = (-2.0).into(),
            "`history[1].seconds`",
        ),
        (
            |cp| {
                let k = cp["known"].as_array_mut().unwrap();
                let first = k[0].clone();
                k.push(first);
            },
            "repeats genome",
        ),
    ];
    for (i, (edit, needle)) in cases.iter().enumerate() {
        let mut bad = cp.clone();
        edit(&mut bad);
        let e = resume_error(&bad);
        assert!(e.contains(needle), "case {i}: `{needle}` not in {e}");
    }
}

#[test]
fn the_papers_checkpoint_still_resumes() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benchmarks/results/evolve_paper_seed0/checkpoint.json"
    );
    let text = std::fs::read(path).unwrap();
    let cp = twolink_ve_app::output::parse_checkpoint(&text).unwrap();
    let evo = Evolution::resume(cp, 1).unwrap();
    assert!(evo.finished());
    assert_eq!(evo.history().len(), 100);
}

#[test]
fn the_roulette_refuses_fitness_whose_sum_does_not_fit() {
    use twolink_trainers::Ga;
    let cfg = GaConfig {
        population: 3,
        ..GaConfig::default()
    };
    let mut ga = Ga::new(cfg, 1).unwrap();
    let before = ga.population().to_vec();
    for f in [
        [i64::MAX, i64::MIN, 0],
        [i64::MAX, i64::MAX, i64::MIN],
        [i64::MAX / 2 + 1, i64::MAX / 2 + 1, i64::MIN / 2 - 1],
    ] {
        let e = ga.tell(&f).unwrap_err().to_string();
        assert!(e.contains("`fitness`"), "{f:?}: {e}");
        assert_eq!(ga.generation(), 1);
        assert_eq!(ga.population(), &before[..]);
    }
    // The widest spread that fits still breeds.
    ga.tell(&[i64::MAX, 0, i64::MIN + 1]).unwrap_err();
    ga.tell(&[i64::MAX, -1, -1]).unwrap();
    assert_eq!(ga.generation(), 2);
}

#[test]
fn a_finished_run_refuses_another_generation_and_changes_nothing() {
    let mut evo = run(small(), 1);
    let before = evo.checkpoint();
    let finished = "the run is finished: all 6 generations are done";
    assert_eq!(evo.step().unwrap_err().to_string(), finished);
    assert_eq!(evo.tell(Vec::new(), 0.0).unwrap_err().to_string(), finished);
    assert_eq!(evo.checkpoint(), before);
}

#[test]
fn a_rows_values_are_its_fields_in_the_order_of_the_columns() {
    let evo = run(small(), 1);
    let r = &evo.history()[2];
    let csv = twolink_ve_app::output::generations_csv(evo.history());
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(GenerationRecord::COLUMNS.join(",").as_str())
    );
    let third: Vec<&str> = lines.nth(2).unwrap().split(',').collect();
    // Each cell read by its column's name, so that a column named in the wrong place
    // (COLUMNS and values() out of step) fails here even though the header is COLUMNS.
    let cell = |name: &str| {
        let i = GenerationRecord::COLUMNS.iter().position(|c| *c == name);
        third[i.unwrap_or_else(|| panic!("no column {name}"))].to_string()
    };
    let s = &r.stats;
    let expected = [
        ("generation", s.generation.to_string()),
        ("mean_fitness", s.mean_fitness.to_string()),
        ("best_fitness", s.best_fitness.to_string()),
        ("min_fitness", s.min_fitness.to_string()),
        ("best_genome", s.best_genome.to_string()),
        ("learners", s.learners.to_string()),
        ("unique_genomes", s.unique_genomes.to_string()),
        ("evaluations", r.evaluations.to_string()),
        ("learning_runs", r.learning_runs.to_string()),
        ("steps", r.steps.to_string()),
        ("seconds", format!("{:.3}", r.seconds)),
    ];
    assert_eq!(third.len(), expected.len());
    for (name, value) in expected {
        assert_eq!(cell(name), value, "column {name}");
    }
    assert!(r.log_line(6).starts_with("generation 3/6: mean "));
}
