use super::*;
use crate::compare::battery::BatteryConfig;
use crate::toml_config::parse_toml;

#[test]
fn embedded_default_parses_to_the_default() {
    let parsed: CompareConfig = parse_toml(DEFAULT_TOML, "default").unwrap();
    assert_eq!(parsed, CompareConfig::default());
    parsed.check().unwrap();
}

#[test]
fn a_partial_file_keeps_the_other_defaults() {
    let parsed: CompareConfig = parse_toml("seeds = 2\n", "x.toml").unwrap();
    assert_eq!(parsed.seeds, 2);
    assert_eq!(parsed.battery, BatteryConfig::defaults());
    let names: Vec<&str> = parsed.battery.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["novel", "known"]);
    assert_eq!(parsed.strategies.len(), 5);
}

#[test]
fn an_old_single_battery_table_is_the_novel_battery() {
    let parsed: CompareConfig = parse_toml("seeds = 2\n[battery]\nposes = 1\n", "x.toml").unwrap();
    let expected = BatteryConfig {
        poses: 1,
        ..BatteryConfig::default()
    };
    assert_eq!(parsed.battery, [expected]);
    assert_eq!(parsed.battery[0].name, "novel");
    // Written back, it is one [[battery]] entry that reads the same.
    let text = toml::to_string(&parsed).unwrap();
    assert!(text.contains("[[battery]]"), "{text}");
    assert_eq!(parse_toml::<CompareConfig>(&text, "y").unwrap(), parsed);
}

#[test]
fn named_batteries_are_checked() {
    let text =
        "[[battery]]\nname = \"a\"\nposes = 1\n[[battery]]\nname = \"b\"\nobjects = [\"mug\"]\n";
    let parsed: CompareConfig = parse_toml(text, "x.toml").unwrap();
    assert_eq!(parsed.battery.len(), 2);
    assert_eq!(
        (parsed.battery[1].objects.len(), parsed.battery[1].poses),
        (1, 2)
    );
    Comparison::new(parsed.clone()).unwrap();
    let refused = |edit: &dyn Fn(&mut CompareConfig)| {
        let mut c = parsed.clone();
        edit(&mut c);
        let err = Comparison::new(c).unwrap_err();
        (err.key, err.problem)
    };
    let (key, problem) = refused(&|c| c.battery[1].name = "a".into());
    assert_eq!(
        (key.as_str(), problem.as_str()),
        ("battery[1].name", "appears twice")
    );
    assert_eq!(
        refused(&|c| c.battery[0].name = "a/b".into()).0,
        "battery[0].name"
    );
    assert_eq!(
        refused(&|c| c.battery[1].objects.clear()).0,
        "battery[1].objects"
    );
    let (key, problem) = refused(&|c| c.battery[1].objects = vec!["mugg".into()]);
    assert_eq!(key, "battery[1].objects");
    assert!(problem.contains("mugg"), "{problem}");
    assert_eq!(refused(&|c| c.battery.clear()).0, "battery");
    let err = parse_toml::<CompareConfig>("[[battery]]\nname = \"a\"\ncolour = 1\n", "z.toml")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("z.toml:3:"), "{err}");
}

#[test]
fn unknown_keys_are_refused_with_their_line() {
    let err = parse_toml::<CompareConfig>("seeds = 2\n[battery]\nbogus = 1\n", "x.toml")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("x.toml:3:"), "{err}");
    assert!(err.contains("bogus"), "{err}");
    let err =
        parse_toml::<CompareConfig>("[[strategies]]\nname = \"ucb-k1\"\nkapa = 1.0\n", "y.toml")
            .unwrap_err()
            .to_string();
    assert!(err.starts_with("y.toml:3:"), "{err}");
}

#[test]
fn negative_trials_are_refused_by_the_parser() {
    let err = parse_toml::<CompareConfig>("trials = -3\n", "x.toml").unwrap_err();
    assert!(err.to_string().starts_with("x.toml:1:"), "{err}");
}

#[test]
fn out_of_range_values_name_their_key() {
    let mut c = CompareConfig {
        seeds: 0,
        ..CompareConfig::default()
    };
    assert_eq!(c.check().unwrap_err().key, "seeds");
    c.seeds = 1;
    c.strategies.push(StrategyEntry::named("random"));
    let err = c.check().unwrap_err();
    assert_eq!(
        (err.value.as_str(), err.problem.as_str()),
        ("random", "appears twice")
    );
    c.strategies.pop();
    c.analysis.confidence = 1.0;
    assert_eq!(c.check().unwrap_err().key, "analysis.confidence");
}

