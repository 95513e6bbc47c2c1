//! User catalogues end to end: `--catalogue` and config files naming one, the JSON round trip,
//! the worked example, the battery key, and every refusal of a bad catalogue.

use std::path::{Path, PathBuf};

use afford_experiments::compare::config::CompareConfig;
use afford_tests::{
    afford, afford_ok, arg, assert_refusal, refused, stderr, stdout_json, write_file,
};

/// The worked example of `experiments/examples/objects/`.
fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/objects/catalogue.toml")
}

/// The example's text, its mesh path made absolute so that a copy elsewhere names the same mug.
fn example_text() -> String {
    let mug = example().with_file_name("mug.obj");
    std::fs::read_to_string(example())
        .unwrap()
        .replace("\"mug.obj\"", &format!("{:?}", mug.display().to_string()))
}

/// The bytes of `afford render` (RGB, mask, depth) of `object` at `seed`, with `extra` options.
fn render(dir: &Path, object: &str, seed: &str, extra: &[&str]) -> Vec<Vec<u8>> {
    let files = ["rgb.png", "mask.png", "depth.npy"].map(|f| dir.join(f));
    let mut args = vec!["render", "--object", object, "--seed", seed];
    args.extend(extra);
    for (flag, file) in ["--out", "--mask", "--depth"].iter().zip(&files) {
        args.extend([*flag, arg(file)]);
    }
    afford_ok(&args);
    files.iter().map(|f| std::fs::read(f).unwrap()).collect()
}

#[test]
fn objects_json_is_a_catalogue_that_reads_back_to_the_same_objects_and_renders() {
    let dir = tempfile::tempdir().unwrap();
    let builtin = afford_ok(&["objects", "--json"]).stdout;
    let file = dir.path().join("objects.json");
    std::fs::write(&file, &builtin).unwrap();
    let again = afford_ok(&["objects", "--catalogue", arg(&file), "--json"]).stdout;
    assert_eq!(
        again, builtin,
        "the built-in catalogue through its own JSON"
    );
    for (object, seed) in [("mug", "3"), ("steam_iron", "1"), ("basket", "5")] {
        assert_eq!(
            render(dir.path(), object, seed, &["--catalogue", arg(&file)]),
            render(dir.path(), object, seed, &[]),
            "{object}"
        );
    }
    // A user object (degrees in TOML) survives the trip through JSON (radians) exactly.
    let with_user = afford_ok(&["objects", "--catalogue", arg(&example()), "--json"]).stdout;
    let file = dir.path().join("with_user.json");
    std::fs::write(&file, &with_user).unwrap();
    let again = afford_ok(&["objects", "--catalogue", arg(&file), "--json"]).stdout;
    assert_eq!(again, with_user);
    assert_eq!(
        render(dir.path(), "pill_bottle", "0", &["--catalogue", arg(&file)]),
        render(
            dir.path(),
            "pill_bottle",
            "0",
            &["--catalogue", arg(&example())]
        ),
    );
}

#[test]
fn the_example_catalogue_adds_a_pill_bottle_after_the_built_in_objects() {
    let list = stdout_json(&afford(&[
        "objects",
        "--catalogue",
        arg(&example()),
        "--json",
    ]));
    let list = list.as_array().unwrap();
    assert_eq!(list.len(), 17);
    assert_eq!(list[15]["name"], "pill_bottle");
    assert_eq!(list[16]["name"], "mesh_mug");
    assert_eq!(list[15]["size"], serde_json::json!([0.048, 0.104, 0.048]));
    let dir = tempfile::tempdir().unwrap();
    let [_, mask, _] = render(
        dir.path(),
        "pill_bottle",
        "1",
        &["--catalogue", arg(&example())],
    )
    .try_into()
    .unwrap();
    let mask = image::load_from_memory(&mask).unwrap().to_luma8();
    assert!(mask.pixels().filter(|p| p.0[0] == 255).count() > 50);
    // Without the catalogue the name is unknown.
    refused(
        &["render", "--object", "pill_bottle", "--out", "x.png"],
        &["pill_bottle", "known objects"],
    );
}

#[test]
fn a_catalogue_replaces_a_built_in_object_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let heavy = example_text()
        .replace("name = \"pill_bottle\"", "name = \"mug\"")
        .replace("mass = 0.06", "mass = 0.6");
    let file = write_file(dir.path(), "mug.toml", &heavy);
    let list = stdout_json(&afford(&["objects", "--catalogue", arg(&file), "--json"]));
    let list = list.as_array().unwrap();
    assert_eq!(list.len(), 16);
    assert_eq!(list[3]["name"], "mug");
    assert_eq!(list[3]["mass"], 0.6);
}

