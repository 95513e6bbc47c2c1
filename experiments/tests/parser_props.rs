//! Every parser of afford (CSV, TOML, JSON, NPY, PNG, trial logs, catalogues, OBJ, STL and MTL
//! files) on generated malformed input: random bytes, and valid files with
//! bytes flipped, inserted or cut. Each must return, never panic, and an error must be one
//! line (what the CLI prints after `afford: error:`, exit code 2).

use std::path::Path;

use afford_agent::TrialRecord;
use afford_experiments::compare::config::{Overrides, resolve};
use afford_experiments::explore_run::read_log;
use afford_experiments::io::learner_csv::{read_queries, read_training, read_weights};
use afford_experiments::io::npy;
use afford_experiments::reproduce::config::load as load_reproduce;
use afford_experiments::{env_config, io};
use afford_learner::SmoothedBeta;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// `cases` cases drawn from one fixed seed, so that every run tests the same inputs (the
/// cases that once failed are replayed first from `parser_props.proptest-regressions`).
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(20_261_215),
        ..ProptestConfig::default()
    }
}

/// A valid sample of each format, to mutate.
const TRAINING: &str = "x0,x1,successes,failures\n0.5,1.5,1,0\n-2,3e-3,0,1\n";
const CATALOGUE: &str = "[[object]]\nname = \"pill\"\nset = \"test\"\nmaterial = \"pp\"\n\
                         mass = 0.06\nfriction = 0.5\nrestitution = 0.2\n\n[[object.part]]\n\
                         geometry = { kind = \"cylinder\", half_height = 0.04, radius = 0.022 }\n\
                         colour = [190, 100, 25]\n";
const COMPARE: &str = "seeds = 2\ntrials = 10\n[[battery]]\nname = \"novel\"\nobjects = [\"ball\"]\n\
                       [explore.env]\nnoise = 0.01\n";

/// `text` with `edits` applied: (position, byte) replaced, inserted or cut, by the position's
/// remainder.
fn mutated(text: &[u8], edits: &[(usize, u8)]) -> Vec<u8> {
    let mut bytes = text.to_vec();
    for &(at, byte) in edits {
        if bytes.is_empty() {
            bytes.push(byte);
            continue;
        }
        let i = at % bytes.len();
        match at % 3 {
            0 => bytes[i] = byte,
            1 => bytes.insert(i, byte),
            _ => {
                bytes.remove(i);
            }
        }
    }
    bytes
}

/// Writes `bytes` as `name` in a fresh folder and gives `read` its path; an error must be
/// one line.
fn parses(name: &str, bytes: &[u8], read: impl Fn(&Path) -> anyhow::Result<()>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    if let Err(e) = read(&path) {
        let line = format!("{e:#}");
        assert!(
            !line.trim_end().contains('\n'),
            "{name}: not one line: {line}"
        );
    }
}

