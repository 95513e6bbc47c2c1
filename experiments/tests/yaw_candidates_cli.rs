//! Candidates as (pixel, yaw) on the command line: `explore --yaws K` tries
//! every candidate pixel at K yaws and logs the yaw chosen, resumes exactly, and refuses a K
//! outside 1..=16 in one line naming `candidates.yaws`; a comparison's config and the
//! reproduction's refuse it too. The reproduction keeps the paper's fixed hand unless its
//! config asks for more yaws, and then chooses, grasps and logs (pixel, yaw) pairs.

use std::path::Path;

use afford_tests::{
    TINY_REPRODUCE, afford, afford_ok, arg, refused, stderr, tiny_compare, write_file,
};

const RUN: [&str; 8] = [
    "--strategy",
    "thompson",
    "--trials",
    "3",
    "--seed",
    "5",
    "--yaws",
    "4",
];

fn explore(out: &Path, extra: &[&str]) -> Vec<u8> {
    let mut args = vec!["explore", "--quiet", "--out", arg(out)];
    args.extend_from_slice(&RUN);
    args.extend_from_slice(extra);
    afford_ok(&args);
    std::fs::read(out.join("trials.jsonl")).unwrap()
}

#[test]
fn explore_chooses_among_pixels_and_yaws_and_resumes_exactly() {
    let root = tempfile::tempdir().unwrap();
    let a = root.path().join("a");
    let log = String::from_utf8(explore(&a, &[])).unwrap();
    let quarter = std::f64::consts::FRAC_PI_4;
    for line in log.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        let yaw = r["yaw"]
            .as_f64()
            .unwrap_or_else(|| panic!("no yaw: {line}"));
        let k = yaw / quarter;
        assert!(
            (k - k.round()).abs() < 1e-12 && (0.0..4.0).contains(&k),
            "{yaw}"
        );
        assert_eq!(r["candidates"].as_u64().unwrap() % 4, 0, "{line}");
    }
    let config = std::fs::read_to_string(a.join("config.toml")).unwrap();
    assert!(config.contains("yaws = 4"), "{config}");
    // Killed after the first trial: the resumed run writes the same log.
    let b = root.path().join("b");
    std::fs::create_dir_all(&b).unwrap();
    std::fs::write(b.join("config.toml"), &config).unwrap();
    let first = log.lines().next().unwrap();
    std::fs::write(b.join("trials.jsonl"), format!("{first}\n")).unwrap();
    assert_eq!(explore(&b, &["--resume"]), log.as_bytes());
    // One yaw logs no yaw.
    let c = root.path().join("c");
    let mut args = vec!["explore", "--quiet", "--out", arg(&c)];
    args.extend_from_slice(&RUN[..6]);
    afford_ok(&args);
    let plain = std::fs::read_to_string(c.join("trials.jsonl")).unwrap();
    assert!(!plain.contains("\"yaw\""), "{plain}");
    assert!(
        !std::fs::read_to_string(c.join("config.toml"))
            .unwrap()
            .contains("yaws")
    );
}

#[test]
fn a_bad_number_of_yaws_is_refused_in_one_line() {
    let root = tempfile::tempdir().unwrap();
    for k in ["0", "17"] {
        let out = root.path().join(format!("run{k}"));
        refused(
            &[
                "explore",
                "--strategy",
                "random",
                "--yaws",
                k,
                "--out",
                arg(&out),
            ],
            &["candidates.yaws", k],
        );
        assert!(!out.exists(), "a refused run wrote its folder");
    }
    let config = tiny_compare(
        "seeds = 1\ntrials = 2\n[[strategies]]\nname = \"random\"\n[explore.candidates]\nyaws = 0\n",
    );
    let file = write_file(root.path(), "compare.toml", &config);
    let out = root.path().join("cmp");
    refused(
        &["compare", "--config", arg(&file), "--out", arg(&out)],
        &["candidates.yaws", "compare.toml"],
    );
    assert!(!out.exists());
    let file = write_file(root.path(), "reproduce.toml", "[candidates]\nyaws = 0\n");
    let out = root.path().join("rep");
    refused(
        &["reproduce", "--config", arg(&file), "--out", arg(&out)],
        &["candidates.yaws", "reproduce.toml"],
    );
    assert!(!out.exists());
}

#[test]
fn the_reproduction_chooses_and_grasps_at_the_configured_yaws() {
    let root = tempfile::tempdir().unwrap();
    let config = format!("{TINY_REPRODUCE}[candidates]\nyaws = 2\n");
    let file = write_file(root.path(), "reproduce.toml", &config);
    let out = root.path().join("rep");
    afford_ok(&["reproduce", "--config", arg(&file), "--out", arg(&out)]);
    let grasps = std::fs::read_to_string(out.join("table2_grasps.csv")).unwrap();
    let mut lines = grasps.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header[4..10],
        ["u", "v", "yaw", "max_u", "max_v", "max_yaw"]
    );
    let half_turn = std::f64::consts::FRAC_PI_2.to_string();
    let yaws: Vec<&str> = lines.map(|l| l.split(',').nth(6).unwrap()).collect();
    assert_eq!(yaws.len(), 9, "one grasp per test object");
    assert!(
        yaws.iter().all(|y| *y == "0" || *y == half_turn),
        "{yaws:?}"
    );
    let log = std::fs::read_to_string(out.join("trials.jsonl")).unwrap();
    assert_eq!(log.lines().count(), 8);
    assert!(
        log.lines().all(|l| l.contains("\"yaw\":")),
        "the collected trials log their yaw"
    );
}

#[test]
fn a_comparison_entry_may_set_its_own_yaws() {
    let root = tempfile::tempdir().unwrap();
    let config = tiny_compare(
        "seeds = 1\ntrials = 2\n[[strategies]]\nname = \"random\"\n\
         [[strategies]]\nname = \"random-k2\"\nkind = \"random\"\n\
         [strategies.explore.candidates]\nyaws = 2\n",
    );
    let file = write_file(root.path(), "compare.toml", &config);
    let out = root.path().join("cmp");
    let cache = root.path().join("cache");
    let run = afford(&[
        "compare",
        "--config",
        arg(&file),
        "--out",
        arg(&out),
        "--cache",
        arg(&cache),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    // Two worlds (K = 1 and K = 2), each with its two batteries.
    let batteries: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("battery-")
        })
        .collect();
    assert_eq!(batteries.len(), 4, "{batteries:?}");
    let turned = batteries
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .filter(|text| text.contains("yaws = 2"))
        .count();
    assert_eq!(turned, 2);
}