#[test]
fn config_files_name_a_catalogue_relative_to_themselves() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("configs");
    std::fs::create_dir_all(sub.join("objects")).unwrap();
    write_file(&sub.join("objects"), "mine.toml", &example_text());
    let env = write_file(&sub, "ENV.toml", "catalogue = \"objects/mine.toml\"\n");
    let by_config = render(dir.path(), "pill_bottle", "2", &["--config", arg(&env)]);
    let by_flag = render(
        dir.path(),
        "pill_bottle",
        "2",
        &["--catalogue", arg(&example())],
    );
    assert_eq!(by_config, by_flag);
    // An explorer's config: `[env] catalogue`, and the run folder's config names it absolutely.
    let explore = write_file(
        &sub,
        "explore.toml",
        "trials = 3\n[strategy]\nname = \"random\"\n[env]\ncatalogue = \"objects/mine.toml\"\n\
         objects = [\"pill_bottle\"]\n",
    );
    let out = dir.path().join("run");
    afford_ok(&[
        "explore",
        "--config",
        arg(&explore),
        "--quiet",
        "--out",
        arg(&out),
    ]);
    let written = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let named = sub.join("objects/mine.toml");
    assert!(written.contains(&named.display().to_string()), "{written}");
    let trials = std::fs::read_to_string(out.join("trials.jsonl")).unwrap();
    assert!(trials.contains("\"pill_bottle\""));
}

#[test]
fn the_battery_key_holds_a_user_catalogues_entries_not_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let default_keys: Vec<(String, String)> = CompareConfig::default()
        .battery_specs()
        .iter()
        .map(|s| s.key().unwrap())
        .collect();
    assert!(default_keys.iter().all(|(_, m)| !m.contains("catalogue")));
    let key_with = |path: &Path| {
        let mut config = CompareConfig::default();
        config.explore.env.catalogue = Some(path.to_path_buf());
        config.battery_specs()[0].key().unwrap()
    };
    let here = write_file(dir.path(), "a.toml", &example_text());
    let moved = write_file(dir.path(), "b.toml", &example_text());
    let (key, material) = key_with(&here);
    assert!(material.contains("catalogue_entries"), "{material}");
    assert!(!material.contains("a.toml"), "{material}");
    assert_ne!(key, default_keys[0].0);
    assert_eq!(
        key_with(&moved).0,
        key,
        "a moved file is the same catalogue"
    );
    // A user catalogue that changes a battery object makes another battery.
    let heavier_can = example_text().replace("name = \"pill_bottle\"", "name = \"can\"");
    let can = write_file(dir.path(), "can.toml", &heavier_can);
    assert_ne!(key_with(&can).0, key);
    // A mesh object's key covers its mesh file's bytes: an edited mesh makes another battery.
    let mesh_catalogue = "[[object]]\nname = \"can\"\nset = \"test\"\nmaterial = \"tin\"\n\
        mass = 0.3\nfriction = 0.35\nrestitution = 0.1\n[[object.part]]\n\
        geometry = { kind = \"mesh\", file = \"box.obj\" }\ncolour = [200, 200, 200]\n\
        [[object.rest]]\nname = \"flat\"\n";
    let meshes = write_file(dir.path(), "meshes.toml", mesh_catalogue);
    write_file(
        dir.path(),
        "box.obj",
        &afford_env::box_obj([0.03, 0.04, 0.02]),
    );
    let (first, material) = key_with(&meshes);
    assert!(material.contains("mesh_bytes"), "{material}");
    write_file(
        dir.path(),
        "box.obj",
        &afford_env::box_obj([0.03, 0.04, 0.025]),
    );
    assert_ne!(key_with(&meshes).0, first);
}

/// A catalogue file named `name` holding `text`, refused by `render` with every one of
/// `needles` (the file's name always) and no image written.
fn refuses(name: &str, text: Option<&str>, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(name);
    if let Some(text) = text {
        std::fs::write(&file, text).unwrap();
    }
    let out = dir.path().join("out.png");
    let args = [
        "render",
        "--catalogue",
        arg(&file),
        "--object",
        "pill_bottle",
        "--out",
        arg(&out),
    ];
    let mut needles = needles.to_vec();
    needles.push(name);
    assert_refusal(&afford(&args), &needles, name);
    assert!(!out.exists(), "{name}: a refused render wrote its image");
}