/// Input: random bytes half the time, a mutated valid sample otherwise.
fn input(sample: &'static str) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..300),
        proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6)
            .prop_map(move |edits| mutated(sample.as_bytes(), &edits)),
    ]
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn learner_csv_files(bytes in input(TRAINING)) {
        parses("t.csv", &bytes, |p| read_training(p).map(drop));
        parses("w.csv", &bytes, |p| read_weights(p, 2).map(drop));
        parses("q.csv", &bytes, |p| read_queries(p, 2).map(drop));
    }

    #[test]
    fn catalogues_in_toml_and_json(bytes in input(CATALOGUE)) {
        parses("c.toml", &bytes, |p| Ok(afford_env::Catalogue::load_file(p).map(drop)?));
        parses("c.json", &bytes, |p| Ok(afford_env::Catalogue::load_file(p).map(drop)?));
    }

    #[test]
    fn mesh_files(bytes in input("v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")) {
        for name in ["m.obj", "m.stl"] {
            let dir = tempfile::tempdir().unwrap();
            std::fs::write(dir.path().join(name), &bytes).unwrap();
            let catalogue = CATALOGUE.replace(
                "{ kind = \"cylinder\", half_height = 0.04, radius = 0.022 }",
                &format!("{{ kind = \"mesh\", file = \"{name}\" }}"),
            );
            parses("c.toml", catalogue.as_bytes(), |p| {
                std::fs::copy(dir.path().join(name), p.with_file_name(name))?;
                Ok(afford_env::Catalogue::load_file(p).map(drop)?)
            });
        }
    }

    #[test]
    fn material_libraries(bytes in input("newmtl red\nKd 0.8 0.1 0.1\nNs 10\n\nnewmtl blue\nKd 0.1 0.1 0.9\n")) {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.mtl"), &bytes).unwrap();
        std::fs::write(
            dir.path().join("m.obj"),
            "mtllib m.mtl\nv 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nusemtl red\n\
             f 1 3 2\nf 1 2 4\nusemtl blue\nf 1 4 3\nf 2 3 4\n",
        )
        .unwrap();
        let catalogue = CATALOGUE.replace(
            "{ kind = \"cylinder\", half_height = 0.04, radius = 0.022 }",
            "{ kind = \"mesh\", file = \"m.obj\" }",
        );
        parses("c.toml", catalogue.as_bytes(), |p| {
            for name in ["m.obj", "m.mtl"] {
                std::fs::copy(dir.path().join(name), p.with_file_name(name))?;
            }
            Ok(afford_env::Catalogue::load_file(p).map(drop)?)
        });
    }

    #[test]
    fn configs(bytes in input(COMPARE)) {
        parses("compare.toml", &bytes, |p| resolve(Some(p), &Overrides::default()).map(drop));
        parses("reproduce.toml", &bytes, |p| load_reproduce(Some(p), None, None).map(drop));
        parses("ENV.toml", &bytes, |p| env_config::load_env_config(p).map(drop));
    }

    /// A fixed-length value is read as exactly its length, in ENV.toml and catalogues alike:
    /// a range of any other length than two, a table colour of other than two colours of
    /// three channels, a colour or offset of other than three numbers, is refused at its line.
    #[test]
    fn fixed_length_values_take_exactly_their_length(
        n in 0usize..7,
        range in proptest::sample::select(vec![
            "friction_scale", "saturation_scale", "scale", "camera_distance", "mass_scale",
        ]),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ENV.toml");
        let list = |k: usize, item: &str| vec![item; k].join(", ");
        let cases = [
            (format!("[randomize]\n{range} = [{}]\n", list(n, "1.0")), n == 2),
            (
                format!("[randomize]\ntable_colour = [{}]\n", list(n, "[100, 100, 100]")),
                n == 2,
            ),
            (
                format!("[randomize]\ntable_colour = [[0, 0, 0], [{}]]\n", list(n, "9")),
                n == 3,
            ),
        ];
        for (text, valid) in cases {
            std::fs::write(&path, &text).unwrap();
            let read = env_config::load_env_config(&path);
            prop_assert_eq!(read.is_ok(), valid, "{}: {:?}", text, read.err());
            if let Err(e) = read {
                prop_assert!(e.to_string().contains("ENV.toml:2:"), "{}: {}", text, e);
            }
        }
        let catalogues = [
            CATALOGUE.replace("colour = [190, 100, 25]", &format!("colour = [{}]", list(n, "25"))),
            CATALOGUE.replace(
                "colour = [190, 100, 25]",
                &format!("colour = [1, 2, 3]\noffset = [{}]", list(n, "0.0")),
            ),
            format!(
                "{CATALOGUE}\n[[object.rest]]\nname = \"r\"\nrotation_deg = [{}]\n",
                list(n, "0.0")
            ),
        ];
        for text in catalogues {
            let path = dir.path().join("c.toml");
            std::fs::write(&path, &text).unwrap();
            let read = afford_env::Catalogue::load_file(&path);
            prop_assert_eq!(read.is_ok(), n == 3, "{}: {:?}", text, read.err());
        }
    }

    #[test]
    fn trial_logs_and_model_files(bytes in input("{\"trial\":0,\"object\":\"ball\"}\n")) {
        parses("trials.jsonl", &bytes, |p| read_log(p).map(drop));
        parses("line", &bytes, |p| {
            let text = String::from_utf8_lossy(&std::fs::read(p)?).to_string();
            io::checked_record::<TrialRecord>(&text).map(drop)
        });
        parses("model.json", &bytes, |p| io::read_json::<SmoothedBeta>(p, "model").map(drop));
    }

    #[test]
    fn npy_files(edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6)) {
        let valid = npy::to_bytes(&[2, 3], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        parses("a.npy", &mutated(&valid, &edits), |p| npy::read(p).map(drop));
    }
}

proptest! {
    #![proptest_config(config(24))]

    /// PNG images are read by the commands themselves: through the binary, a damaged image is
    /// refused in one line with exit code 2 and nothing written.
    #[test]
    fn png_images_through_the_cli(edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6)) {
        let valid = afford_experiments::io::png::encode_rgb(4, 3, vec![120; 36]).unwrap();
        let bytes = mutated(&valid, &edits);
        let dir = tempfile::tempdir().unwrap();
        let image = dir.path().join("in.png");
        let out = dir.path().join("out.npy");
        std::fs::write(&image, &bytes).unwrap();
        let run = afford_tests::afford(&[
            "features",
            "--image",
            image.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        if !run.status.success() {
            afford_tests::assert_refusal(&run, &["in.png"], "a damaged PNG");
            prop_assert!(!out.exists());
        }
    }
}