#[test]
fn a_baseline_naming_no_strategy_is_refused_with_its_line() {
    let text =
        "[[strategies]]\nname = \"ucb-k3\"\nkind = \"ucb\"\n\n[analysis]\nbaseline = \"randon\"\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, text).unwrap();
    let err = resolve(Some(&path), &Overrides::default()).err().unwrap();
    let expected = format!("{}:6: analysis.baseline", path.display());
    assert!(err.to_string().starts_with(&expected), "{err}");
    for baseline in ["ucb-k3", "greedy"] {
        let mut c: CompareConfig = parse_toml(text, "c.toml").unwrap();
        c.analysis.baseline = baseline.to_string();
        assert!(c.check_baseline().is_ok(), "{baseline}");
    }
}

/// The comparison of `text` written to a file, or its one error line.
fn resolved(text: &str) -> Result<Comparison, String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, text).unwrap();
    resolve(Some(&path), &Overrides::default())
        .map(|(c, _)| c)
        .map_err(|e| e.to_string().replace(&path.display().to_string(), "c.toml"))
}

#[test]
fn an_entry_overrides_explore_keys_and_gets_a_world_of_its_own() {
    let base = "[[strategies]]\nname = \"thompson\"\n[[strategies]]\nname = \"thompson-wide\"\nkind = \"thompson\"\n";
    let c = resolved(&format!("{base}explore.env.hand.opening = 0.16\n")).unwrap();
    assert_eq!(c.explorer(0, 0).env().hand.opening, 0.11);
    assert_eq!(c.explorer(1, 0).env().hand.opening, 0.16);
    assert_eq!(c.explorer(1, 0).env().noise, c.explorer(0, 0).env().noise);
    let entries: Vec<&[usize]> = c.worlds().iter().map(|w| &w.entries[..]).collect();
    assert_eq!(entries, [&[0][..], &[1][..]]);
    assert_eq!(c.worlds()[1].specs[0].env.hand.opening, 0.16);
    assert_ne!(
        c.worlds()[0].specs[0].key().unwrap().0,
        c.worlds()[1].specs[0].key().unwrap().0
    );
    // Overrides of the learner leave the world, and so the batteries, shared.
    let c = resolved(&format!(
        "{base}[strategies.explore.learner]\nrestarts = 0\n"
    ))
    .unwrap();
    assert_eq!(c.worlds().len(), 1);
    assert_eq!(c.explorer(1, 0).learner.restarts, 0);
    // The resolved configuration writes the overrides back, and reads the same.
    let text = toml::to_string(&*c).unwrap();
    assert_eq!(parse_toml::<CompareConfig>(&text, "t").unwrap(), *c);
}

#[test]
fn bad_overrides_name_the_entry_key_and_line() {
    let head = "seeds = 1\n[[strategies]]\nname = \"wide\"\nkind = \"random\"\n";
    let err = resolved(&format!("{head}explore.env.hand.opening = \"wide\"\n")).unwrap_err();
    assert!(
        err.starts_with("c.toml:5: strategies[0].explore.env.hand.opening: invalid type"),
        "{err}"
    );
    let err = resolved(&format!("{head}explore.env.hand.openning = 0.2\n")).unwrap_err();
    assert!(
        err.starts_with("c.toml:5: strategies[0].explore.env.hand"),
        "{err}"
    );
    assert!(err.contains("openning"), "{err}");
    let err = resolved(&format!("{head}explore.env.hand.opening = -0.2\n")).unwrap_err();
    assert!(
        err.starts_with("c.toml:5: strategies[0].explore.env.hand.opening"),
        "{err}"
    );
    let err = resolved(&format!(
        "{head}[strategies.explore.features]\nchannels = [\"colour\"]\n"
    ))
    .unwrap_err();
    assert!(
        err.starts_with("c.toml:6: strategies[0].explore.features"),
        "{err}"
    );
    assert!(err.contains("colour"), "{err}");
}

#[test]
fn checkpoints_are_clipped_and_end_at_trials() {
    let c = CompareConfig {
        trials: 30,
        checkpoints: vec![25, 0, 10, 50],
        ..CompareConfig::default()
    };
    assert_eq!(c.effective_checkpoints(), vec![0, 10, 25, 30]);
    assert_eq!(CompareConfig::default().effective_checkpoints().len(), 4);
}