#[test]
fn bad_catalogues_are_refused_in_one_line_naming_the_file_line_and_key() {
    let pill = example_text();
    refuses("missing.toml", None, &["cannot read"]);
    refuses("objects.yaml", Some(&pill), &[".toml or .json"]);
    refuses("broken.toml", Some("[[object]\n"), &["line 1"]);
    refuses("broken.json", Some("[{\"name\": "), &["line 1"]);
    let line = pill.lines().position(|l| l.starts_with("mass")).unwrap() + 1;
    refuses(
        "unknown_key.toml",
        Some(&pill.replace("mass = 0.06", "mass = 0.06\ncolr = 1")),
        &[&format!("line {}", line + 1), "colr"],
    );
    refuses(
        "bad_mass.toml",
        Some(&pill.replace("mass = 0.06", "mass = -1.0")),
        &["pill_bottle", "mass = -1"],
    );
    // Lower bounds a real object can have (1e-300 once passed as > 0), printed compactly.
    refuses(
        "tiny_mass.toml",
        Some(&pill.replace("mass = 0.06", "mass = 1e-300")),
        &["pill_bottle", "mass = 1e-300", "at least 0.001 kg"],
    );
    refuses(
        "tiny_radius.toml",
        Some(&pill.replace("radius = 0.022", "radius = 1e-300")),
        &["part[0].geometry.radius = 1e-300", "at least 0.0005 metres"],
    );
    refuses(
        "bad_radius.toml",
        Some(&pill.replace("radius = 0.022", "radius = 0.0")),
        &["pill_bottle", "part[0].geometry.radius"],
    );
    refuses(
        "bad_colour.toml",
        Some(&pill.replace("[190, 100, 25]", "[190, 100, 256]")),
        &["line"],
    );
    refuses(
        "twice.toml",
        Some(&format!(
            "{pill}\n[[object]]{}",
            pill.split_once("[[object]]").unwrap().1
        )),
        &["pill_bottle", "defined twice"],
    );
    let one: serde_json::Value = serde_json::from_slice(
        &afford_ok(&["objects", "--catalogue", arg(&example()), "--json"]).stdout,
    )
    .unwrap();
    let many: Vec<serde_json::Value> = (0..240)
        .map(|i| {
            let mut o = one[15].clone();
            o["name"] = format!("pill_{i}").into();
            o
        })
        .collect();
    refuses(
        "many.json",
        Some(&serde_json::to_string(&many).unwrap()),
        &["255 objects", "at most 254"],
    );
}

/// A fixed-length value is read as exactly its length in TOML, as in JSON: a fourth colour
/// channel or offset coordinate is refused at its line, not dropped.
#[test]
fn fixed_length_values_with_extra_elements_are_refused_at_their_line() {
    let pill = example_text();
    let colour = pill
        .lines()
        .position(|l| l.contains("[190, 100, 25]"))
        .unwrap()
        + 1;
    refuses(
        "colour4.toml",
        Some(&pill.replace("[190, 100, 25]", "[10, 20, 30, 40]")),
        &[&format!("line {colour}"), "invalid length 4, expected 3"],
    );
    let offset = pill
        .lines()
        .position(|l| l.contains("offset = [0.0, 0.04, 0.0]"))
        .unwrap()
        + 1;
    refuses(
        "offset4.toml",
        Some(&pill.replace("offset = [0.0, 0.04, 0.0]", "offset = [0, 0, 0, 5]")),
        &[&format!("line {offset}"), "invalid length 4, expected 3"],
    );
    refuses(
        "rotation4.toml",
        Some(&pill.replace(
            "rotation_deg = [90.0, 0.0, 0.0]",
            "rotation_deg = [90, 0, 0, 0]",
        )),
        &["invalid length 4, expected 3"],
    );
    let json: serde_json::Value = serde_json::from_slice(
        &afford_ok(&["objects", "--catalogue", arg(&example()), "--json"]).stdout,
    )
    .unwrap();
    let mut pill_json = json[15].clone();
    pill_json["parts"][0]["colour"] = serde_json::json!([10, 20, 30, 40]);
    refuses(
        "colour4.json",
        Some(&serde_json::to_string(&[pill_json]).unwrap()),
        &["line 1"],
    );
}

#[test]
fn every_command_that_builds_a_world_refuses_a_bad_catalogue_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.toml");
    let out = dir.path().join("out");
    let m = arg(&missing);
    let o = arg(&out);
    let commands: [&[&str]; 6] = [
        &["objects", "--catalogue", m],
        &[
            "grasp",
            "--catalogue",
            m,
            "--object",
            "mug",
            "--pixel",
            "80,60",
        ],
        &[
            "truth",
            "--catalogue",
            m,
            "--object",
            "mug",
            "--pixel",
            "80,60",
        ],
        &[
            "explore",
            "--catalogue",
            m,
            "--strategy",
            "random",
            "--out",
            o,
        ],
        &["compare", "--catalogue", m, "--out", o, "--cache", o],
        &["reproduce", "--catalogue", m, "--out", o],
    ];
    for args in commands {
        refused(args, &["missing.toml", "cannot read"]);
        assert!(!out.exists(), "{args:?} wrote its folder");
    }
    // Named in a comparison's config, relative to it.
    let config = write_file(
        dir.path(),
        "compare.toml",
        "[explore.env]\ncatalogue = \"missing.toml\"\n",
    );
    refused(
        &[
            "compare",
            "--config",
            arg(&config),
            "--out",
            o,
            "--cache",
            o,
        ],
        &["compare.toml", "missing.toml"],
    );
    assert!(!out.exists());
    // A battery object the catalogue in use does not know.
    let config = write_file(
        dir.path(),
        "battery.toml",
        "[[battery]]\nname = \"pills\"\nobjects = [\"pill_bottle\"]\n",
    );
    refused(
        &[
            "compare",
            "--config",
            arg(&config),
            "--out",
            o,
            "--cache",
            o,
        ],
        &["battery.toml", "pill_bottle"],
    );
    let ok = afford_ok(&[
        "compare",
        "--config",
        arg(&config),
        "--catalogue",
        arg(&example()),
        "--print-config",
    ]);
    assert!(String::from_utf8_lossy(&ok.stdout).contains("catalogue = "));
}

#[test]
fn a_user_set_label_names_its_objects_and_may_not_be_an_objects_name() {
    let dir = tempfile::tempdir().unwrap();
    let kitchen = example_text().replace("set = \"test\"", "set = \"kitchen\"");
    let file = write_file(dir.path(), "kitchen.toml", &kitchen);
    let out = dir.path().join("run");
    afford_ok(&[
        "explore",
        "--catalogue",
        arg(&file),
        "--objects",
        "kitchen",
        "--strategy",
        "random",
        "--trials",
        "1",
        "--out",
        arg(&out),
    ]);
    let config: toml::Table =
        toml::from_str(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap();
    assert_eq!(
        config["env"]["objects"],
        toml::Value::Array(vec!["pill_bottle".into(), "mesh_mug".into()])
    );
    let listed = stdout_json(&afford(&["objects", "--catalogue", arg(&file), "--json"]));
    assert_eq!(listed[15]["set"], "kitchen");
    refused(
        &[
            "explore",
            "--catalogue",
            arg(&file),
            "--objects",
            "pantry",
            "--strategy",
            "random",
            "--out",
            arg(&out),
        ],
        &[
            "unknown object 'pantry'",
            "known sets: train, test, kitchen",
        ],
    );
    refuses(
        "ambiguous.toml",
        Some(&example_text().replace("set = \"test\"", "set = \"mug\"")),
        &["set `mug` is also an object's name"],
    );
    refuses(
        "two_words.toml",
        Some(&example_text().replace("set = \"test\"", "set = \"my set\"")),
        &["set `my set` must be a non-empty word"],
    );
}

/// A catalogue `thing.toml` in `dir` of one object whose only part is the mesh file `mesh`.
fn mesh_catalogue(dir: &Path, mesh: &str) -> PathBuf {
    let text = format!(
        "[[object]]\nname = \"thing\"\nset = \"test\"\nmaterial = \"plastic\"\ndensity = 500.0\n\
         friction = 0.5\nrestitution = 0.1\n\n[[object.part]]\n\
         geometry = {{ kind = \"mesh\", file = \"{mesh}\" }}\ncolour = [200, 40, 40]\n"
    );
    write_file(dir, "thing.toml", &text)
}

/// An edited `mesh-*.json` of the cache is named on standard error, as an edited battery
/// file is, and derived again: the comparison's files are those of the first run.
#[test]
fn an_edited_mesh_file_in_the_cache_is_named_and_derived_again() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("box.obj"), afford_env::box_obj([0.02; 3])).unwrap();
    let catalogue = mesh_catalogue(dir.path(), "box.obj");
    let config = write_file(
        dir.path(),
        "c.toml",
        "seeds = 1\ntrials = 2\ncheckpoints = [0, 2]\n[[strategies]]\nname = \"random\"\n\
         [[battery]]\nname = \"novel\"\nobjects = [\"thing\"]\nposes = 1\n\
         candidates_per_scene = 2\ntruth_samples = 2\n[explore.env]\nobjects = [\"thing\"]\n",
    );
    let cache = dir.path().join("cache");
    let run = |out: &str| {
        let out = dir.path().join(out);
        let output = afford_ok(&[
            "compare",
            "--config",
            arg(&config),
            "--catalogue",
            arg(&catalogue),
            "--cache",
            arg(&cache),
            "--out",
            arg(&out),
        ]);
        (stderr(&output), out)
    };
    let (first, a) = run("a");
    assert!(!first.contains("warning"), "{first}");
    let mesh = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("mesh-")
        })
        .expect("a mesh-*.json in the cache");
    let text = std::fs::read_to_string(&mesh).unwrap();
    let at = text.find("\"value\"").unwrap();
    let digit = at + text[at..].find(|c: char| c.is_ascii_digit()).unwrap();
    let other = if &text[digit..=digit] == "7" {
        "8"
    } else {
        "7"
    };
    std::fs::write(
        &mesh,
        format!("{}{other}{}", &text[..digit], &text[digit + 1..]),
    )
    .unwrap();
    let (second, b) = run("b");
    let name = mesh.file_name().unwrap().to_string_lossy().to_string();
    assert!(
        second.contains(&format!("warning: {}", mesh.display())) && second.contains("recomputing"),
        "{name} not named: {second}"
    );
    for file in ["metrics.csv", "battery.json", "runs/random__0/trials.jsonl"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
    assert_eq!(
        std::fs::read_to_string(&mesh).unwrap(),
        text,
        "{name}: not derived again and written over"
    );
}

#[test]
fn bad_mesh_files_are_refused_by_every_command_in_one_line_naming_the_file_and_writing_nothing() {
    let cube = afford_env::box_obj([0.02; 3]);
    let open: String = cube
        .lines()
        .filter(|l| !l.starts_with("f 1 "))
        .map(|l| format!("{l}\n"))
        .collect();
    let cases: [(&str, Option<String>, &str); 9] = [
        ("missing.obj", None, "cannot read"),
        ("empty.obj", Some(String::new()), "empty"),
        (
            "garbage.obj",
            Some("v 0 0 0\nf 1 2 x\n".into()),
            "not a Wavefront OBJ",
        ),
        (
            "nan.obj",
            Some(cube.replacen("v -0.02", "v nan", 1)),
            "nan.obj:3:",
        ),
        ("open.obj", Some(open), "the mesh is open"),
        (
            "flat.obj",
            Some("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 2\n".into()),
            "no volume",
        ),
        (
            "tiny.obj",
            Some(afford_env::box_obj([0.001; 3])),
            "outside 0.01-0.5 m",
        ),
        (
            "huge.obj",
            Some(afford_env::box_obj([0.5; 3])),
            "outside 0.01-0.5 m",
        ),
        ("box.ply", Some(cube.clone()), ".obj or .stl"),
    ];
    for (name, text, needle) in cases {
        let dir = tempfile::tempdir().unwrap();
        if let Some(text) = text {
            write_file(dir.path(), name, &text);
        }
        let catalogue = mesh_catalogue(dir.path(), name);
        let c = arg(&catalogue);
        let out = dir.path().join("out");
        let o = arg(&out);
        let png = dir.path().join("out.png");
        let commands: [&[&str]; 4] = [
            &[
                "render",
                "--catalogue",
                c,
                "--object",
                "thing",
                "--out",
                arg(&png),
            ],
            &["objects", "--catalogue", c],
            &[
                "explore",
                "--catalogue",
                c,
                "--objects",
                "thing",
                "--strategy",
                "random",
                "--out",
                o,
            ],
            &["compare", "--catalogue", c, "--out", o, "--cache", o],
        ];
        for args in commands {
            let context = format!("{name}: {args:?}");
            assert_refusal(&afford(args), &[name, needle], &context);
            assert!(!out.exists() && !png.exists(), "{context}: wrote output");
        }
    }
}
